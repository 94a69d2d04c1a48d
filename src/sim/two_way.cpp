#include "sim/two_way.h"

#include "sim/traffic.h"

namespace sarad::sim {

RoadNetwork two_way_road() {
  constexpr double kLength = 800;  // [m]
  constexpr double kWidth = 4;     // [m] StraightLane.DEFAULT_WIDTH
  auto lines = [](LineType left, LineType right) {
    LaneProperties p;
    p.line_types = {left, right};
    return p;
  };
  constexpr LineType c = LineType::kContinuousLine, s = LineType::kStriped, n = LineType::kNone;
  RoadNetwork net;
  net.add_lane("a", "b", Lane::straight({0, 0}, {kLength, 0}, lines(c, s)));
  net.add_lane("a", "b", Lane::straight({0, kWidth}, {kLength, kWidth}, lines(n, c)));
  net.add_lane("b", "a", Lane::straight({kLength, 0}, {0, 0}, lines(n, n)));
  return net;
}

std::vector<Vehicle> two_way_scene(const RoadNetwork& road, const std::vector<double>& target_speeds,
                                   NumpyGenerator* rng, DriverClass drivers) {
  const Lane& ahead = road.lane(road.lane_id("a", "b", 1));
  const LaneId oncoming_id = road.lane_id("b", "a", 0);
  const Lane& oncoming = road.lane(oncoming_id);
  std::vector<Vehicle> vehicles;
  Vehicle ego = make_vehicle(road, ahead.position(30.0, 0.0), 0, 30.0);
  make_ego(target_speeds, &ego);
  vehicles.push_back(ego);
  // an IDM vehicle s0 + 10 z along `lane`, heading as at s0, at v0 + dv z' [m, m/s]
  auto add = [&](const Lane& lane, double s0, double v0, double dv) {
    const Vec2 position = lane.position(s0 + 10.0 * rng->normal(), 0.0);
    const double speed = v0 + dv * rng->normal();
    Vehicle v = make_vehicle(road, position, lane.heading_at(s0), speed);
    set_driver_class(drivers, &v);
    v.timer = initial_timer(position);
    v.enable_lane_change = false;
    vehicles.push_back(v);
  };
  for (int i = 0; i < 3; ++i) add(ahead, 70.0 + 40.0 * i, 24.0, 2.0);
  for (int i = 0; i < 2; ++i) {
    add(oncoming, 200.0 + 100.0 * i, 20.0, 5.0);
    vehicles.back().target_lane = oncoming_id;
  }
  return vehicles;
}

namespace {

class TwoWayRules final : public ScenarioRules {
 public:
  TwoWayRules() : ScenarioRules(std::make_shared<const RoadNetwork>(two_way_road())) {}

  const std::vector<RewardTermName>& reward_term_names() const override {
    static const std::vector<RewardTermName> names = {{"high_speed_reward", &RewardTerms::high_speed},
                                                      {"left_lane_reward", &RewardTerms::left_lane}};
    return names;
  }

  std::vector<Vehicle> make_scene(const EnvConfig& config, NumpyGenerator* rng) const override {
    return two_way_scene(*road(), config.target_speeds, rng, config.other_vehicles_type);
  }

  // TwoWayEnv._rewards.
  RewardTerms reward_terms(const EnvState& state, const EnvConfig& c, const TakenAction& /*action*/) const override {
    const RoadNetwork& net = *road();
    const Vehicle& ego = state.vehicles.front();
    RewardTerms terms;
    terms.high_speed = static_cast<double>(ego.speed_index) / static_cast<double>(c.target_speeds.size() - 1);
    const double last = net.lanes_on_road(ego.lane) - 1;
    terms.left_lane = (last - net.index(ego.target_lane).id) / last;
    return terms;
  }

  // TwoWayEnv._reward: config.get(name, 0) * term, nothing more; truncated
  // after max_episode_steps policy steps (its registration).
  StepOutcome outcome(const EnvState& state, const EnvConfig& c, const RewardTerms& terms) const override {
    return {c.high_speed_reward * terms.high_speed + c.left_lane_reward * terms.left_lane,
            state.vehicles.front().crashed,
            c.max_episode_steps > 0 && state.steps / c.frames_per_action() >= c.max_episode_steps};
  }
};

}  // namespace

std::unique_ptr<const ScenarioRules> make_two_way_rules(const EnvConfig& /*config*/) {
  return std::make_unique<const TwoWayRules>();
}

}  // namespace sarad::sim
