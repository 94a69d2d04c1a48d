#include "sim/u_turn.h"

#include <algorithm>

#include "sim/traffic.h"

namespace sarad::sim {

RoadNetwork u_turn_road() {
  constexpr double kPi = 3.14159265358979323846;
  constexpr double kLength = 128;  // [m] of the straight roads
  constexpr double kWidth = 4;     // [m] StraightLane.DEFAULT_WIDTH
  constexpr double kRadius = 20;   // [m] of the inner arc
  auto lines = [](LineType left, LineType right) {
    LaneProperties p;
    p.line_types = {left, right};
    return p;
  };
  constexpr LineType n = LineType::kNone, c = LineType::kContinuous, s = LineType::kStriped,
                     cl = LineType::kContinuousLine;
  auto deg2rad = [&](double degrees) { return degrees * (kPi / 180.0); };  // numpy's deg2rad
  RoadNetwork net;
  // added in upstream's order: c -> d, b -> c, a -> b (the graph order c, b, a)
  net.add_lane("c", "d", Lane::straight({kLength, kWidth}, {0, kWidth}, lines(cl, s)));
  net.add_lane("c", "d", Lane::straight({kLength, 0}, {0, 0}, lines(n, cl)));
  const Vec2 centre = {kLength, kWidth + kRadius};
  const LaneProperties arc[2] = {lines(c, s), lines(n, c)};
  for (int lane = 0; lane < 2; ++lane) {
    net.add_lane("b", "c",
                 Lane::circular(centre, kRadius + lane * kWidth, deg2rad(90), deg2rad(-90), false, arc[lane]));
  }
  const double offset = 2 * kRadius;
  const double y0 = (2 * kWidth + offset) - kWidth, y1 = 2 * kWidth + offset;
  net.add_lane("a", "b", Lane::straight({0, y0}, {kLength, y0}, lines(cl, s)));
  net.add_lane("a", "b", Lane::straight({0, y1}, {kLength, y1}, lines(n, cl)));
  return net;
}

std::vector<Vehicle> u_turn_scene(const RoadNetwork& road, const std::vector<double>& target_speeds,
                                  NumpyGenerator* rng, DriverClass drivers) {
  constexpr double kPositionDeviation = 2, kSpeedDeviation = 2;  // [m], [m/s]
  constexpr const char* kDestination = "d";
  std::vector<Vehicle> vehicles;
  Vehicle ego = make_vehicle(road, road.lane(road.lane_id("a", "b", 0)).position(0, 0), 0, 16.0);
  make_ego(target_speeds, &ego);
  ego.route = road.plan_route(ego.lane, kDestination);
  vehicles.push_back(ego);
  struct Start {
    const char* from;
    const char* to;
    int id;
    double s, speed;  // [m], [m/s] before the noise
  };
  constexpr Start kStarts[6] = {{"a", "b", 0, 25.0, 13.5}, {"a", "b", 1, 56.0, 14.5}, {"b", "c", 1, 0.5, 4.5},
                                {"b", "c", 0, 17.5, 5.5},  {"c", "d", 0, 1.0, 3.5},   {"c", "d", 1, 30.0, 5.5}};
  for (int k = 0; k < 6; ++k) {
    const Start& start = kStarts[k];
    const double s = start.s + rng->normal() * kPositionDeviation;
    const double speed = start.speed + rng->normal() * kSpeedDeviation;
    Vehicle v = make_on_lane(road, road.lane_id(start.from, start.to, start.id), s, speed);
    v.route = road.plan_route(v.lane, kDestination);
    if (k == 0) {
      randomize_behavior(drivers, rng, &v);
    } else {
      set_driver_class(drivers, &v);
    }
    vehicles.push_back(v);
  }
  return vehicles;
}

namespace {

class UTurnRules final : public ScenarioRules {
 public:
  UTurnRules() : ScenarioRules(std::make_shared<const RoadNetwork>(u_turn_road())) {}

  const std::vector<RewardTermName>& reward_term_names() const override {
    static const std::vector<RewardTermName> names = {{"collision_reward", &RewardTerms::collision},
                                                      {"left_lane_reward", &RewardTerms::left_lane},
                                                      {"high_speed_reward", &RewardTerms::high_speed},
                                                      {"on_road_reward", &RewardTerms::on_road}};
    return names;
  }

  std::vector<Vehicle> make_scene(const EnvConfig& config, NumpyGenerator* rng) const override {
    return u_turn_scene(*road(), config.target_speeds, rng, config.other_vehicles_type);
  }

  // UTurnEnv._rewards.
  RewardTerms reward_terms(const EnvState& state, const EnvConfig& c, const TakenAction& /*action*/) const override {
    const RoadNetwork& net = *road();
    const Vehicle& ego = state.vehicles.front();
    RewardTerms terms;
    terms.collision = ego.crashed ? 1.0 : 0.0;
    terms.left_lane = static_cast<double>(net.index(ego.lane).id) / std::max(net.lanes_on_road(ego.lane) - 1, 1);
    terms.high_speed = std::min(std::max(lmap(ego.speed, c.reward_speed_min, c.reward_speed_max, 0, 1), 0.0), 1.0);
    terms.on_road = net.lane(ego.lane).on_lane(ego.position()) ? 1.0 : 0.0;
    return terms;
  }

  // UTurnEnv._reward: the terms weighted, normalised, times on_road.
  StepOutcome outcome(const EnvState& state, const EnvConfig& c, const RewardTerms& terms) const override {
    double reward = c.collision_reward * terms.collision + c.left_lane_reward * terms.left_lane +
                    c.high_speed_reward * terms.high_speed;
    if (c.normalize_reward) reward = lmap(reward, c.collision_reward, c.high_speed_reward + c.left_lane_reward, 0, 1);
    return {reward * terms.on_road, state.vehicles.front().crashed, state.time >= c.duration};
  }
};

}  // namespace

std::unique_ptr<const ScenarioRules> make_u_turn_rules(const EnvConfig& /*config*/) {
  return std::make_unique<const UTurnRules>();
}

}  // namespace sarad::sim
