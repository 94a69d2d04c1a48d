#include "sim/merge.h"

#include <cmath>

#include "sim/action.h"
#include "sim/traffic.h"

namespace sarad::sim {

MergeRoad merge_road(const MergeLayout& layout) {
  constexpr double kPi = 3.14159265358979323846;
  constexpr double kWidth = 4;         // [m] StraightLane.DEFAULT_WIDTH
  constexpr double kAmplitude = 3.25;  // [m] of the converging sine
  constexpr LineType c = LineType::kContinuousLine, s = LineType::kStriped, n = LineType::kNone;
  const MergeLayout& m = layout;
  auto lines = [&m](LineType left, LineType right, bool forbidden = false) {
    LaneProperties p;
    p.line_types = {left, right};
    p.forbidden = forbidden;
    p.speed_limit = m.speed_limit;
    return p;
  };
  MergeRoad out;
  RoadNetwork& net = out.network;
  // the highway, its three sections: [x0, x1) of a -> b, b -> c, c -> d
  const double x[4] = {0, m.before + m.converge, m.before + m.converge + m.parallel,
                       m.before + m.converge + m.parallel + m.after};
  const char* nodes[4] = {"a", "b", "c", "d"};
  for (int section = 0; section < 3; ++section) {
    if (!m.merge_env_lines) {
      net.add_straight_road(m.lanes, x[section], x[section + 1] - x[section], m.speed_limit, 0, nodes[section],
                            nodes[section + 1]);
      continue;
    }
    // MergeEnv's lines on its two lanes: the merge section's outer line striped
    const LaneProperties lane_lines[2] = {lines(c, s), lines(n, section == 1 ? s : c)};
    for (int i = 0; i < m.lanes; ++i) {
      net.add_lane(nodes[section], nodes[section + 1],
                   Lane::straight({x[section], i * kWidth}, {x[section + 1], i * kWidth}, lane_lines[i]));
    }
  }
  // the ramp beside the last lane: its approach, the converging sine, the parallel lane
  const double y_parallel = m.lanes * kWidth, y_approach = y_parallel + 2 * kAmplitude;
  net.add_lane("j", "k", Lane::straight({0, y_approach}, {m.before, y_approach}, lines(c, c, true)));
  net.add_lane("k", "b", Lane::sine({m.before, y_parallel + kAmplitude}, {x[1], y_parallel + kAmplitude},
                                    kAmplitude, 2 * kPi / (2 * m.converge), kPi / 2, lines(c, c, true)));
  const Lane lbc = Lane::straight({x[1], y_parallel}, {x[2], y_parallel},
                                  lines(m.merge_env_lines ? n : s, c, true));
  net.add_lane("b", "c", lbc);
  out.obstacle = lbc.position(m.parallel, 0);
  if (m.lanes + 1 > 2) out.merge_lane = net.lane_id("b", "c", 2);
  return out;
}

namespace {

// An other_vehicles_type(road, position, speed=speed) of class `driver`:
// heading 0, its initial timer.
Vehicle idm_vehicle(const RoadNetwork& net, Vec2 position, double speed, DriverClass driver) {
  Vehicle v = make_vehicle(net, position, 0, speed);
  set_driver_class(driver, &v);
  v.timer = initial_timer(position);
  return v;
}

// The ego, s [m] along `lane` at 30 m/s, and the merging vehicle at 20 m/s
// targeting 30, ramp_s along (j, k, 0): the scene's first and last vehicles.
Vehicle merge_ego(const RoadNetwork& net, LaneId lane, double s, const std::vector<double>& target_speeds) {
  Vehicle ego = make_vehicle(net, net.lane(lane).position(s, 0.0), 0, 30.0);
  make_ego(target_speeds, &ego);
  return ego;
}
Vehicle merging_vehicle(const RoadNetwork& net, double ramp_s, DriverClass driver) {
  Vehicle merging = idm_vehicle(net, net.lane(net.lane_id("j", "k", 0)).position(ramp_s, 0.0), 20.0, driver);
  merging.target_speed = 30.0;
  return merging;
}

}  // namespace

std::vector<Vehicle> merge_scene(const MergeRoad& road, const std::vector<double>& target_speeds,
                                 NumpyGenerator* rng, DriverClass drivers) {
  const RoadNetwork& net = road.network;
  std::vector<Vehicle> vehicles = {merge_ego(net, net.lane_id("a", "b", 1), 30.0, target_speeds)};
  struct Start {
    double s, speed;  // [m], [m/s] before the random offsets
  };
  for (const Start start : {Start{90.0, 29.0}, Start{70.0, 31.0}, Start{5.0, 31.5}}) {
    const Lane& lane = net.lane(net.lane_id("a", "b", static_cast<int>(rng->choice(2))));
    const Vec2 position = lane.position(start.s + rng->uniform(-5.0, 5.0), 0.0);
    const double speed = start.speed + rng->uniform(-1.0, 1.0);
    vehicles.push_back(idm_vehicle(net, position, speed, drivers));
  }
  vehicles.push_back(merging_vehicle(net, 110.0, drivers));
  vehicles.push_back(make_obstacle(net, road.obstacle));
  return vehicles;
}

std::vector<Vehicle> merge_generic_scene(const MergeRoad& road, const MergeLayout& layout, int vehicles_count,
                                         const std::vector<double>& target_speeds, NumpyGenerator* rng,
                                         DriverClass drivers) {
  constexpr double kEgoS = 30;          // [m] along its lane
  constexpr double kSafeDistance = 15;  // [m] between vehicles placed on one lane
  constexpr int kTries = 10;
  const RoadNetwork& net = road.network;
  std::vector<Vehicle> vehicles = {merge_ego(net, net.lane_id("a", "b", layout.lanes - 1), kEgoS, target_speeds)};
  std::vector<std::vector<double>> placed(layout.lanes);  // [lane]: s of its vehicles [m]
  placed[layout.lanes - 1].push_back(kEgoS);
  const double max_s = layout.before + layout.converge + layout.parallel;
  for (int k = 0; k < vehicles_count; ++k) {
    for (int attempt = 0; attempt < kTries; ++attempt) {
      const int lane = static_cast<int>(rng->choice(layout.lanes));
      const double s = rng->uniform(0, max_s);
      bool clear = true;
      for (const double other : placed[lane]) clear = clear && std::fabs(s - other) > kSafeDistance;
      if (!clear) continue;
      const Vec2 position = net.lane(net.lane_id("a", "b", lane)).position(s, 0.0);
      vehicles.push_back(idm_vehicle(net, position, 30.0 + rng->uniform(-2.0, 2.0), drivers));
      placed[lane].push_back(s);
      break;
    }
  }
  vehicles.push_back(merging_vehicle(net, kEgoS + 30, drivers));
  vehicles.push_back(make_obstacle(net, road.obstacle));
  return vehicles;
}

namespace {

// MergeEnv's reward and end on the road of `layout`, with merge-v0's scene.
class MergeRules : public ScenarioRules {
 public:
  explicit MergeRules(const MergeLayout& layout) : MergeRules(std::make_shared<const MergeRoad>(merge_road(layout)), layout) {}

