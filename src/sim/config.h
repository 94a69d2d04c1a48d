// Configuration of a highway environment, with highway-env's key names.
//
// An EnvConfig is built from a preset (highway-v0, highway-fast-v0, sarad,
// merge-v0, ...) and then overridden key by key with highway-env's own JSON config
// (nested "observation" and "action" objects included); a key the preset's
// scenario does not read is an error. See spec/highway-env.md s.1 and
// docs/spec/merge.md s.1.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sim/action.h"
#include "sim/driver_class.h"

namespace sarad::sim {

// The observation type (highway-env's observation "type"): Kinematics
// (spec s.9), TimeToCollision (docs/spec/road-network.md s.12), exit's
// ExitObservation (Kinematics with the ego row's x its s on the exit lane, s.11)
// OccupancyGrid (docs/spec/road-network.md s.17), LidarObservation (s.18),
// GrayscaleObservation (s.19), parking's KinematicsGoal (docs/spec/parking.md
// s.4: the ego's features and its goal's, each over its scale) or
// lane-keeping's AttributesObservation (docs/spec/lane-keeping.md s.4).
enum class ObservationType {
  kKinematics, kTimeToCollision, kExit, kOccupancyGrid, kLidar, kGrayscale, kKinematicsGoal, kAttributes
};

// AttributesObservation's attributes: LaneKeepingEnv's properties of those
// names, each a (4, 1) float64 array.
enum class Attribute { kState, kDerivative, kReferenceState };
const char* attribute_name(Attribute a);

// Vehicle features (Vehicle.to_dict; spec s.9), and OccupancyGrid's on-road
// layer (no vehicle feature: only OccupancyGrid's features may name it).
enum class Feature { kPresence, kX, kY, kVx, kVy, kHeading, kCosH, kSinH, kLongOff, kLatOff, kAngOff, kOnRoad };

// features_range's entry for one feature: [low, high] maps onto [-1, 1].
struct FeatureScale {
  Feature feature;
  double low, high;
  bool operator==(const FeatureScale&) const = default;
};

const char* feature_name(Feature f);

struct ObservationConfig {
  ObservationType type = ObservationType::kKinematics;
  // TimeToCollision: the grid's time span [s] (time bins of 1 / policy_frequency)
  double horizon = 10;
  // Kinematics (the keys below)
  int vehicles_count = 5;  // rows, ego included
  std::vector<Feature> features = {Feature::kPresence, Feature::kX, Feature::kY, Feature::kVx,
                                   Feature::kVy};
  bool absolute = false;    // other rows relative to the ego when false
  bool normalize = true;    // each feature of features_range onto [-1, 1] (Lidar: see below)
  // Empty: highway-env's default, x +-200 m, y +-4 m per lane of the ego's
  // road at reset, vx and vy +-80 m/s. Otherwise exactly these features.
  std::vector<FeatureScale> features_range;
  bool clip = true;         // clip normalised features to [-1, 1]
  bool see_behind = false;  // when false, only vehicles with dx > -10 m
  bool include_obstacles = true;  // road objects as rows (always only those with dx > -10 m)
  // KinematicsGoal: each feature is divided by its scale (one per feature;
  // features and scales are the only keys it reads)
  std::vector<double> scales;
  // OccupancyGrid (with features, features_range, absolute = false and clip
  // above; its features default to presence, vx, vy, on_road and an empty
  // features_range means vx and vy +-80 m/s)
  double grid_size[2][2] = {{-27.5, 27.5}, {-27.5, 27.5}};  // [m] [[x min, x max], [y min, y max]]
  double grid_step[2] = {5, 5};                            // [m] a cell's size along x and y
  bool align_to_vehicle_axes = false;  // the grid in the ego's frame (else the world's axes)
  bool as_image = false;               // uint8 cells (clip(v, -1, 1) + 1) / 2 * 255
  // LidarObservation (with normalize above: distances and speeds / maximum_range)
  int cells = 16;             // rays, evenly spaced from angle 0
  double maximum_range = 60;  // [m]
  // GrayscaleObservation (observation_shape, stack_size and weights have no
  // default there: a config must give them)
  int image_width = 0, image_height = 0;  // [px] observation_shape (W, H); 0: not given
  int stack_size = 0;                     // frames stacked, the newest last; 0: not given
  std::optional<std::array<double, 3>> weights;  // a pixel's grey: weights . (r, g, b)
  std::optional<double> image_scaling;         // [px/m] scaling; empty: the env's
  std::optional<std::array<double, 2>> image_centering;  // centering_position; empty: the env's
  // AttributesObservation: the attributes in the observation's (the Dict's) order, distinct
  std::vector<Attribute> attributes = {Attribute::kState, Attribute::kDerivative, Attribute::kReferenceState};

