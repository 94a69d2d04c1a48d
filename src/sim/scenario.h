// One highway-env env class's own rules: its road, the vehicles of a reset,
// its reward terms, reward, termination and truncation, and what it does
// around the simulation (warm-up, regulation, spawning). Everything else (vehicles, controllers, collisions,
// observations, actions) is the one engine every scenario shares
// (HighwayEnv). Each scenario implements ScenarioRules in its own file
// (highway.cpp, merge.cpp, two_way.cpp, u_turn.cpp, roundabout.cpp, exit.cpp,
// intersection.cpp, racetrack.cpp, lane_keeping.cpp, parking.cpp);
// make_scenario_rules picks one by EnvConfig::scenario.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "sim/action.h"
#include "sim/config.h"
#include "sim/numpy_random.h"
#include "sim/road_network.h"
#include "sim/traffic.h"
#include "sim/vehicle.h"

namespace sarad::sim {

// Raw reward terms (info["rewards"]); which ones a scenario has:
// ScenarioRules::reward_term_names.
struct RewardTerms {
  double collision = 0;   // 1 if the ego crashed
  // highway: target lane id / (lanes - 1); merge: the current lane's id
  double right_lane = 0;
  // highway: forward speed mapped from reward_speed_range onto [0, 1], clipped;
  // merge: the speed so mapped, unclipped; two-way: speed index / (speeds - 1);
  // u-turn: the speed mapped and clipped; roundabout: the ego's speed index / 2
  double high_speed = 0;
  double on_road = 0;      // highway, u-turn, roundabout: 1 if the ego is on its lane
  double lane_change = 0;  // merge, roundabout: 1 if the action was LANE_LEFT or LANE_RIGHT
  // merge: sum of (target speed - speed) / target speed over the driven
  // vehicles on the merge lane (b, c, 2)
  double merging_speed = 0;
  // two-way: (lanes - 1 - target lane id) / (lanes - 1), lanes of the ego's
  // road (NaN or infinite on a one-lane road, where highway-env divides by zero);
  // u-turn: the current lane's id / max(lanes - 1, 1)
  double left_lane = 0;
  // exit: 1 if the ego's target lane is (1, 2, lanes_count) or the ramp (2, exit, 0)
  double goal = 0;
  // intersection: 1 if the ego is 25 m or more along an exit lane (il*, o*), any exit
  double arrived = 0;
  // parking: compute_reward of the ego (achieved) and its goal (desired),
  // -(sum_i reward_weights_i |achieved_i - desired_i|)^0.5 (not in info)
  double goal_proximity = 0;
  // racetrack: 1 / (1 + lane_centering_cost r^2), r [m] the ego's lateral
  // coordinate on its lane
  double lane_centering = 0;
  // racetrack: the action's norm (TakenAction::norm)
  double action = 0;
};

// One key of info["rewards"] and its term.
struct RewardTermName {
  const char* name;
  double RewardTerms::*term;
};

// _reward, _is_terminated and _is_truncated of one step.
struct StepOutcome {
  StepOutcome() = default;
  // A step's reward and flags, the info keys empty (each scenario's usual outcome).
  StepOutcome(double reward, bool terminated, bool truncated)
      : reward(reward), terminated(terminated), truncated(truncated) {}
  double reward = 0;
  bool terminated = false;
  bool truncated = false;
  // info["is_success"] of the envs whose step() adds it (exit, parking); empty: no such key
  std::optional<bool> is_success;
  // info["agents_rewards"] and info["agents_terminated"] (intersection): per
  // ego in road order, _agent_reward and _agent_is_terminal; empty: no such keys
  std::vector<double> agents_rewards;
  std::vector<bool> agents_terminated;
};

// utils.lmap: v mapped linearly from [x0, x1] onto [y0, y1], unclipped.
inline double lmap(double v, double x0, double x1, double y0, double y1) {
  return y0 + (v - x0) * (y1 - y0) / (x1 - x0);
}

// Contract: one instance per env, immutable after construction (copies of
// an env share it); the road is built by the constructor from the config.
// Every method is a pure function of its arguments, but make_scene's,
// finish_scene's and after_step's draws from the generator.
// A reset is make_scene, warm_up_substeps simulation sub-steps, finish_scene;
// a simulation sub-step is road.act(), before_move, the vehicles' step and
// the collisions; a policy step is before_action, the action, its sub-steps,
// the observation (before the sub-steps with observes_before_moving) and
// outcome, then after_step.
class ScenarioRules {
 public:
  explicit ScenarioRules(std::shared_ptr<const RoadNetwork> road) : road_(std::move(road)) {}
  virtual ~ScenarioRules() = default;

  const std::shared_ptr<const RoadNetwork>& road() const { return road_; }

  // info["rewards"]' keys in highway-env's order.
  virtual const std::vector<RewardTermName>& reward_term_names() const = 0;
  // _make_vehicles / _create_vehicles: the vehicles of a reset (those
  // before the warm-up, if any), in highway-env's road order, road objects
  // last.
  virtual std::vector<Vehicle> make_scene(const EnvConfig& config, NumpyGenerator* rng) const = 0;
  // The simulation sub-steps between make_scene and finish_scene; by default none.
  virtual int warm_up_substeps(const EnvConfig& /*config*/) const { return 0; }
  // The rest of the scene after the warm-up (if any), drawn from state->rng; by default nothing.
  virtual void finish_scene(const EnvConfig& /*config*/, EnvState* /*state*/) const {}
  // The IDM constants the other vehicles drive with; by default IDMVehicle's.
  virtual IdmConstants idm_constants() const { return IdmConstants::kIdmVehicle; }
  // In every simulation sub-step, after every vehicle acted and before they
  // move (RegulatedRoad.step); `road_step` counts the sub-steps since the
  // road was built, the warm-up's and this one included. By default nothing.
  virtual void before_move(const EnvConfig& /*config*/, int64_t /*road_step*/, EnvState* /*state*/) const {}
  // At the start of a policy step, before the action is applied; by default nothing.
  virtual void before_action(const EnvConfig& /*config*/, EnvState* /*state*/) const {}
  // Whether a step's observation is taken after the action and before the
  // sub-steps (LaneKeepingEnv.step) instead of after them.
  virtual bool observes_before_moving() const { return false; }
  // Whether a step's info holds AbstractEnv._info's keys (speed, crashed,
  // action, rewards); LaneKeepingEnv.step's info is {}.
  virtual bool reports_step_info() const { return true; }
  // _rewards of `state` after `action` (its id a meta action for
  // DiscreteMetaAction; IDLE after a reset).
  virtual RewardTerms reward_terms(const EnvState& state, const EnvConfig& config, const TakenAction& action) const = 0;
  virtual StepOutcome outcome(const EnvState& state, const EnvConfig& config, const RewardTerms& terms) const = 0;
  // Whether reset's info has is_success too (the envs whose _info adds it,
  // as parking's; exit's step() adds it, so its reset info has none).
  virtual bool success_in_reset_info() const { return false; }
  // After one policy step's observation and outcome (clearing and spawning
  // vehicles; the returned observation and info never show them); returns
  // whether it added or removed vehicles (the env then locates them again).
  // By default nothing.
  virtual bool after_step(const EnvConfig& /*config*/, EnvState* /*state*/) const { return false; }

 private:
  std::shared_ptr<const RoadNetwork> road_;
};

// The rules of config.scenario, their road built from `config`.
std::unique_ptr<const ScenarioRules> make_scenario_rules(const EnvConfig& config);

}  // namespace sarad::sim
