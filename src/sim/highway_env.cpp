#include "sim/highway_env.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

#include "base/error.h"
#include "sim/collision.h"
#include "sim/observation.h"
#include "sim/roundabout.h"
#include "sim/state_io.h"
#include "sim/two_way.h"
#include "sim/u_turn.h"
#include "sim/traffic.h"

namespace sarad::sim {
namespace {

constexpr double kPerceptionDistance = 5 * kMaxSpeed;  // [m]
constexpr double kInitialEgoSpeed = 25;           // [m/s]
constexpr const char* kActionNames[kNumActions] = {"LANE_LEFT", "IDLE", "LANE_RIGHT", "FASTER", "SLOWER"};

// The features Vehicle.to_dict has and Obstacle.to_dict lacks.
bool is_vehicle_only(Feature f) {
  return f == Feature::kHeading || f == Feature::kLongOff || f == Feature::kLatOff || f == Feature::kAngOff;
}

// utils.lmap
double lmap(double v, double x0, double x1, double y0, double y1) { return y0 + (v - x0) * (y1 - y0) / (x1 - x0); }

// Vehicle.create_random on the road `lane` belongs to: `speed` (drawn from
// the lane's speed limit when empty), placed `spacing`-scaled ahead of the
// foremost vehicle (along the lane) with one uniform draw (spec s.3).
Vehicle create_random(const RoadNetwork& road, LaneId lane, std::optional<double> speed, double spacing,
                      const std::vector<Vehicle>& vehicles, NumpyGenerator* rng) {
  const Lane& l = road.lane(lane);
  if (!speed) speed = rng->uniform(0.7 * l.speed_limit(), 0.8 * l.speed_limit());
  const double offset = spacing * (12 + 1.0 * *speed) * std::exp(-5.0 / 40 * road.lanes_on_road(lane));
  double x0 = 3 * offset;
  if (!vehicles.empty()) {
    x0 = l.local_coordinates(vehicles.front().position()).s;
    for (const Vehicle& v : vehicles) x0 = std::max(x0, l.local_coordinates(v.position()).s);
  }
  x0 += offset * rng->uniform(0.9, 1.1);
  const Vec2 p = l.position(x0, 0);
  return make_vehicle(road, p, l.heading_at(x0), *speed);
}

}  // namespace

const char* action_name(int action) {
  return action >= 0 && action < kNumActions ? kActionNames[action] : "?";
}

int parse_action(std::string_view token) {
  for (int a = 0; a < kNumActions; ++a) {
    if (token == kActionNames[a] || token == std::to_string(a)) return a;
  }
  throw InputError("unknown action '" + std::string(token) +
                   "'; actions: LANE_LEFT, IDLE, LANE_RIGHT, FASTER, SLOWER or 0..4");
}

bool AvailableActions::contains(int action) const { return std::find(begin(), end(), action) != end(); }

const std::vector<RewardTermName>& reward_term_names(Scenario scenario) {
  static const std::vector<RewardTermName> highway = {{"collision_reward", &RewardTerms::collision},
                                                      {"right_lane_reward", &RewardTerms::right_lane},
                                                      {"high_speed_reward", &RewardTerms::high_speed},
                                                      {"on_road_reward", &RewardTerms::on_road}};
  static const std::vector<RewardTermName> merge = {{"collision_reward", &RewardTerms::collision},
                                                    {"right_lane_reward", &RewardTerms::right_lane},
                                                    {"high_speed_reward", &RewardTerms::high_speed},
                                                    {"lane_change_reward", &RewardTerms::lane_change},
                                                    {"merging_speed_reward", &RewardTerms::merging_speed}};
  static const std::vector<RewardTermName> two_way = {{"high_speed_reward", &RewardTerms::high_speed},
                                                      {"left_lane_reward", &RewardTerms::left_lane}};
  static const std::vector<RewardTermName> u_turn = {{"collision_reward", &RewardTerms::collision},
                                                     {"left_lane_reward", &RewardTerms::left_lane},
                                                     {"high_speed_reward", &RewardTerms::high_speed},
                                                     {"on_road_reward", &RewardTerms::on_road}};
  static const std::vector<RewardTermName> roundabout = {{"collision_reward", &RewardTerms::collision},
                                                         {"high_speed_reward", &RewardTerms::high_speed},
                                                         {"lane_change_reward", &RewardTerms::lane_change},
                                                         {"on_road_reward", &RewardTerms::on_road}};
  switch (scenario) {
    case Scenario::kMerge: return merge;
    case Scenario::kTwoWay: return two_way;
    case Scenario::kUTurn: return u_turn;
    case Scenario::kRoundabout: return roundabout;
    case Scenario::kHighway: break;
  }
  return highway;
}

HighwayEnv::HighwayEnv(EnvConfig config) : config_(std::move(config)) {
  validate(config_);
  if (config_.scenario == Scenario::kMerge) {
    merge_ = std::make_shared<const MergeRoad>(merge_road());
    road_ = std::shared_ptr<const RoadNetwork>(merge_, &merge_->network);
  } else if (config_.scenario == Scenario::kTwoWay) {
    road_ = std::make_shared<const RoadNetwork>(two_way_road());
  } else if (config_.scenario == Scenario::kUTurn) {
    road_ = std::make_shared<const RoadNetwork>(u_turn_road());
  } else if (config_.scenario == Scenario::kRoundabout) {
    road_ = std::make_shared<const RoadNetwork>(roundabout_road());
  } else {
    road_ = std::make_shared<const RoadNetwork>(RoadNetwork::straight_road(config_.lanes_count));
  }
  state_.road = road_;
  if (config_.observation.type == ObservationType::kTimeToCollision) {
    const int bins = ttc_time_bins(config_);
    observation_shape_ = {kTtcSpeeds, kTtcLanes, bins};
    observation_rows_ = kTtcSpeeds * kTtcLanes;
    observation_columns_ = bins;
  } else {
    observation_rows_ = config_.observation.vehicles_count;
    observation_columns_ = static_cast<int>(config_.observation.features.size());
    observation_shape_ = {observation_rows_, observation_columns_};
  }
  observation_.assign(static_cast<size_t>(observation_rows()) * observation_columns(), 0.0f);
  result_.observation = &observation_;
  state_.rng = NumpyGenerator::from_entropy();
  reset();
}

const Observation& HighwayEnv::reset(uint64_t seed) {
  state_.rng = NumpyGenerator(seed);
  return reset();
}

const Observation& HighwayEnv::reset() {
  if (merge_) {
    state_.vehicles = merge_scene(*merge_, config_.target_speeds, &state_.rng);
  } else if (config_.scenario == Scenario::kTwoWay) {
    state_.vehicles = two_way_scene(*road_, config_.target_speeds, &state_.rng);
  } else if (config_.scenario == Scenario::kUTurn) {
    state_.vehicles = u_turn_scene(*road_, config_.target_speeds, &state_.rng);
  } else if (config_.scenario == Scenario::kRoundabout) {
    state_.vehicles =
        roundabout_scene(*road_, config_.target_speeds, config_.incoming_vehicle_destination, &state_.rng);
  } else {
    create_random_scene();
  }
  start_episode();
  return observation_;
}

void HighwayEnv::start_episode() {
  road_order_.locate(*road_, &state_.vehicles);
  state_.time = 0;
  state_.steps = 0;
  result_.action = kIdle;
  set_column_scales();
  observe();
}

void HighwayEnv::set_column_scales() {
  const ObservationConfig& oc = config_.observation;
  column_scales_.assign(oc.features.size(), ColumnScale{});
  for (size_t col = 0; col < oc.features.size(); ++col) {
    const Feature f = oc.features[col];
    ColumnScale& scale = column_scales_[col];
    if (!oc.features_range.empty()) {
      for (const FeatureScale& given : oc.features_range) {
        if (given.feature == f) scale = {true, given.low, given.high};
      }
      continue;
    }
    // highway-env's default, from the ego's road at the first observation
    const double y_range = Road::kLaneWidth * road_->lanes_on_road(state_.vehicles.front().lane);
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
  observe();
}


// HighwayEnv._create_vehicles (spec s.3).
void HighwayEnv::create_random_scene() {
  const RoadNetwork& road = *road_;
  NumpyGenerator& rng = state_.rng;
  std::vector<Vehicle>& vehicles = state_.vehicles;
  vehicles.clear();
  // the one road "0" -> "1": its lanes are LaneIds 0..lanes_count-1
  const LaneId ego_lane = config_.initial_lane_id ? *config_.initial_lane_id : static_cast<LaneId>(rng.choice(config_.lanes_count));
  Vehicle ego = create_random(road, ego_lane, kInitialEgoSpeed, config_.ego_spacing, vehicles, &rng);
  make_ego(config_.target_speeds, &ego);
  vehicles.push_back(ego);
  const double spacing = 1 / config_.vehicles_density;
  for (int k = 0; k < config_.vehicles_count; ++k) {
    const LaneId lane = static_cast<LaneId>(rng.choice(config_.lanes_count));
    Vehicle v = create_random(road, lane, std::nullopt, spacing, vehicles, &rng);
    v.delta = rng.uniform(3.5, 4.5);
    v.timer = initial_timer(v.position());
    v.check_collisions = config_.npc_collisions;
    vehicles.push_back(v);
  }
}

const StepResult& HighwayEnv::step(int action) {
  if (action < 0 || action >= kNumActions) throw std::out_of_range("action must be in 0..4");
  const RoadNetwork& road = *road_;
  const int frames = config_.frames_per_action();
  const double dt = 1.0 / config_.simulation_frequency;
  state_.time += 1.0 / config_.policy_frequency;
  for (int frame = 0; frame < frames; ++frame) {
    if (frame == 0) apply_meta_action(road, config_.target_speeds, action, &state_.vehicles.front());
    act_all(road, &state_.vehicles, road_order_);
    integrate_all(dt, &state_.vehicles);
    road_order_.locate(road, &state_.vehicles);
    resolve_collisions(dt, &state_.vehicles, &road_order_, &collision_pairs_);
    ++state_.steps;
    if (frame_observer_) frame_observer_(state_);
  }
  observe();
  result_.action = action;
  evaluate_step_outcome();
  return result_;
}

// HighwayEnv._rewards, MergeEnv._rewards, TwoWayEnv._rewards, UTurnEnv._rewards.
RewardTerms HighwayEnv::reward_terms(int action) const {
  const Vehicle& ego = state_.vehicles.front();
  const EnvConfig& c = config_;
  RewardTerms terms;
  if (c.scenario == Scenario::kTwoWay) {
    terms.high_speed = static_cast<double>(ego.speed_index) / static_cast<double>(c.target_speeds.size() - 1);
    const double last = road_->lanes_on_road(ego.lane) - 1;
    terms.left_lane = (last - road_->index(ego.target_lane).id) / last;
    return terms;
  }
  terms.collision = ego.crashed ? 1.0 : 0.0;
  if (c.scenario == Scenario::kUTurn) {
    terms.left_lane = static_cast<double>(road_->index(ego.lane).id) / std::max(road_->lanes_on_road(ego.lane) - 1, 1);
    terms.high_speed = std::min(std::max(lmap(ego.speed, c.reward_speed_min, c.reward_speed_max, 0, 1), 0.0), 1.0);
    terms.on_road = road_->lane(ego.lane).on_lane(ego.position()) ? 1.0 : 0.0;
    return terms;
  }
  if (merge_) {
    terms.right_lane = road_->index(ego.lane).id;
    terms.high_speed = lmap(ego.speed, c.reward_speed_min, c.reward_speed_max, 0, 1);
    terms.lane_change = action == kLaneLeft || action == kLaneRight ? 1.0 : 0.0;
    for (const Vehicle& v : state_.vehicles) {
      if (!v.is_obstacle && v.lane == merge_->merge_lane) terms.merging_speed += (v.target_speed - v.speed) / v.target_speed;
    }
    return terms;
  }
  if (c.scenario == Scenario::kRoundabout) {
    // MDPVehicle.DEFAULT_TARGET_SPEEDS has 3 speeds, whatever the env's
    terms.high_speed = ego.speed_index / 2.0;
    terms.lane_change = action == kLaneLeft || action == kLaneRight ? 1.0 : 0.0;
    terms.on_road = road_->lane(ego.lane).on_lane(ego.position()) ? 1.0 : 0.0;
    return terms;
  }
  terms.right_lane = static_cast<double>(road_->index(ego.target_lane).id) / std::max(road_->lanes_on_road(ego.lane) - 1, 1);
  const double forward_speed = ego.speed * std::cos(ego.heading);
  const double scaled = lmap(forward_speed, c.reward_speed_min, c.reward_speed_max, 0, 1);
  terms.high_speed = std::min(std::max(scaled, 0.0), 1.0);
  terms.on_road = road_->lane(ego.lane).on_lane(ego.position()) ? 1.0 : 0.0;
  return terms;
}

// HighwayEnv._reward / _is_terminated / _is_truncated / _info, and MergeEnv's,
// TwoWayEnv's and UTurnEnv's.
void HighwayEnv::evaluate_step_outcome() {
  const Vehicle& ego = state_.vehicles.front();
  const EnvConfig& c = config_;
  result_.rewards = reward_terms();
  const RewardTerms& terms = result_.rewards;
  result_.speed = ego.speed;
  result_.crashed = ego.crashed;
  if (c.scenario == Scenario::kTwoWay) {  // config.get(name, 0) * term, nothing more
    result_.reward = c.high_speed_reward * terms.high_speed + c.left_lane_reward * terms.left_lane;
    result_.terminated = ego.crashed;
    result_.truncated = c.max_episode_steps > 0 && state_.steps / c.frames_per_action() >= c.max_episode_steps;
    return;
  }
  if (c.scenario == Scenario::kUTurn) {  // the terms weighted, normalised, times on_road
    double reward = c.collision_reward * terms.collision + c.left_lane_reward * terms.left_lane +
                    c.high_speed_reward * terms.high_speed;
    if (c.normalize_reward) reward = lmap(reward, c.collision_reward, c.high_speed_reward + c.left_lane_reward, 0, 1);
    result_.reward = reward * terms.on_road;
    result_.terminated = ego.crashed;
    result_.truncated = state_.time >= c.duration;
    return;
  }
  if (merge_) {
    const double reward = c.collision_reward * terms.collision + c.right_lane_reward * terms.right_lane +
                          c.high_speed_reward * terms.high_speed + c.lane_change_reward * terms.lane_change +
                          c.merging_speed_reward * terms.merging_speed;
    result_.reward = lmap(reward, c.collision_reward + c.merging_speed_reward,
                          c.high_speed_reward + c.right_lane_reward, 0, 1);
    result_.terminated = ego.crashed || ego.x > kMergeEndX;
    result_.truncated = false;
    return;
  }
  if (c.scenario == Scenario::kRoundabout) {
    double reward = c.collision_reward * terms.collision + c.high_speed_reward * terms.high_speed +
                    c.lane_change_reward * terms.lane_change;
    if (c.normalize_reward) reward = lmap(reward, c.collision_reward, c.high_speed_reward, 0, 1);
    result_.reward = reward * terms.on_road;
    result_.terminated = ego.crashed;
    result_.truncated = state_.time >= c.duration;
    return;
  }
  double reward = c.collision_reward * terms.collision;
  reward += c.right_lane_reward * terms.right_lane;
  reward += c.high_speed_reward * terms.high_speed;
  if (c.normalize_reward) {
    reward = lmap(reward, c.collision_reward, c.high_speed_reward + c.right_lane_reward, 0, 1);
  }
  reward *= terms.on_road;
  result_.reward = reward;
  result_.terminated = ego.crashed || (c.offroad_terminal && terms.on_road == 0);
  result_.truncated = state_.time >= c.duration;
}

AvailableActions HighwayEnv::available_actions() const {
  const Vehicle& ego = state_.vehicles.front();
  AvailableActions out;
  out.ids[out.count++] = kIdle;
  const RoadNetwork::SideLanes sides = road_->side_lanes(ego.lane);
  for (int k = 0; k < sides.count; ++k) {
    if (!road_->lane(sides.ids[k]).is_reachable_from(ego.position())) continue;
    out.ids[out.count++] = sides.ids[k] < ego.lane ? kLaneLeft : kLaneRight;
  }
  if (ego.speed_index < static_cast<int>(config_.target_speeds.size()) - 1) out.ids[out.count++] = kFaster;
  if (ego.speed_index > 0) out.ids[out.count++] = kSlower;
  return out;
}

void close_vehicles(const EnvState& state, bool see_behind, bool include_obstacles, std::vector<int>* out) {
  const std::vector<Vehicle>& vehicles = state.vehicles;
  const Vehicle& ego = vehicles.front();
  const RoadNetwork& road = *state.road;
  // |lane distance| of each candidate, the sort key, computed once
  thread_local std::vector<double> keys;
  out->clear();
  keys.clear();
  for (int k = 1; k < static_cast<int>(vehicles.size()); ++k) {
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
    case Feature::kLatOff: return {-kInf, kInf};
  }
  return {-kInf, kInf};
}

// KinematicObservation.observe (spec s.9), or the configured other type.
void HighwayEnv::observe() {
  const ObservationConfig& oc = config_.observation;
  if (oc.type == ObservationType::kTimeToCollision) {
    observe_time_to_collision(state_, config_, &ttc_grid_, observation_.data());
    return;
  }
  const std::vector<Vehicle>& vehicles = state_.vehicles;
  const Vehicle& ego = vehicles.front();
  const int columns = observation_columns();
  close_vehicles(state_, oc.see_behind, oc.include_obstacles, &scratch_);
  const int rows = std::min<int>(oc.vehicles_count, 1 + static_cast<int>(scratch_.size()));

  std::fill(observation_.begin(), observation_.end(), 0.0f);
  for (int row = 0; row < rows; ++row) {
    const Vehicle& v = row == 0 ? ego : vehicles[scratch_[row - 1]];
    const bool relative = row > 0 && !oc.absolute;
    for (int col = 0; col < columns; ++col) {
      double value = 0;
      switch (oc.features[col]) {
        case Feature::kPresence: value = 1; break;
        case Feature::kX: value = relative ? v.x - ego.x : v.x; break;
        case Feature::kY: value = relative ? v.y - ego.y : v.y; break;
        case Feature::kVx: value = relative ? v.vx() - ego.vx() : v.vx(); break;
        case Feature::kVy: value = relative ? v.vy() - ego.vy() : v.vy(); break;
        case Feature::kHeading: value = v.heading; break;
        case Feature::kCosH: value = v.cos_heading; break;
        case Feature::kSinH: value = v.sin_heading; break;
        case Feature::kLongOff: value = v.coordinates.s; break;
        case Feature::kLatOff: value = v.coordinates.r; break;
        case Feature::kAngOff: value = road_->lane(v.lane).local_angle(v.heading, v.coordinates.s); break;
      }
      // Obstacle.to_dict has no heading or lane offsets: pandas fills NaN
      if (v.is_obstacle && is_vehicle_only(oc.features[col])) value = std::numeric_limits<double>::quiet_NaN();
      if (oc.normalize && column_scales_[col].active) {
        value = lmap(value, column_scales_[col].low, column_scales_[col].high, -1, 1);
        if (oc.clip) value = std::min(std::max(value, -1.0), 1.0);
      }
      observation_[static_cast<size_t>(row) * columns + col] = static_cast<float>(value);
    }
  }
}

}  // namespace sarad::sim