  bool operator==(const ObservationConfig&) const = default;
};

// The highway-env scenario an env runs: its road, scene creation, reward
// and termination (HighwayEnv, MergeEnv, TwoWayEnv, UTurnEnv, RoundaboutEnv, ExitEnv,
// MergeGenericEnv, RoundaboutGenericEnv, IntersectionEnv, RacetrackEnv,
// RacetrackEnvLarge, RacetrackEnvOval, LaneKeepingEnv, ParkingEnv).
enum class Scenario {
  kHighway, kMerge, kTwoWay, kUTurn, kRoundabout, kExit, kMergeGeneric, kRoundaboutGeneric, kIntersection,
  kRacetrack, kRacetrackLarge, kRacetrackOval, kLaneKeeping, kParking
};
inline bool is_racetrack(Scenario s) {
  return s == Scenario::kRacetrack || s == Scenario::kRacetrackLarge || s == Scenario::kRacetrackOval;
}

// The most egos an intersection config may ask for (controlled_vehicles).
inline constexpr int kMaxControlledVehicles = 16;

struct EnvConfig {
  std::string preset = "highway-v0";
  Scenario scenario = Scenario::kHighway;  // set by the preset
  // behaviour (lanes_count .. npc_collisions but duration: highway only)
  int simulation_frequency = 15;  // [Hz]
  int policy_frequency = 1;       // [Hz]
  int lanes_count = 4;      // highway, merge-generic (its highway lanes)
  int vehicles_count = 50;  // other vehicles, the ego excluded (highway; the generic roads: at most so many)
  double duration = 40;     // [s] truncation time (highway, u-turn, roundabout, exit, intersection)
  double ego_spacing = 2;
  double vehicles_density = 1;
  std::optional<int> initial_lane_id;  // random lane when empty (highway; exit: accepted, never read)
  // Collision checks between two non-ego vehicles. False in highway-fast-v0.
  // (A sarad key; highway-env sets it per env class.)
  bool npc_collisions = true;
  // reward
  double collision_reward = -1;
  double right_lane_reward = 0.1;
  double high_speed_reward = 0.4;
  double lane_change_reward = 0;  // highway, exit: accepted for compatibility, never used; merge: a term
  double merging_speed_reward = -0.5;  // merge only
  double left_lane_reward = 0.2;       // two-way and u-turn only
  double left_lane_constraint = 1;     // two-way: accepted for compatibility, never used
  double goal_reward = 1;              // exit only
  double arrived_reward = 1;           // intersection only: the reward once arrived
  // parking (docs/spec/parking.md s.1): compute_reward's weights of x, y,
  // vx, vy, cos_h, sin_h; success while compute_reward > -success_goal_reward;
  // the four walls
  std::vector<double> reward_weights = {1, 0.3, 0, 0, 0.02, 0.02};
  double success_goal_reward = 0.12;
  bool add_walls = true;
  double parking_steering_range = 0.7853981633974483;  // [rad] its top-level steering_range (np.deg2rad(45)): kept, never read
  double reward_speed_min = 20;   // reward_speed_range[0] [m/s]
  double reward_speed_max = 30;   // reward_speed_range[1] [m/s]
  bool normalize_reward = true;   // highway, u-turn, roundabout, exit, intersection (merge always normalises)
  bool offroad_terminal = false;  // highway, intersection (u-turn, exit: accepted, never read)
  // roundabout: the exit (0 exr, 1 sxr, 2 nxr) of the vehicle coming round
  // the ring; roundabout-generic: of every other vehicle (3 wxr too); drawn
  // when empty
  std::optional<int> incoming_vehicle_destination;
  // merge-generic: the sections of the road [m] (docs/spec/merge.md s.2, s.11)
  double before_merge_length = 150;    // > 0
  double converge_merge_length = 80;   // > 0
  double parallel_merge_length = 80;   // > 0
  double after_merge_length = 150;     // >= 90
  // roundabout-generic: the inner lane's radius [m] (> 0) and the ring's lanes (>= 1)
  double roundabout_radius = 20;
  int roundabout_lanes = 2;
  // intersection (docs/spec/intersection.md s.1): the egos' destination node
  // ("o0".."o3"; empty: "o" + integers(1, 4) drawn per ego), the scene's
  // spawn attempts before the warm-up plus one, the per-step spawn
  // probability and the controlled vehicles (the egos)
  std::string destination = "o1";
  int initial_vehicle_count = 10;
  double spawn_probability = 0.6;
  int controlled_vehicles = 1;  // 1 but on intersection (1..kMaxControlledVehicles there)
  // racetrack (docs/spec/racetrack.md s.1): the reward's weights and the
  // lane centring cost, the other vehicles (at most this many; 0: none, not
  // even the front vehicle), the large track's speed limit [m/s] (the
  // others: accepted, never read), whether leaving the road terminates; the
  // oval's straight length [m] (> 0), lanes (>= 1) and its obstacles
  double lane_centering_cost = 4;
  double lane_centering_reward = 1;
  double action_reward = -0.3;
  int other_vehicles = 1;
  double speed_limit = 10;
  bool terminate_off_road = true;
  double oval_length = 100;  // "length"
  int oval_lanes = 3;        // "no_lanes"
  bool block_lane = false;      // 8 obstacles on the middle lane
  bool force_decision = false;  // 4 obstacles on the first and third lanes
  // lane-keeping: the half-widths of the uniform noise on the state and
  // derivative attributes (>= 0)
  double state_noise = 0.05;
  double derivative_noise = 0.05;
  // Road.neighbour_vehicles also searches the next and previous connected
  // lanes (the -v1 ids' ConnectedLaneNeighboursMixin; docs/spec/road-network.md s.4)
  bool neighbour_vehicles_connected_lanes = false;
  // the other vehicles' class (other_vehicles_type; every scenario)
  DriverClass other_vehicles_type = DriverClass::kIdm;
  // observation and action
  ObservationConfig observation;
  std::vector<double> target_speeds = {20, 25, 30};  // DiscreteMetaAction speeds [m/s]
  // the action type and its keys (DiscreteMetaAction's longitudinal and
  // lateral options too: which meta actions it has; not both false)
  ActionConfig action;
  // MultiAgentObservation: `observation` is its observation_config, observed
  // by every controlled vehicle (HighwayEnv::observation_agents blocks).
  // MultiAgentAction: `action` is its action_config, one action per
  // controlled vehicle (HighwayEnv::step of a vector of actions).
  bool multi_agent_observation = false;
  bool multi_agent_action = false;
  // The MultiAgentWrapper gym.make adds (intersection-multi-agent-v1, -v2):
  // the step's reward and terminated are agents_rewards and
  // agents_terminated. Set by the preset, not a highway-env config key.
  bool agents_wrapper = false;
  // rendering keys kept so a highway-env config round-trips (used by renderers)
  int screen_width = 600;
  int screen_height = 150;
  double centering_position[2] = {0.3, 0.5};
  double scaling = 5.5;

  // The TimeLimit gym.make wraps the id in (register's max_episode_steps):
  // truncated from this many policy steps on; 0: none. Set by the preset
  // (two-way-v0: 15), not a highway-env config key.
  int max_episode_steps = 0;

  // Number of simulation sub-steps per policy step.
  int frames_per_action() const { return simulation_frequency / policy_frequency; }

  bool operator==(const EnvConfig&) const = default;
};

// The preset's config. Throws InputError naming the preset when unknown.
EnvConfig make_preset(std::string_view name);
const std::vector<std::string>& preset_names();

// Overrides keys from a JSON object in highway-env's format. `source` names
// where the text came from for error messages ("--config", a file name).
// Throws InputError naming the key and value on an unknown key, a wrong type
// or an out-of-range value. The config is checked as a whole afterwards.
void apply_config_json(EnvConfig* config, std::string_view json_text, std::string_view source);

// Checks cross-key constraints; throws InputError.
void validate(const EnvConfig& config);

// The config as highway-env's JSON object (every key written out).
std::string config_to_json(const EnvConfig& config);

}  // namespace sarad::sim
