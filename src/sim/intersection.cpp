#include "sim/intersection.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "sim/regulation.h"
#include "sim/traffic.h"

namespace sarad::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kLaneWidth = 4;                                    // [m]
constexpr double kRightTurnRadius = kLaneWidth + 5;                 // [m]
constexpr double kLeftTurnRadius = kRightTurnRadius + kLaneWidth;   // [m]
constexpr double kOuterDistance = kRightTurnRadius + kLaneWidth / 2;  // [m]
constexpr double kAccessLength = 50 + 50;                           // [m]
constexpr double kSpeedLimit = 10;                                  // [m/s]
constexpr int kWarmUpSeconds = 3;           // _make_vehicles' simulation_steps
constexpr double kSpawnClearance = 15;      // [m] a spawned vehicle this close to another is dropped
constexpr double kEgoClearance = 20;        // [m] other vehicles this close to a new ego are removed
constexpr double kArrivalDistance = 25;     // [m] has_arrived's exit_distance
constexpr double kLeavingMargin = 4 * Lane::kVehicleLength;  // [m] before an exit's end: cleared

double deg2rad(double degrees) { return degrees * (kPi / 180.0); }

std::string node(const char* kind, int corner) { return kind + std::to_string(corner); }

}  // namespace

RoadNetwork intersection_road() {
  constexpr LineType n = LineType::kNone, c = LineType::kContinuous, s = LineType::kStriped;
  RoadNetwork net;
  for (int corner = 0; corner < 4; ++corner) {
    const double angle = deg2rad(90.0 * corner);
    const int priority = corner % 2 ? 3 : 1;
    const double cos_a = std::cos(angle), sin_a = std::sin(angle);
    // rotation @ (x, y)
    auto rotate = [&](double x, double y) { return Vec2{cos_a * x + -sin_a * y, sin_a * x + cos_a * y}; };
    auto props = [&](LineType left, LineType right, int p) {
      LaneProperties lp;
      lp.line_types = {left, right};
      lp.priority = p;
      lp.speed_limit = kSpeedLimit;
      return lp;
    };
    const std::string o = node("o", corner), ir = node("ir", corner);
    const std::string il_right = node("il", (corner + 3) % 4), il_left = node("il", (corner + 1) % 4);
    const std::string il_straight = node("il", (corner + 2) % 4), o_exit = node("o", (corner + 3) % 4);
    net.add_lane(o, ir,
                 Lane::straight(rotate(kLaneWidth / 2, kAccessLength + kOuterDistance),
                                rotate(kLaneWidth / 2, kOuterDistance), props(s, c, priority)));
    net.add_lane(ir, il_right,
                 Lane::circular(rotate(kOuterDistance, kOuterDistance), kRightTurnRadius, angle + deg2rad(180),
                                angle + deg2rad(270), true, props(n, c, priority)));
    net.add_lane(ir, il_left,
                 Lane::circular(rotate(-kLeftTurnRadius + kLaneWidth / 2, kLeftTurnRadius - kLaneWidth / 2),
                                kLeftTurnRadius, angle + deg2rad(0), angle + deg2rad(-90), false,
                                props(n, n, priority - 1)));
    net.add_lane(ir, il_straight,
                 Lane::straight(rotate(kLaneWidth / 2, kOuterDistance), rotate(kLaneWidth / 2, -kOuterDistance),
                                props(s, n, priority)));
    net.add_lane(il_right, o_exit,
                 Lane::straight(rotate(kOuterDistance, kLaneWidth / 2),
                                rotate(kAccessLength + kOuterDistance, kLaneWidth / 2), props(n, c, priority)));
  }
  return net;
}

namespace {

class IntersectionRules final : public ScenarioRules {
 public:
  explicit IntersectionRules(RoadNetwork road) : ScenarioRules(std::make_shared<const RoadNetwork>(std::move(road))) {
    const RoadNetwork& net = *this->road();
    // has_arrived's and _clear_vehicles' test: "il" in the from-node, "o" in the to-node
    exit_lane_.resize(net.lane_count());
    for (LaneId id = 0; id < net.lane_count(); ++id) {
      const LaneIndex& index = net.index(id);
      exit_lane_[id] = net.node_name(index.from).find("il") != std::string::npos &&
                       net.node_name(index.to).find('o') != std::string::npos;
    }
  }

