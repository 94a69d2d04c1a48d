#include "sim/highway.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "sim/traffic.h"

namespace sarad::sim {
namespace {

constexpr double kInitialEgoSpeed = 25;  // [m/s]

class HighwayRules final : public ScenarioRules {
 public:
  explicit HighwayRules(const EnvConfig& config)
      : ScenarioRules(std::make_shared<const RoadNetwork>(RoadNetwork::straight_road(config.lanes_count))) {}

  const std::vector<RewardTermName>& reward_term_names() const override {
    static const std::vector<RewardTermName> names = {{"collision_reward", &RewardTerms::collision},
                                                      {"right_lane_reward", &RewardTerms::right_lane},
                                                      {"high_speed_reward", &RewardTerms::high_speed},
                                                      {"on_road_reward", &RewardTerms::on_road}};
    return names;
  }

  // HighwayEnv._create_vehicles (spec s.3).
  std::vector<Vehicle> make_scene(const EnvConfig& config, NumpyGenerator* rng) const override {
    const RoadNetwork& net = *road();
    std::vector<Vehicle> vehicles;
    vehicles.reserve(1 + config.vehicles_count);
    // the one road "0" -> "1": its lanes are LaneIds 0..lanes_count-1
    const LaneId ego_lane =
        config.initial_lane_id ? *config.initial_lane_id : static_cast<LaneId>(rng->choice(config.lanes_count));
    Vehicle ego = create_random(net, ego_lane, kInitialEgoSpeed, config.ego_spacing, vehicles, rng);
    make_ego(config.target_speeds, &ego);
    vehicles.push_back(std::move(ego));
    const double spacing = 1 / config.vehicles_density;
    for (int k = 0; k < config.vehicles_count; ++k) {
      const LaneId lane = static_cast<LaneId>(rng->choice(config.lanes_count));
      Vehicle v = create_random(net, lane, std::nullopt, spacing, vehicles, rng);
      randomize_behavior(config.other_vehicles_type, rng, &v);
      v.timer = initial_timer(v.position());
      v.check_collisions = config.npc_collisions;
      vehicles.push_back(std::move(v));
    }
    return vehicles;
  }

  // HighwayEnv._rewards.
  RewardTerms reward_terms(const EnvState& state, const EnvConfig& c, const TakenAction& /*action*/) const override {
    const RoadNetwork& net = *road();
    const Vehicle& ego = state.vehicles.front();
    RewardTerms terms;
    terms.collision = ego.crashed ? 1.0 : 0.0;
    terms.right_lane =
        static_cast<double>(net.index(ego.reward_lane()).id) / std::max(net.lanes_on_road(ego.lane) - 1, 1);
    const double forward_speed = ego.speed * std::cos(ego.heading);
    const double scaled = lmap(forward_speed, c.reward_speed_min, c.reward_speed_max, 0, 1);
    terms.high_speed = std::min(std::max(scaled, 0.0), 1.0);
    terms.on_road = net.lane(ego.lane).on_lane(ego.position()) ? 1.0 : 0.0;
    return terms;
  }

  // HighwayEnv._reward, _is_terminated, _is_truncated.
  StepOutcome outcome(const EnvState& state, const EnvConfig& c, const RewardTerms& terms) const override {
    double reward = c.collision_reward * terms.collision;
    reward += c.right_lane_reward * terms.right_lane;
    reward += c.high_speed_reward * terms.high_speed;
    if (c.normalize_reward) {
      reward = lmap(reward, c.collision_reward, c.high_speed_reward + c.right_lane_reward, 0, 1);
    }
    const bool crashed = state.vehicles.front().crashed;
    return {reward * terms.on_road, crashed || (c.offroad_terminal && terms.on_road == 0), state.time >= c.duration};
  }
};

}  // namespace

std::unique_ptr<const ScenarioRules> make_highway_rules(const EnvConfig& config) {
  return std::make_unique<const HighwayRules>(config);
}

}  // namespace sarad::sim
