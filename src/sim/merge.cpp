#include "sim/merge.h"

#include "sim/action.h"
#include "sim/traffic.h"

namespace sarad::sim {

MergeRoad merge_road() {
  constexpr double kPi = 3.14159265358979323846;
  constexpr double kBefore = 150, kConverging = 80, kMerge = 80, kAfter = 150;  // [m] ends
  constexpr double kWidth = 4;        // [m] StraightLane.DEFAULT_WIDTH
  constexpr double kAmplitude = 3.25;  // [m] of the converging sine
  constexpr LineType c = LineType::kContinuousLine, s = LineType::kStriped, n = LineType::kNone;
  auto lines = [](LineType left, LineType right, bool forbidden = false) {
    LaneProperties p;
    p.line_types = {left, right};
    p.forbidden = forbidden;
    return p;
  };
  MergeRoad out;
  RoadNetwork& net = out.network;
  // the highway: lane i of a -> b, b -> c, c -> d in turn (the order fixes the graph order)
  const LaneProperties highway[2] = {lines(c, s), lines(n, c)};
  const LaneProperties merging[2] = {lines(c, s), lines(n, s)};
  for (int i = 0; i < 2; ++i) {
    const double y = i * kWidth;
    net.add_lane("a", "b", Lane::straight({0, y}, {kBefore + kConverging, y}, highway[i]));
    net.add_lane("b", "c", Lane::straight({kBefore + kConverging, y}, {kBefore + kConverging + kMerge, y}, merging[i]));
    net.add_lane("c", "d", Lane::straight({kBefore + kConverging + kMerge, y},
                                          {kBefore + kConverging + kMerge + kAfter, y}, highway[i]));
  }
  // the ramp, each lane derived from the previous one's positions as upstream does
  const double y_ramp = 6.5 + 4 + 4;
  const Lane ljk = Lane::straight({0, y_ramp}, {kBefore, y_ramp}, lines(c, c, true));
  const Lane lkb = Lane::sine(ljk.position(kBefore, -kAmplitude), ljk.position(kBefore + kConverging, -kAmplitude),
                              kAmplitude, 2 * kPi / (2 * kConverging), kPi / 2, lines(c, c, true));
  const Vec2 merge_start = lkb.position(kConverging, 0);
  const Lane lbc = Lane::straight(merge_start, {merge_start.x + kMerge, merge_start.y}, lines(n, c, true));
  net.add_lane("j", "k", ljk);
  net.add_lane("k", "b", lkb);
  net.add_lane("b", "c", lbc);
  out.obstacle = lbc.position(kMerge, 0);
  out.merge_lane = net.lane_id("b", "c", 2);
  return out;
}

std::vector<Vehicle> merge_scene(const MergeRoad& road, const std::vector<double>& target_speeds,
                                 NumpyGenerator* rng) {
  const RoadNetwork& net = road.network;
  std::vector<Vehicle> vehicles;
  Vehicle ego = make_vehicle(net, net.lane(net.lane_id("a", "b", 1)).position(30.0, 0.0), 0, 30.0);
  make_ego(target_speeds, &ego);
  vehicles.push_back(ego);
  struct Start {
    double s, speed;  // [m], [m/s] before the random offsets
  };
  for (const Start start : {Start{90.0, 29.0}, Start{70.0, 31.0}, Start{5.0, 31.5}}) {
    const Lane& lane = net.lane(net.lane_id("a", "b", static_cast<int>(rng->choice(2))));
    const Vec2 position = lane.position(start.s + rng->uniform(-5.0, 5.0), 0.0);
    const double speed = start.speed + rng->uniform(-1.0, 1.0);
    Vehicle v = make_vehicle(net, position, 0, speed);
    v.timer = initial_timer(position);
    vehicles.push_back(v);
  }
  const Vec2 ramp = net.lane(net.lane_id("j", "k", 0)).position(110.0, 0.0);
  Vehicle merging = make_vehicle(net, ramp, 0, 20.0);
  merging.timer = initial_timer(ramp);
  merging.target_speed = 30.0;
  vehicles.push_back(merging);
  vehicles.push_back(make_obstacle(net, road.obstacle));
  return vehicles;
}

namespace {

class MergeRules final : public ScenarioRules {
 public:
  explicit MergeRules(std::shared_ptr<const MergeRoad> merge)
      : ScenarioRules(std::shared_ptr<const RoadNetwork>(merge, &merge->network)), merge_(std::move(merge)) {}

  const std::vector<RewardTermName>& reward_term_names() const override {
    static const std::vector<RewardTermName> names = {{"collision_reward", &RewardTerms::collision},
                                                      {"right_lane_reward", &RewardTerms::right_lane},
                                                      {"high_speed_reward", &RewardTerms::high_speed},
                                                      {"lane_change_reward", &RewardTerms::lane_change},
                                                      {"merging_speed_reward", &RewardTerms::merging_speed}};
    return names;
  }

  std::vector<Vehicle> make_scene(const EnvConfig& config, NumpyGenerator* rng) const override {
    return merge_scene(*merge_, config.target_speeds, rng);
  }

  // MergeEnv._rewards.
  RewardTerms reward_terms(const EnvState& state, const EnvConfig& c, int action) const override {
    const RoadNetwork& net = merge_->network;
    const Vehicle& ego = state.vehicles.front();
    RewardTerms terms;
    terms.collision = ego.crashed ? 1.0 : 0.0;
    terms.right_lane = net.index(ego.lane).id;
    terms.high_speed = lmap(ego.speed, c.reward_speed_min, c.reward_speed_max, 0, 1);
    terms.lane_change = action == kLaneLeft || action == kLaneRight ? 1.0 : 0.0;
    for (const Vehicle& v : state.vehicles) {
      if (!v.is_obstacle && v.lane == merge_->merge_lane) terms.merging_speed += (v.target_speed - v.speed) / v.target_speed;
    }
    return terms;
  }

  // MergeEnv._reward (always normalised), _is_terminated; never truncated.
  StepOutcome outcome(const EnvState& state, const EnvConfig& c, const RewardTerms& terms) const override {
    const double reward = c.collision_reward * terms.collision + c.right_lane_reward * terms.right_lane +
                          c.high_speed_reward * terms.high_speed + c.lane_change_reward * terms.lane_change +
                          c.merging_speed_reward * terms.merging_speed;
    const Vehicle& ego = state.vehicles.front();
    return {lmap(reward, c.collision_reward + c.merging_speed_reward, c.high_speed_reward + c.right_lane_reward, 0, 1),
            ego.crashed || ego.x > kMergeEndX, false};
  }

 private:
  std::shared_ptr<const MergeRoad> merge_;
};

}  // namespace

std::unique_ptr<const ScenarioRules> make_merge_rules(const EnvConfig& /*config*/) {
  return std::make_unique<const MergeRules>(std::make_shared<const MergeRoad>(merge_road()));
}

}  // namespace sarad::sim