  const std::vector<RewardTermName>& reward_term_names() const override {
    static const std::vector<RewardTermName> names = {{"collision_reward", &RewardTerms::collision},
                                                      {"high_speed_reward", &RewardTerms::high_speed},
                                                      {"arrived_reward", &RewardTerms::arrived},
                                                      {"on_road_reward", &RewardTerms::on_road}};
    return names;
  }

  IdmConstants idm_constants() const override { return IdmConstants::kIntersection; }

  // _make_vehicles up to the warm-up: spawn attempts at linspace(0, 80, n)[t], t < n - 1.
  std::vector<Vehicle> make_scene(const EnvConfig& config, NumpyGenerator* rng) const override {
    std::vector<Vehicle> vehicles;
    const int n = config.initial_vehicle_count;
    for (int t = 0; t + 1 < n; ++t) spawn(t * (80.0 / (n - 1)), 1, 1, 0.6, false, &vehicles, rng);
    return vehicles;
  }

  int warm_up_substeps(const EnvConfig& config) const override {
    return kWarmUpSeconds * config.simulation_frequency;
  }

  // _make_vehicles after the warm-up: the challenger, then each ego.
  void finish_scene(const EnvConfig& config, EnvState* state) const override {
    const RoadNetwork& net = *road();
    std::vector<Vehicle>& vehicles = state->vehicles;
    spawn(60, 0.1, 0, 1, true, &vehicles, &state->rng);
    for (int ego_id = 0; ego_id < config.controlled_vehicles; ++ego_id) {
      const Lane& lane = net.lane(net.lane_id(node("o", ego_id % 4), node("ir", ego_id % 4), 0));
      const std::string destination =
          config.destination.empty() ? node("o", 1 + static_cast<int>(state->rng.choice(3))) : config.destination;
      const double s = 60.0 + 5.0 * (1.0 + state->rng.normal());  // normal(1.0)
      Vehicle ego = make_vehicle(net, lane.position(s, 0.0), lane.heading_at(60.0), lane.speed_limit());
      make_ego(config.target_speeds, &ego);
      ego.route = net.plan_route(ego.lane, destination);
      vehicles.push_back(ego);
      const Vec2 p = ego.position();
      std::erase_if(vehicles, [p](const Vehicle& v) { return !v.is_ego && distance(v.position(), p) < kEgoClearance; });
    }
  }

  void before_move(const EnvConfig& config, int64_t road_step, EnvState* state) const override {
    if (!regulation_due(road_step, config.simulation_frequency)) return;
    // intersection-v1's BicycleVehicle (ContinuousAction's dynamical), or a kinematic plain ego
    const PlainEgoMotion plain_ego{ego_speed_bounds(config.action), config.action.dynamical ? &state->bicycle : nullptr};
    enforce_road_rules(*road(), plain_ego, &state->vehicles);
  }

  // _rewards: each term's mean over the egos.
  RewardTerms reward_terms(const EnvState& state, const EnvConfig& c, const TakenAction& /*action*/) const override {
    RewardTerms sum;
    int egos = 0;
    for (const Vehicle& v : state.vehicles) {
      if (!v.is_ego) continue;
      const RewardTerms t = agent_terms(v, c);
      sum.collision += t.collision, sum.high_speed += t.high_speed, sum.arrived += t.arrived, sum.on_road += t.on_road;
      ++egos;
    }
    sum.collision /= egos, sum.high_speed /= egos, sum.arrived /= egos, sum.on_road /= egos;
    return sum;
  }

  // _reward (the mean of _agent_reward), _is_terminated, _is_truncated.
  StepOutcome outcome(const EnvState& state, const EnvConfig& c, const RewardTerms& /*terms*/) const override {
    StepOutcome out;
    double reward = 0;
    bool any_crashed = false, all_arrived = true;
    for (const Vehicle& v : state.vehicles) {
      if (!v.is_ego) continue;
      out.agents_rewards.push_back(agent_reward(agent_terms(v, c), c));
      out.agents_terminated.push_back(v.crashed || arrived(v));
      reward += out.agents_rewards.back();
      any_crashed = any_crashed || v.crashed;
      all_arrived = all_arrived && arrived(v);
    }
    const Vehicle& first = state.ego();
    const bool off_road = c.offroad_terminal && !road()->lane(first.lane).on_lane(first.position());
    out.reward = reward / static_cast<double>(out.agents_rewards.size());
    out.terminated = any_crashed || all_arrived || off_road;
    out.truncated = state.time >= c.duration;
    return out;
  }

