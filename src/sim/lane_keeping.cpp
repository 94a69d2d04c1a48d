#include "sim/lane_keeping.h"

#include "sim/traffic.h"

namespace sarad::sim {

RoadNetwork lane_keeping_road() {
  constexpr double kPi = 3.14159265358979323846;
  auto lane = [](LineType left, LineType right) {
    LaneProperties p;
    p.width = 10;
    p.line_types = {left, right};
    return p;
  };
  constexpr LineType s = LineType::kStriped, n = LineType::kNone;
  RoadNetwork net;
  net.add_lane("a", "b", Lane::sine({0, 0}, {500, 0}, 5, 2 * kPi / 100, 0, lane(s, s)));
  net.add_lane("c", "d", Lane::straight({50, 50}, {115, 15}, lane(s, s)));
  net.add_lane("d", "a", Lane::straight({115, 15}, {115 + 20, 15 + 20.0 * (15 - 50) / (115 - 50)}, lane(n, s)));
  return net;
}

namespace {

class LaneKeepingRules final : public ScenarioRules {
 public:
  LaneKeepingRules()
      : ScenarioRules(std::make_shared<const RoadNetwork>(lane_keeping_road())),
        approach_(road()->lane_id("c", "d", 0)),
        sine_(road()->lane_id("a", "b", 0)) {}

  // LaneKeepingEnv has no _rewards: its info has no reward terms.
  const std::vector<RewardTermName>& reward_term_names() const override {
    static const std::vector<RewardTermName> names;
    return names;
  }

  // _make_vehicles: the ego 50 m along (c, d, 0), 4 m to its left, heading
  // as the lane, at 8.3 m/s (a BicycleVehicle: HighwayEnv makes it plain,
  // its BicycleState zero). Draws nothing.
  std::vector<Vehicle> make_scene(const EnvConfig& /*config*/, NumpyGenerator* /*rng*/) const override {
    const Lane& lane = road()->lane(approach_);
    Vehicle ego = make_vehicle(*road(), lane.position(50, -4), lane.heading_at(0), 8.3);
    ego.is_ego = true;
    return {ego};
  }

  // _make_road: the reference lane starts as (c, d, 0).
  void finish_scene(const EnvConfig& /*config*/, EnvState* state) const override { state->reference_lane = approach_; }

  // step: `if self.lanes and not self.lane.on_lane(position)`, the next lane of [(c, d, 0), (a, b, 0)].
  void before_action(const EnvConfig& /*config*/, EnvState* state) const override {
    if (state->reference_lane == approach_ && !road()->lane(approach_).on_lane(state->ego().position()))
      state->reference_lane = sine_;
  }

  bool observes_before_moving() const override { return true; }
  bool reports_step_info() const override { return false; }

  RewardTerms reward_terms(const EnvState& /*state*/, const EnvConfig& /*config*/, const TakenAction& /*action*/) const override {
    return {};
  }

  // _reward: 1 - (lat / width)^2 on the reference lane; never terminated;
  // truncated by the registration's TimeLimit.
  StepOutcome outcome(const EnvState& state, const EnvConfig& c, const RewardTerms& /*terms*/) const override {
    const Lane& lane = road()->lane(state.reference_lane);
    const double lat = lane.local_coordinates(state.ego().position()).r;
    const double ratio = lat / lane.properties().width;
    return {1 - ratio * ratio, false,
            c.max_episode_steps > 0 && state.steps / c.frames_per_action() >= c.max_episode_steps};
  }

 private:
  LaneId approach_, sine_;
};

}  // namespace

std::unique_ptr<const ScenarioRules> make_lane_keeping_rules(const EnvConfig& /*config*/) {
  return std::make_unique<const LaneKeepingRules>();
}

}  // namespace sarad::sim
