// The ids' default configs: make_preset and preset_names (config.h), each
// id's EnvConfig as highway-env 1.12.1's default_config() and registration
// give it (docs/spec/ for each road).
#include <string>
#include <string_view>
#include <vector>

#include "base/error.h"
#include "base/suggest.h"
#include "sim/config.h"

namespace sarad::sim {

namespace {

// lane-keeping-v0's and intersection-v1's default action: a ContinuousAction
// steering a BicycleVehicle ego within +-pi/3 rad (`dynamical`), with an
// acceleration axis when `longitudinal`.
ActionConfig bicycle_action(bool longitudinal) {
  constexpr double kPi = 3.14159265358979323846;
  ActionConfig a;
  a.type = ActionType::kContinuous;
  a.steering_range[0] = -kPi / 3;
  a.steering_range[1] = kPi / 3;
  a.longitudinal = longitudinal;
  a.lateral = true;
  a.dynamical = true;
  return a;
}

}  // namespace

const std::vector<std::string>& preset_names() {
  static const std::vector<std::string> names = {"highway-v0", "highway-fast-v0", "sarad", "merge-v0", "two-way-v0", "u-turn-v0", "roundabout-v0",
                                                 "merge-v1",   "u-turn-v1",  "roundabout-v1", "exit-v0", "exit-v1",
                                                 "merge-generic-v0", "roundabout-generic-v0", "merge-generic-v1",
                                                 "roundabout-generic-v1", "intersection-v0", "intersection-v1", "intersection-v2",
                                                 "intersection-multi-agent-v0", "intersection-multi-agent-v1",
                                                 "intersection-multi-agent-v2", "racetrack-v0", "racetrack-v1",
                                                 "racetrack-large-v0", "racetrack-large-v1", "racetrack-oval-v0",
                                                 "racetrack-oval-v1", "lane-keeping-v0", "parking-v0",
                                                 "parking-ActionRepeat-v0", "parking-parked-v0"};
  return names;
}

EnvConfig make_preset(std::string_view name) {
  // an id -v1 of these: the -v0 env class with ConnectedLaneNeighboursMixin
  for (const std::string_view base : {"merge", "u-turn", "roundabout", "exit", "merge-generic", "roundabout-generic",
                                      "racetrack", "racetrack-large", "racetrack-oval"}) {
    if (name.size() == base.size() + 3 && name.substr(0, base.size()) == base && name.substr(base.size()) == "-v1") {
      EnvConfig c = make_preset(std::string(base) + "-v0");
      c.preset = std::string(name);
      c.neighbour_vehicles_connected_lanes = true;
      return c;
    }
  }
  if (name == "intersection-v2" || name == "intersection-multi-agent-v2") {  // the ConnectedLane classes
    EnvConfig c = make_preset(name == "intersection-v2" ? "intersection-v0" : "intersection-multi-agent-v1");
    c.preset = std::string(name);
    c.neighbour_vehicles_connected_lanes = true;
    return c;
  }
  if (name == "intersection-v1") {  // ContinuousIntersectionEnv.default_config (docs/spec/intersection.md s.11)
    EnvConfig c = make_preset("intersection-v0");
    c.preset = std::string(name);
    c.observation.vehicles_count = 5;
    c.observation.features = {Feature::kPresence, Feature::kX,      Feature::kY,      Feature::kVx,
                              Feature::kVy,       Feature::kLongOff, Feature::kLatOff, Feature::kAngOff};
    c.action = bicycle_action(true);
    return c;
  }
  // MultiAgentIntersectionEnv (docs/spec/intersection.md s.1): two egos, a tuple of observations and of
  // actions; -v1 (and -v2) registered with the MultiAgentWrapper
  if (name == "intersection-multi-agent-v0" || name == "intersection-multi-agent-v1") {
    EnvConfig c = make_preset("intersection-v0");
    c.preset = std::string(name);
    c.multi_agent_observation = true;
    c.multi_agent_action = true;
    c.controlled_vehicles = 2;
    c.agents_wrapper = name == "intersection-multi-agent-v1";
    return c;
  }
  EnvConfig c;
  c.preset = std::string(name);
  if (name == "highway-v0") return c;
  if (name == "highway-fast-v0") {
    c.simulation_frequency = 5;
    c.lanes_count = 3;
    c.vehicles_count = 20;
    c.duration = 30;
    c.ego_spacing = 1.5;
    c.npc_collisions = false;
    return c;
  }
  if (name == "sarad") {
    c.lanes_count = 4;
    c.vehicles_count = 9;
    c.duration = 40;
    c.observation.vehicles_count = 10;
    c.observation.features = {Feature::kX, Feature::kY, Feature::kVx, Feature::kVy};
    return c;
  }
  if (name == "merge-v0" || name == "merge-generic-v0") {  // MergeEnv.default_config (docs/spec/merge.md s.1)
    c.scenario = Scenario::kMerge;
    c.high_speed_reward = 0.2;
    c.lane_change_reward = -0.05;
    if (name == "merge-v0") return c;
    // MergeGenericEnv's own keys (docs/spec/merge.md s.1, s.11)
    c.scenario = Scenario::kMergeGeneric;
    c.lanes_count = 2;
    c.vehicles_count = 3;
    return c;
  }
  if (name == "two-way-v0") {  // TwoWayEnv.default_config and its registration (docs/spec/two-way.md s.1)
    c.scenario = Scenario::kTwoWay;
    c.observation.type = ObservationType::kTimeToCollision;
    c.observation.horizon = 5;
    c.collision_reward = 0;
    c.high_speed_reward = 0.8;
    c.max_episode_steps = 15;
    return c;
  }
  if (name == "u-turn-v0") {  // UTurnEnv.default_config (docs/spec/u-turn.md s.1)
    c.scenario = Scenario::kUTurn;
    c.observation.type = ObservationType::kTimeToCollision;
    c.observation.horizon = 16;
    c.target_speeds = {8, 16, 24};
    c.screen_width = 789;
    c.screen_height = 289;
    c.duration = 10;
    c.left_lane_reward = 0.1;
    c.reward_speed_min = 8;
    c.reward_speed_max = 24;
    return c;
  }
  if (name == "roundabout-v0" || name == "roundabout-generic-v0") {  // RoundaboutEnv.default_config (docs/spec/roundabout.md s.1)
    c.scenario = Scenario::kRoundabout;
    c.observation.absolute = true;
    c.observation.features_range = {
        {Feature::kX, -100, 100}, {Feature::kY, -100, 100}, {Feature::kVx, -15, 15}, {Feature::kVy, -15, 15}};
    c.target_speeds = {0, 8, 16};
    c.collision_reward = -1;
    c.high_speed_reward = 0.2;
    c.right_lane_reward = 0;
    c.lane_change_reward = -0.05;
    c.duration = 11;
    c.normalize_reward = true;
    c.screen_width = 600;
    c.screen_height = 600;
    c.centering_position[0] = 0.5;
    c.centering_position[1] = 0.6;
    if (name == "roundabout-v0") return c;
    // RoundaboutGenericEnv's own keys (docs/spec/roundabout.md s.1, s.11)
    c.scenario = Scenario::kRoundaboutGeneric;
    c.roundabout_radius = 20;
    c.roundabout_lanes = 2;
    c.vehicles_count = 5;
    c.duration = 17;
    return c;
  }
  if (name == "exit-v0") {  // ExitEnv.default_config (docs/spec/exit.md s.1)
    c.scenario = Scenario::kExit;
    c.observation.type = ObservationType::kExit;
    c.observation.vehicles_count = 15;
    c.observation.features = {Feature::kPresence, Feature::kX,    Feature::kY,   Feature::kVx,
                              Feature::kVy,       Feature::kCosH, Feature::kSinH};
    c.observation.clip = false;
    c.target_speeds = {18, 24, 30};
    c.lanes_count = 6;
    c.collision_reward = 0;
    c.high_speed_reward = 0.1;
    c.right_lane_reward = 0;
    c.normalize_reward = true;
    c.goal_reward = 1;
    c.vehicles_count = 20;
    c.vehicles_density = 1.5;
    c.duration = 18;
    c.simulation_frequency = 5;
    c.scaling = 5;
    return c;
  }
  if (name == "parking-v0" || name == "parking-ActionRepeat-v0" || name == "parking-parked-v0") {
    // ParkingEnv.default_config and its two subclasses' (docs/spec/parking.md s.1)
    c.scenario = Scenario::kParking;
    c.observation = ObservationConfig{};
    c.observation.type = ObservationType::kKinematicsGoal;
    c.observation.features = {Feature::kX, Feature::kY, Feature::kVx, Feature::kVy, Feature::kCosH, Feature::kSinH};
    c.observation.scales = {100, 100, 5, 5, 1, 1};
    c.observation.normalize = false;
    c.action.type = ActionType::kContinuous;
    c.collision_reward = -5;
    c.simulation_frequency = 15;
    c.policy_frequency = 5;
    c.duration = 100;
    c.screen_width = 600;
    c.screen_height = 300;
    c.centering_position[0] = 0.5;
    c.centering_position[1] = 0.5;
    c.scaling = 7;
    c.vehicles_count = 0;
    if (name == "parking-ActionRepeat-v0") {
      c.policy_frequency = 1;
      c.duration = 20;
    }
    if (name == "parking-parked-v0") c.vehicles_count = 10;
    return c;
  }
  if (name == "intersection-v0") {  // IntersectionEnv.default_config (docs/spec/intersection.md s.1)
    c.scenario = Scenario::kIntersection;
    c.observation.vehicles_count = 15;
    c.observation.features = {Feature::kPresence, Feature::kX,    Feature::kY,   Feature::kVx,
                              Feature::kVy,       Feature::kCosH, Feature::kSinH};
    c.observation.features_range = {
        {Feature::kX, -100, 100}, {Feature::kY, -100, 100}, {Feature::kVx, -20, 20}, {Feature::kVy, -20, 20}};
    c.observation.absolute = true;
    c.target_speeds = {0, 4.5, 9};
    c.action.lateral = false;
    c.duration = 13;
    c.destination = "o1";
    c.controlled_vehicles = 1;
    c.initial_vehicle_count = 10;
    c.spawn_probability = 0.6;
    c.screen_width = 600;
    c.screen_height = 600;
    c.centering_position[0] = 0.5;
    c.centering_position[1] = 0.6;
    c.scaling = 5.5 * 1.3;
    c.collision_reward = -5;
    c.high_speed_reward = 1;
    c.arrived_reward = 1;
    c.reward_speed_min = 7;
    c.reward_speed_max = 9;
    c.normalize_reward = false;
    c.offroad_terminal = false;
    return c;
  }
  if (name == "racetrack-v0" || name == "racetrack-large-v0" || name == "racetrack-oval-v0") {
    // RacetrackEnv.default_config (docs/spec/racetrack.md s.1); the large and oval tracks inherit it
    c.scenario = name == "racetrack-v0" ? Scenario::kRacetrack
                 : name == "racetrack-large-v0" ? Scenario::kRacetrackLarge : Scenario::kRacetrackOval;
    c.observation.type = ObservationType::kOccupancyGrid;
    c.observation.features = {Feature::kPresence, Feature::kOnRoad};
    c.observation.grid_size[0][0] = c.observation.grid_size[1][0] = -18;
    c.observation.grid_size[0][1] = c.observation.grid_size[1][1] = 18;
    c.observation.grid_step[0] = c.observation.grid_step[1] = 3;
    c.observation.as_image = false;
    c.observation.align_to_vehicle_axes = true;
    c.action.type = ActionType::kContinuous;
    c.action.longitudinal = false;
    c.action.lateral = true;
    c.target_speeds = {0, 5, 10};
    c.simulation_frequency = 15;
    c.policy_frequency = 5;
    c.duration = 300;
    c.collision_reward = -1;
    c.lane_centering_cost = 4;
    c.lane_centering_reward = 1;
    c.action_reward = -0.3;
    c.controlled_vehicles = 1;
    c.other_vehicles = 1;
    c.screen_width = 600;
    c.screen_height = 600;
    c.centering_position[0] = 0.5;
    c.centering_position[1] = 0.5;
    c.speed_limit = 10;
    c.terminate_off_road = true;
    // RacetrackEnvOval's own keys
    c.oval_length = 100;
    c.oval_lanes = 3;
    c.block_lane = false;
    c.force_decision = false;
    return c;
  }
  if (name == "lane-keeping-v0") {  // LaneKeepingEnv.default_config and its registration (docs/spec/lane-keeping.md s.1)
    c.scenario = Scenario::kLaneKeeping;
    c.observation.type = ObservationType::kAttributes;
    c.action = bicycle_action(false);
    c.simulation_frequency = 10;
    c.policy_frequency = 10;
    c.state_noise = 0.05;
    c.derivative_noise = 0.05;
    c.screen_width = 600;
    c.screen_height = 250;
    c.scaling = 7;
    c.centering_position[0] = 0.4;
    c.centering_position[1] = 0.5;
    c.max_episode_steps = 200;
    return c;
  }
  std::string presets;
  for (const std::string& p : preset_names()) presets += (presets.empty() ? "" : ", ") + p;
  throw InputError("unknown env preset '" + std::string(name) + "'" + did_you_mean(name, preset_names()) +
                   "; presets: " + presets);
}

}  // namespace sarad::sim