  // IntersectionEnv.step after AbstractEnv.step: _clear_vehicles, then _spawn_vehicle.
  bool after_step(const EnvConfig& config, EnvState* state) const override {
    const RoadNetwork& net = *road();
    const size_t before = state->vehicles.size();
    const size_t cleared = std::erase_if(state->vehicles, [&](const Vehicle& v) {
      return !v.is_ego && exit_lane_[v.lane] && v.coordinates.s >= net.lane(v.lane).length() - kLeavingMargin;
    });
    spawn(0, 1, 1, config.spawn_probability, false, &state->vehicles, &state->rng);
    return cleared > 0 || state->vehicles.size() != before - cleared;
  }

 private:
  static double distance(Vec2 a, Vec2 b) {
    const double dx = a.x - b.x, dy = a.y - b.y;
    return std::sqrt(dx * dx + dy * dy);
  }

  // has_arrived: 25 m or more along an exit lane.
  bool arrived(const Vehicle& v) const { return exit_lane_[v.lane] && v.coordinates.s >= kArrivalDistance; }

  // _agent_rewards (collision, high_speed, arrived, on_road).
  RewardTerms agent_terms(const Vehicle& v, const EnvConfig& c) const {
    RewardTerms t;
    t.collision = v.crashed ? 1.0 : 0.0;
    t.high_speed = std::clamp(lmap(v.speed, c.reward_speed_min, c.reward_speed_max, 0, 1), 0.0, 1.0);
    t.arrived = arrived(v) ? 1.0 : 0.0;
    t.on_road = road()->lane(v.lane).on_lane(v.position()) ? 1.0 : 0.0;
    return t;
  }

  // _agent_reward: weighted (on_road has no weight), replaced by
  // arrived_reward once arrived, times on_road, optionally normalised.
  static double agent_reward(const RewardTerms& t, const EnvConfig& c) {
    double reward = c.collision_reward * t.collision + c.high_speed_reward * t.high_speed + c.arrived_reward * t.arrived;
    if (t.arrived != 0) reward = c.arrived_reward;
    reward *= t.on_road;
    if (c.normalize_reward) reward = lmap(reward, c.collision_reward, c.arrived_reward, 0, 1);
    return reward;
  }

  // _spawn_vehicle: with probability `probability` an IDM vehicle near
  // `longitudinal` + 5 m along a random incoming road at about 8 m/s, routed
  // to another corner's exit (the opposite one if go_straight), unless it is
  // within 15 m of a vehicle.
  void spawn(double longitudinal, double position_deviation, double speed_deviation, double probability,
             bool go_straight, std::vector<Vehicle>* vehicles, NumpyGenerator* rng) const {
    const RoadNetwork& net = *road();
    if (rng->uniform(0, 1) > probability) return;
    // choice(range(4), size=2, replace=False): Floyd's algorithm, then the shuffle
    int route[2];
    route[0] = static_cast<int>(rng->choice(3));
    route[1] = static_cast<int>(rng->choice(4));
    if (route[1] == route[0]) route[1] = 3;
    std::swap(route[rng->choice(2)], route[1]);
    if (go_straight) route[1] = (route[0] + 2) % 4;
    const double s = longitudinal + 5.0 + rng->normal() * position_deviation;
    const double speed = 8.0 + rng->normal() * speed_deviation;
    Vehicle v = make_on_lane(net, net.lane_id(node("o", route[0]), node("ir", route[0]), 0), s, speed);
    for (const Vehicle& other : *vehicles) {
      if (distance(other.position(), v.position()) < kSpawnClearance) return;
    }
    v.route = net.plan_route(v.lane, node("o", route[1]));
    v.delta = random_delta(rng);
    vehicles->push_back(v);
  }

  std::vector<bool> exit_lane_;  // [LaneId]: an exit road (il*, o*)
};

}  // namespace

std::unique_ptr<const ScenarioRules> make_intersection_rules(const EnvConfig& /*config*/) {
  return std::make_unique<const IntersectionRules>(intersection_road());
}

}  // namespace sarad::sim
