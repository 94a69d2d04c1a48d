#include "sim/highway_env.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "base/error.h"
#include "sim/collision.h"
#include "sim/observation.h"
#include "sim/state_io.h"
#include "sim/traffic.h"

namespace sarad::sim {
namespace {

constexpr double kPerceptionDistance = 5 * kMaxSpeed;  // [m]

// The features Vehicle.to_dict has and Obstacle.to_dict lacks.
bool is_vehicle_only(Feature f) {
  return f == Feature::kHeading || f == Feature::kLongOff || f == Feature::kLatOff || f == Feature::kAngOff;
}

}  // namespace

HighwayEnv::HighwayEnv(EnvConfig config) : config_(std::move(config)) {
  validate(config_);
  rules_ = make_scenario_rules(config_);
  road_ = rules_->road();
  // DiscreteMetaAction's ids (the other types have ids or values of their own)
  actions_ = config_.action.type == ActionType::kDiscreteMeta ? sim::action_set(config_.action.longitudinal, config_.action.lateral)
                                                              : sim::action_set(true, true);
  idm_constants_ = rules_->idm_constants();
  warm_up_substeps_ = rules_->warm_up_substeps(config_);
  state_.road = road_;
  if (config_.observation.type == ObservationType::kTimeToCollision) {
    const int bins = ttc_time_bins(config_);
    observation_shape_ = {kTtcSpeeds, kTtcLanes, bins};
    observation_rows_ = kTtcSpeeds * kTtcLanes;
    observation_columns_ = bins;
  } else if (config_.observation.type == ObservationType::kLidar) {
    observation_shape_ = {config_.observation.cells, 2};
    observation_rows_ = config_.observation.cells;
    observation_columns_ = 2;
  } else if (config_.observation.type == ObservationType::kGrayscale) {
    const ObservationConfig& oc = config_.observation;
    observation_shape_ = {oc.stack_size, oc.image_width, oc.image_height};
    observation_rows_ = oc.stack_size * oc.image_width;
    observation_columns_ = oc.image_height;
  } else if (config_.observation.type == ObservationType::kAttributes) {
    const int attributes = static_cast<int>(config_.observation.attributes.size());
    observation_shape_ = {attributes, kAttributeRows, 1};
    observation_rows_ = attributes * kAttributeRows;
    observation_columns_ = 1;
  } else if (config_.observation.type == ObservationType::kOccupancyGrid) {
    const GridShape grid = occupancy_grid_shape(config_.observation);
    observation_shape_ = {grid.layers, grid.x_cells, grid.y_cells};
    observation_rows_ = grid.layers * grid.x_cells;
    observation_columns_ = grid.y_cells;
  } else if (config_.observation.type == ObservationType::kKinematicsGoal) {
    observation_rows_ = kGoalObservationRows;
    observation_columns_ = static_cast<int>(config_.observation.features.size());
    observation_shape_ = {observation_rows_, observation_columns_};
  } else {
    observation_rows_ = config_.observation.vehicles_count;
    observation_columns_ = static_cast<int>(config_.observation.features.size());
    observation_shape_ = {observation_rows_, observation_columns_};
  }
  if (config_.observation.type == ObservationType::kExit) {  // lane ("1", "2", -1)
    const LaneId first = road_->lane_id("1", "2", 0);
    ego_x_lane_ = first + road_->lanes_on_road(first) - 1;
  }
  ego_speeds_ = ego_speed_bounds(config_.action);
  observation_agents_ = config_.multi_agent_observation ? config_.controlled_vehicles : 1;
  observation_.assign(static_cast<size_t>(observation_agents_) * observation_rows() * observation_columns(), 0.0f);
  if (observation_is_float64(config_.observation)) float64_observation_.assign(observation_.size(), 0.0);
  result_.observation = &observation_;
  state_.rng = NumpyGenerator::from_entropy();
  reset();
}

const Observation& HighwayEnv::reset(uint64_t seed) {
  state_.rng = NumpyGenerator(seed);
  return reset();
}

const Observation& HighwayEnv::reset() {
  // AbstractEnv.reset's two define_spaces() before its observation: each
  // observes (AttributesObservation.space()), drawing its noise
  if (config_.observation.type == ObservationType::kAttributes) {
    for (int k = 0; k < 2 * attribute_draws(config_.observation); ++k) state_.rng.random();
  }
  state_.vehicles = rules_->make_scene(config_, &state_.rng);
  if (warm_up_substeps_ > 0) {
    road_order_.locate(*road_, &state_.vehicles);
    const double dt = 1.0 / config_.simulation_frequency;
    for (int k = 1; k <= warm_up_substeps_; ++k) substep(dt, k);
  }
  rules_->finish_scene(config_, &state_);
  start_episode();
  return observation_;
}

void HighwayEnv::start_episode() {
  // the scenario made MDPVehicle egos; action_type.vehicle_class is a plain Vehicle for the others
  if (config_.action.type != ActionType::kDiscreteMeta) {
    for (Vehicle& v : state_.vehicles) {
      if (v.is_ego) make_plain_vehicle(&v);
    }
  }
  road_order_.locate(*road_, &state_.vehicles);
  state_.time = 0;
  state_.steps = 0;
  state_.bicycle = {};
  state_.frames.clear();  // a fresh frame stack (highway-env makes a new observation at reset)
  result_.action = kIdle;
  result_.action_norm = 0;
  result_.is_success.reset();
  set_column_scales();
  take_observation();
}

void HighwayEnv::take_observation() {
  if (config_.observation.type == ObservationType::kAttributes) observe_attributes(config_, &state_);
  observe();
}

void HighwayEnv::set_column_scales() {
  const ObservationConfig& oc = config_.observation;
  const size_t columns = oc.features.size();
  column_scales_.assign(observation_agents_ * columns, ColumnScale{});
  for (size_t k = 0; k < column_scales_.size(); ++k) {
    const size_t col = k % columns;
    const Feature f = oc.features[col];
    ColumnScale& scale = column_scales_[k];
    if (!oc.features_range.empty()) {
      for (const FeatureScale& given : oc.features_range) {
        if (given.feature == f) scale = {true, given.low, given.high};
      }
      continue;
    }
    // highway-env's default, from the observer's road at the first observation
    const Vehicle& observer = state_.vehicles[observation_agents_ > 1 ? state_.ego_index(static_cast<int>(k / columns))
                                                                      : state_.ego_index()];
    const double y_range = Road::kLaneWidth * road_->lanes_on_road(observer.lane);
    switch (f) {
      case Feature::kX: scale = {true, -kPerceptionDistance, kPerceptionDistance}; break;
      case Feature::kY: scale = {true, -y_range, y_range}; break;
      case Feature::kVx:
      case Feature::kVy: scale = {true, -80.0, 80.0}; break;
      default: break;
    }
  }
}

const Observation& HighwayEnv::reset(const Scene& scene) {
  if (config_.scenario != Scenario::kHighway)
    throw InputError(scene.source + ": scene files place vehicles on highway's road, not " + config_.preset + "'s");
  const RoadNetwork& road = *road_;
  std::vector<Vehicle> vehicles;
  auto place = [&](const SceneVehicle& s, const std::string& name) {
    if (s.lane && (*s.lane < 0 || *s.lane >= config_.lanes_count))
      throw InputError(name + ": lane " + std::to_string(*s.lane) + " is not on a " +
                       std::to_string(config_.lanes_count) + "-lane road");
    const double y = s.y ? *s.y : road.lane(*s.lane).position(s.x, 0).y;
    Vehicle v = make_vehicle(road, {s.x, y}, s.heading, s.speed);
    if (s.target_lane) v.target_lane = *s.target_lane;
    if (s.target_speed) v.target_speed = *s.target_speed;
    if (const std::string problem = vehicle_problem(v, road); !problem.empty())
      throw InputError(name + ": " + problem);
    return v;
  };
  Vehicle ego = place(scene.ego, scene.source + ": ego");
  make_ego(config_.target_speeds, &ego);
  vehicles.push_back(ego);
  for (size_t k = 0; k < scene.others.size(); ++k) {
    const SceneVehicle& s = scene.others[k];
    Vehicle v = place(s, scene.source + ": others[" + std::to_string(k) + "]");
    set_driver_class(config_.other_vehicles_type, &v);  // the class's parameters, not drawn
    v.delta = s.delta.value_or(4.0);
    v.timer = s.timer ? *s.timer : initial_timer(v.position());
    v.check_collisions = config_.npc_collisions;
    vehicles.push_back(v);
  }
  state_.vehicles = std::move(vehicles);
  start_episode();
  return observation_;
}

void HighwayEnv::restore(const EnvState& state) {
  state_ = state;
  state_.road = road_;
  road_order_.locate(*road_, &state_.vehicles);
  const ObservationConfig& oc = config_.observation;
  if (oc.type == ObservationType::kGrayscale &&
      state_.frames.size() == static_cast<size_t>(oc.stack_size) * oc.image_width * oc.image_height) {
    std::copy(state_.frames.begin(), state_.frames.end(), observation_.begin());  // the stack as it was
    return;
  }
  observe();  // (a state without this env's stack starts a fresh one)
}


template <typename Act>
const StepResult& HighwayEnv::run_step(const TakenAction& action, const Act& act) {
  const RoadNetwork& road = *road_;
  const int frames = config_.frames_per_action();
  const double dt = 1.0 / config_.simulation_frequency;
  state_.time += 1.0 / config_.policy_frequency;
  rules_->before_action(config_, &state_);
  act();
  const bool observe_first = rules_->observes_before_moving();
  if (observe_first) take_observation();
  for (int frame = 0; frame < frames; ++frame) {
    substep(dt, warm_up_substeps_ + state_.steps + 1);
    ++state_.steps;
    if (frame_observer_) frame_observer_(state_);
  }
  if (!observe_first) take_observation();
  result_.action = action.id;
  result_.action_norm = action.norm;
  evaluate_step_outcome();
  if (rules_->after_step(config_, &state_)) road_order_.locate(road, &state_.vehicles);
  return result_;
}

void HighwayEnv::substep(double dt, int64_t road_step) {
  const RoadNetwork& road = *road_;
  act_all(road, &state_.vehicles, road_order_, config_.neighbour_vehicles_connected_lanes, idm_constants_);
  rules_->before_move(config_, road_step, &state_);
  integrate_all(dt, ego_speeds_, config_.action.dynamical ? &state_.bicycle : nullptr, &state_.vehicles);
  road_order_.locate(road, &state_.vehicles);
  resolve_collisions(dt, &state_.vehicles, &road_order_, &collision_pairs_);
}

void HighwayEnv::check_action_id(int action, int agent) const {
  auto who = [agent] { return agent < 0 ? std::string("action") : "action of agent " + std::to_string(agent); };
  if (config_.action.type == ActionType::kContinuous)
    throw InputError("a ContinuousAction env takes its " + who() + " as values in [-1, 1], not the id " +
                     std::to_string(action));
  const int count = config_.action.type == ActionType::kDiscreteMeta ? actions_.count : discrete_action_count(config_.action);
  if (action < 0 || action >= count) {
    const std::string range = who() + " must be in 0.." + std::to_string(count - 1) + ", got " + std::to_string(action);
    if (agent < 0) throw std::out_of_range(range);
    throw InputError(range);
  }
}

void HighwayEnv::check_action_values(const ContinuousValues& action, int agent) const {
  if (config_.action.type != ActionType::kContinuous)
    throw InputError(std::string("a ") + action_type_name(config_.action.type) + " env takes " +
                     (agent < 0 ? "an action id" : "action ids") + ", not continuous values");
  if (const std::string problem = continuous_action_problem(config_.action, action); !problem.empty())
    throw InputError(agent < 0 ? problem : "action of agent " + std::to_string(agent) + ": " + problem);
}

void HighwayEnv::refuse_multi_agent_action() const {
  if (config_.multi_agent_action)
    throw InputError("a MultiAgentAction env takes one action per agent (" + std::to_string(action_agents()) +
                     "), not a single action");
}

const StepResult& HighwayEnv::step(int action) {
  refuse_multi_agent_action();
  check_action_id(action, -1);
  Vehicle* ego = &state_.ego();
  if (config_.action.type == ActionType::kDiscreteMeta)
    return run_step(taken_action(action), [&] { apply_meta_action(*road_, config_.target_speeds, actions_.meta[action], ego); });
  const ContinuousValues values = discrete_action_values(config_.action, action);
  return run_step(taken_action(action), [&] { apply_command(values, ego); });
}

const StepResult& HighwayEnv::step(const ContinuousValues& action) {
  refuse_multi_agent_action();
  check_action_values(action, -1);
  Vehicle* ego = &state_.ego();
  return run_step(taken_action(action), [&] { apply_command(action, ego); });
}

namespace {

// The action count a MultiAgentAction step needs.
void check_agent_count(size_t given, int agents) {
  if (given != static_cast<size_t>(agents))
    throw InputError("a MultiAgentAction step takes one action per agent: " + std::to_string(agents) + " actions, got " +
                     std::to_string(given));
}

}  // namespace

const StepResult& HighwayEnv::step(const std::vector<int>& actions) {
  if (!config_.multi_agent_action) throw InputError("one action per agent is for a MultiAgentAction env");
  check_agent_count(actions.size(), action_agents());
  for (size_t k = 0; k < actions.size(); ++k) check_action_id(actions[k], static_cast<int>(k));
  // MultiAgentAction.act: each agent's action type acts on its vehicle, in order; the reward terms' action
  // the first agent's (intersection's terms read none)
  return run_step(taken_action(actions[0]), [&] {
    for (int k = 0; k < static_cast<int>(actions.size()); ++k) {
      Vehicle* ego = &state_.vehicles[state_.ego_index(k)];
      if (config_.action.type == ActionType::kDiscreteMeta)
        apply_meta_action(*road_, config_.target_speeds, actions_.meta[actions[k]], ego);
      else
        apply_command(discrete_action_values(config_.action, actions[k]), ego);
    }
  });
}

// Vehicle.act(action): the command held until the next.
void HighwayEnv::apply_command(const ContinuousValues& values, Vehicle* ego) const {
  const Command command = continuous_command(config_.action, values);
  ego->acceleration = command.acceleration;
  ego->steering = command.steering;
}

// DiscreteMetaAction ids stand for the meta actions of action_set(); the other
// types' ids (and reward_action of continuous values) reach the rules as they are.
RewardTerms HighwayEnv::reward_terms(const TakenAction& action) const {
  if (config_.action.type != ActionType::kDiscreteMeta) return rules_->reward_terms(state_, config_, action);
  return rules_->reward_terms(state_, config_, {actions_.meta[action.id], action.norm});
}

void HighwayEnv::evaluate_step_outcome() {
  const Vehicle& ego = state_.ego();
  result_.rewards = reward_terms();
  const StepOutcome outcome = rules_->outcome(state_, config_, result_.rewards);
  result_.reward = outcome.reward;
  result_.terminated = outcome.terminated;
  result_.truncated = outcome.truncated;
  result_.is_success = outcome.is_success;
  result_.agents_rewards = outcome.agents_rewards;
  result_.agents_terminated = outcome.agents_terminated;
  result_.speed = ego.speed;
  result_.crashed = ego.crashed;
}

AvailableActions HighwayEnv::available_actions() const { return available_actions_of(state_.ego()); }

AvailableActions HighwayEnv::available_actions(int agent) const {
  return available_actions_of(state_.vehicles[state_.ego_index(agent)]);
}

AvailableActions HighwayEnv::available_actions_of(const Vehicle& ego) const {
  AvailableActions out;
  if (config_.action.type != ActionType::kDiscreteMeta) return out;
  auto add = [&](int meta) {
    const int id = actions_.id_of(meta);
    if (id >= 0) out.ids[out.count++] = id;
  };
  add(kIdle);
  const RoadNetwork::SideLanes sides = road_->side_lanes(ego.lane);
  for (int k = 0; k < sides.count; ++k) {
    if (!road_->lane(sides.ids[k]).is_reachable_from(ego.position())) continue;
    add(sides.ids[k] < ego.lane ? kLaneLeft : kLaneRight);
  }
  if (ego.speed_index < static_cast<int>(config_.target_speeds.size()) - 1) add(kFaster);
  if (ego.speed_index > 0) add(kSlower);
  return out;
}

void close_vehicles(const EnvState& state, int observer, bool see_behind, bool include_obstacles,
                    std::vector<int>* out) {
  const std::vector<Vehicle>& vehicles = state.vehicles;
  const Vehicle& ego = vehicles[observer];
  const RoadNetwork& road = *state.road;
  // |lane distance| of each candidate, the sort key, computed once
  thread_local std::vector<double> keys;
  out->clear();
  keys.clear();
  for (int k = 0; k < static_cast<int>(vehicles.size()); ++k) {
    if (k == observer) continue;
    const Vehicle& v = vehicles[k];
    if (v.is_obstacle && !include_obstacles) break;  // objects come last
    const double dx = v.x - ego.x, dy = v.y - ego.y;
    if (!(std::sqrt(dx * dx + dy * dy) < kPerceptionDistance)) continue;
    const double d = lane_distance(road, ego, v);
    if ((!see_behind || v.is_obstacle) && !(-2 * Road::kVehicleLength < d)) continue;
    out->push_back(k);
    keys.push_back(std::fabs(d));
  }
  // stable insertion sort by key: few candidates, and no allocation
  for (size_t k = 1; k < out->size(); ++k) {
    const int item = (*out)[k];
    const double key = keys[k];
    size_t at = k;
    for (; at > 0 && key < keys[at - 1]; --at) {
      (*out)[at] = (*out)[at - 1];
      keys[at] = keys[at - 1];
    }
    (*out)[at] = item;
    keys[at] = key;
  }
}

FeatureRange feature_range(Feature f, const ObservationConfig& oc) {
  constexpr float kInf = std::numeric_limits<float>::infinity();
  constexpr float kPi = static_cast<float>(M_PI);  // rounds up: holds every wrapped angle
  switch (f) {
    case Feature::kPresence: return {0, 1};
    case Feature::kCosH:
    case Feature::kSinH: return {-1, 1};
    case Feature::kAngOff: return {-kPi, kPi};
    case Feature::kX:
    case Feature::kY:
    case Feature::kVx:
    case Feature::kVy: {
      const bool scaled = oc.features_range.empty() ||
                          std::any_of(oc.features_range.begin(), oc.features_range.end(),
                                      [f](const FeatureScale& s) { return s.feature == f; });
      if (oc.normalize && oc.clip && scaled) return {-1, 1};
      return {-kInf, kInf};
    }
    case Feature::kHeading:
    case Feature::kLongOff:
    case Feature::kLatOff:
    case Feature::kOnRoad: return {-kInf, kInf};
  }
  return {-kInf, kInf};
}

// MultiAgentObservation: each agent's observation, agent after agent; else the first ego's.
void HighwayEnv::observe() {
  if (observation_agents_ == 1) {
    observe_one(0, state_.ego_index(), observation_.data());
    return;
  }
  const size_t block = static_cast<size_t>(observation_rows_) * observation_columns_;
  for (int agent = 0; agent < observation_agents_; ++agent)
    observe_one(agent, state_.ego_index(agent), observation_.data() + agent * block);
}

// KinematicObservation.observe (spec s.9), ExitObservation's (vehicles
// only, the ego row's x its s on ego_x_lane_), TimeToCollision, OccupancyGrid,
// Lidar, AttributesObservation, KinematicsGoal or Grayscale (state.ego()'s view:
// never under MultiAgentObservation), for the observer_vehicle `observer`.
void HighwayEnv::observe_one(int agent, int observer, float* out) {
  const ObservationConfig& oc = config_.observation;
  if (oc.type == ObservationType::kTimeToCollision) {
    observe_time_to_collision(state_, observer, config_, &grid_, out);
    return;
  }
  if (oc.type == ObservationType::kOccupancyGrid) {
    observe_occupancy_grid(state_, observer, oc, &grid_, out);
    return;
  }
  if (oc.type == ObservationType::kLidar) {
    observe_lidar(state_, observer, oc, out);
    return;
  }
  if (observation_is_float64(oc)) {  // float64_observation_, then `out` its float32 copy
    if (oc.type == ObservationType::kAttributes)  // taken by take_observation, kept in the state
      std::copy_n(state_.attribute_observation.begin(), float64_observation_.size(), float64_observation_.begin());
    else
      observe_kinematics_goal(state_, oc, float64_observation_.data());
    std::copy(float64_observation_.begin(), float64_observation_.end(), out);
    return;
  }
  if (oc.type == ObservationType::kGrayscale) {
    observe_grayscale(config_, &state_, &picture_);
    std::copy(state_.frames.begin(), state_.frames.end(), out);
    return;
  }
  const std::vector<Vehicle>& vehicles = state_.vehicles;
  const Vehicle& ego = vehicles[observer];
  const int columns = observation_columns();
  const ColumnScale* scales = column_scales_.data() + static_cast<size_t>(agent) * columns;
  const bool exit = oc.type == ObservationType::kExit;
  close_vehicles(state_, observer, oc.see_behind, oc.include_obstacles && !exit, &scratch_);
  const int rows = std::min<int>(oc.vehicles_count, 1 + static_cast<int>(scratch_.size()));

  std::fill(out, out + static_cast<size_t>(observation_rows_) * columns, 0.0f);
  for (int row = 0; row < rows; ++row) {
    const Vehicle& v = row == 0 ? ego : vehicles[scratch_[row - 1]];
    const bool relative = row > 0 && !oc.absolute;
    for (int col = 0; col < columns; ++col) {
      double value = vehicle_feature(oc.features[col], v, ego, relative, *road_);
      if (exit && row == 0 && oc.features[col] == Feature::kX)
        value = road_->lane(ego_x_lane_).local_coordinates(ego.position()).s;
      // Obstacle.to_dict has no heading or lane offsets: pandas fills NaN
      if (v.is_obstacle && is_vehicle_only(oc.features[col])) value = std::numeric_limits<double>::quiet_NaN();
      if (oc.normalize && scales[col].active) {
        value = lmap(value, scales[col].low, scales[col].high, -1, 1);
        if (oc.clip) value = std::min(std::max(value, -1.0), 1.0);
      }
      out[static_cast<size_t>(row) * columns + col] = static_cast<float>(value);
    }
  }
}

}  // namespace sarad::sim