  const std::vector<RewardTermName>& reward_term_names() const override {
    static const std::vector<RewardTermName> names = {{"collision_reward", &RewardTerms::collision},
                                                      {"right_lane_reward", &RewardTerms::right_lane},
                                                      {"high_speed_reward", &RewardTerms::high_speed},
                                                      {"lane_change_reward", &RewardTerms::lane_change},
                                                      {"merging_speed_reward", &RewardTerms::merging_speed}};
    return names;
  }

  std::vector<Vehicle> make_scene(const EnvConfig& config, NumpyGenerator* rng) const override {
    return merge_scene(*merge_, config.target_speeds, rng, config.other_vehicles_type);
  }

  // MergeEnv._rewards.
  RewardTerms reward_terms(const EnvState& state, const EnvConfig& c, const TakenAction& action) const override {
    const RoadNetwork& net = merge_->network;
    const Vehicle& ego = state.vehicles.front();
    RewardTerms terms;
    terms.collision = ego.crashed ? 1.0 : 0.0;
    terms.right_lane = net.index(ego.lane).id;
    terms.high_speed = lmap(ego.speed, c.reward_speed_min, c.reward_speed_max, 0, 1);
    terms.lane_change = action.id == kLaneLeft || action.id == kLaneRight ? 1.0 : 0.0;
    for (const Vehicle& v : state.vehicles) {
      if (!v.is_obstacle && v.controlled && v.lane == merge_->merge_lane) terms.merging_speed += (v.target_speed - v.speed) / v.target_speed;
    }
    return terms;
  }

  // MergeEnv._reward (always normalised), MergeGenericEnv._is_terminated; never truncated.
  StepOutcome outcome(const EnvState& state, const EnvConfig& c, const RewardTerms& terms) const override {
    const double reward = c.collision_reward * terms.collision + c.right_lane_reward * terms.right_lane +
                          c.high_speed_reward * terms.high_speed + c.lane_change_reward * terms.lane_change +
                          c.merging_speed_reward * terms.merging_speed;
    const Vehicle& ego = state.vehicles.front();
    return {lmap(reward, c.collision_reward + c.merging_speed_reward, c.high_speed_reward + c.right_lane_reward, 0, 1),
            ego.crashed || ego.x > layout_.end_x(), false};
  }

 protected:
  MergeRules(std::shared_ptr<const MergeRoad> merge, const MergeLayout& layout)
      : ScenarioRules(std::shared_ptr<const RoadNetwork>(merge, &merge->network)), merge_(std::move(merge)),
        layout_(layout) {}

  const std::shared_ptr<const MergeRoad> merge_;
  const MergeLayout layout_;
};

// MergeGenericEnv(MergeEnv): its own scene.
class MergeGenericRules final : public MergeRules {
 public:
  using MergeRules::MergeRules;

  std::vector<Vehicle> make_scene(const EnvConfig& config, NumpyGenerator* rng) const override {
    return merge_generic_scene(*merge_, layout_, config.vehicles_count, config.target_speeds, rng,
                               config.other_vehicles_type);
  }
};

}  // namespace

std::unique_ptr<const ScenarioRules> make_merge_rules(const EnvConfig& config) {
  if (config.scenario != Scenario::kMergeGeneric) return std::make_unique<const MergeRules>(kMergeV0);
  MergeLayout layout;
  layout.lanes = config.lanes_count;
  layout.before = config.before_merge_length;
  layout.converge = config.converge_merge_length;
  layout.parallel = config.parallel_merge_length;
  layout.after = config.after_merge_length;
  return std::make_unique<const MergeGenericRules>(layout);
}

}  // namespace sarad::sim
