#include "sim/exit.h"

#include <algorithm>
#include <cmath>

#include "sim/traffic.h"

namespace sarad::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kExitPosition = 400, kExitLength = 100, kRoadLength = 1000;  // [m]
constexpr double kExitRadius = 150;                                          // [m]
constexpr double kEgoSpeed = 25;                                             // [m/s]

}  // namespace

RoadNetwork exit_road(int lanes) {
  RoadNetwork net;
  // straight_road_network(n, start, length, nodes), then every lane's speed limit 26 - 3.4 id
  net.add_straight_road(lanes, 0, kExitPosition, 26, 3.4, "0", "1");
  net.add_straight_road(lanes + 1, kExitPosition, kExitLength, 26, 3.4, "1", "2");
  net.add_straight_road(lanes, kExitPosition + kExitLength, kRoadLength - kExitPosition - kExitLength, 26, 3.4, "2",
                        "3");
  LaneProperties ramp;
  ramp.forbidden = true;
  const Vec2 center = {kExitPosition + kExitLength, lanes * 4.0 + kExitRadius};
  net.add_lane("2", "exit", Lane::circular(center, kExitRadius, 3 * kPi / 2, 2 * kPi, true, ramp));
  return net;
}

std::vector<Vehicle> exit_scene(const RoadNetwork& road, const EnvConfig& config, NumpyGenerator* rng) {
  std::vector<Vehicle> vehicles;
  const LaneId first = road.lane_id("0", "1", 0);
  Vehicle ego = create_random(road, first, kEgoSpeed, config.ego_spacing, vehicles, rng);
  make_ego(config.target_speeds, &ego);
  vehicles.push_back(ego);
  // choice(arange(n), p = lanes / lanes.sum()): cdf = cumsum(p) / cdf[-1], searchsorted(random(), "right")
  const int n = config.lanes_count;
  double sum = 0;
  for (int i = 0; i < n; ++i) sum += i;
  std::vector<double> cdf(n);
  double running = 0;
  for (int i = 0; i < n; ++i) cdf[i] = running += i / sum;
  for (double& c : cdf) c /= cdf.back();
  const double spacing = 1 / config.vehicles_density;
  for (int k = 0; k < config.vehicles_count; ++k) {
    const double u = rng->random();
    const LaneId lane = first + static_cast<int>(std::upper_bound(cdf.begin(), cdf.end(), u) - cdf.begin());
    Vehicle v = create_random(road, lane, road.lane(lane).speed_limit(), spacing, vehicles, rng);
    set_driver_class(config.other_vehicles_type, &v);
    v.timer = initial_timer(v.position());
    v.route = road.plan_route(v.lane, "3");
    v.enable_lane_change = false;
    vehicles.push_back(v);
  }
  return vehicles;
}

namespace {

class ExitRules final : public ScenarioRules {
 public:
  explicit ExitRules(const EnvConfig& config)
      : ScenarioRules(std::make_shared<const RoadNetwork>(exit_road(config.lanes_count))),
        extra_lane_(road()->lane_id("1", "2", config.lanes_count)),
        ramp_(road()->lane_id("2", "exit", 0)) {}

  const std::vector<RewardTermName>& reward_term_names() const override {
    static const std::vector<RewardTermName> names = {{"collision_reward", &RewardTerms::collision},
                                                      {"goal_reward", &RewardTerms::goal},
                                                      {"high_speed_reward", &RewardTerms::high_speed},
                                                      {"right_lane_reward", &RewardTerms::right_lane}};
    return names;
  }

  std::vector<Vehicle> make_scene(const EnvConfig& config, NumpyGenerator* rng) const override {
    return exit_scene(*road(), config, rng);
  }

  // ExitEnv._rewards: of the ego's target lane.
  RewardTerms reward_terms(const EnvState& state, const EnvConfig& c, const TakenAction& /*action*/) const override {
    const Vehicle& ego = state.vehicles.front();
    RewardTerms terms;
    terms.collision = ego.crashed ? 1.0 : 0.0;
    terms.goal = is_success(ego) ? 1.0 : 0.0;
    terms.high_speed = std::clamp(lmap(ego.speed, c.reward_speed_min, c.reward_speed_max, 0, 1), 0.0, 1.0);
    terms.right_lane = road()->index(ego.reward_lane()).id;
    return terms;
  }

  // ExitEnv._reward: weighted, then (normalize_reward) mapped from
  // [collision_reward, goal_reward] onto [0, 1] and clipped; no on-road factor.
  StepOutcome outcome(const EnvState& state, const EnvConfig& c, const RewardTerms& terms) const override {
    double reward = c.collision_reward * terms.collision + c.goal_reward * terms.goal +
                    c.high_speed_reward * terms.high_speed + c.right_lane_reward * terms.right_lane;
    if (c.normalize_reward) reward = std::clamp(lmap(reward, c.collision_reward, c.goal_reward, 0, 1), 0.0, 1.0);
    StepOutcome out{reward, state.vehicles.front().crashed, state.time >= c.duration};
    out.is_success = terms.goal != 0;
    return out;
  }

 private:
  // ExitEnv._is_success: the target lane is the extra lane of (1, 2) or the ramp
  bool is_success(const Vehicle& ego) const { return ego.reward_lane() == extra_lane_ || ego.reward_lane() == ramp_; }

  const LaneId extra_lane_, ramp_;
};

}  // namespace

std::unique_ptr<const ScenarioRules> make_exit_rules(const EnvConfig& config) {
  return std::make_unique<const ExitRules>(config);
}

}  // namespace sarad::sim
