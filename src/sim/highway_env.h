// HighwayEnv: highway-env's highway-v0 / highway-fast-v0, merge-v0, two-way-v0, u-turn-v0,
// roundabout-v0, exit-v0, intersection-v0, lane-keeping-v0 and their variants, step for step: one engine (vehicles, controllers, collisions, observations,
// actions), its ScenarioRules (sim/scenario.h, picked by EnvConfig::scenario) choosing the road,
// the scene of a reset, the reward and the end of an episode.
//
// Gym-style: reset(seed) draws the scene highway-env draws for
// reset(seed=seed); step(action) runs the frames of one policy step and
// returns observation, reward, terminated, truncated and info. The returned
// references stay valid until the next reset/step/restore of the same env.
// Not thread-safe; use one env per thread (see VecEnv).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sim/action.h"
#include "sim/collision.h"
#include "sim/config.h"
#include "sim/image.h"
#include "sim/scenario.h"
#include "sim/scene.h"
#include "sim/traffic.h"
#include "sim/vehicle.h"

namespace sarad::sim {

// Row-major observation: vehicles_count rows x features columns, float32
// (of each observation type its own shape, HighwayEnv::observation_shape);
// with MultiAgentObservation, one such block per agent, agent after agent.
using Observation = std::vector<float>;

// What the observation can hold in a column of feature `f` (rows of absent
// vehicles are 0): [-1, 1] for normalised and clipped kinematics, presence
// [0, 1], cos_h and sin_h [-1, 1], ang_off [-pi, pi], +-infinity where
// nothing bounds the feature (highway-env declares +-infinity for all).
struct FeatureRange {
  float low, high;
};
FeatureRange feature_range(Feature f, const ObservationConfig& observation);

struct StepResult {
  const Observation* observation = nullptr;
  double reward = 0;
  // the ego crashed (or left the road with offroad_terminal; merge: passed
  // x = 370 m)
  bool terminated = false;
  // time >= duration (never in merge), or max_episode_steps policy steps done (two-way)
  bool truncated = false;
  // info
  double speed = 0;  // ego speed [m/s]
  bool crashed = false;
  // The id stepped (DiscreteMetaAction: of action_set(); DiscreteAction);
  // for a ContinuousAction, reward_action of its values; with
  // MultiAgentAction, the first agent's (the reward terms' action).
  int action = kIdle;
  // np.linalg.norm of the action stepped (TakenAction::norm; 0 after a reset)
  double action_norm = 0;
  RewardTerms rewards;
  std::optional<bool> is_success;  // exit: info["is_success"]; empty for the other scenarios
  // intersection: info["agents_rewards"], info["agents_terminated"] per ego; empty for the others
  std::vector<double> agents_rewards;
  std::vector<bool> agents_terminated;
};

// Road.close_objects_to as the observation uses it: the other vehicles
// within 200 m of vehicle `observer` (an ego) (and, unless see_behind, less than 10 m behind),
// then, if include_obstacles, the road objects within 200 m and less than
// 10 m behind; nearest first by |lane distance|, ties in that order. Fills
// `out` (reused storage).
void close_vehicles(const EnvState& state, int observer, bool see_behind, bool include_obstacles,
                    std::vector<int>* out);

class HighwayEnv {
 public:
  // Called after every simulation sub-step with the state after it.
  using FrameObserver = std::function<void(const EnvState&)>;

  // Validates the config (throws InputError). The env starts on a scene
  // drawn from an OS-entropy generator, as highway-env's constructor does.
  explicit HighwayEnv(EnvConfig config);

  // A fresh generator from `seed`, then the scene.
  const Observation& reset(uint64_t seed);
  // Continues the current generator.
  const Observation& reset();
  // Starts from a given scene; the generator is left as it is.
  // Throws InputError when a vehicle is off the road.
  const Observation& reset(const Scene& scene);

  // A DiscreteMetaAction id (of action_set()) or a DiscreteAction id.
  // REQUIRES: 0 <= action < the type's action count (action_set().count,
  // discrete_action_count) (throws std::out_of_range otherwise); not a
  // ContinuousAction env (throws InputError).
  const StepResult& step(int action);
  // A ContinuousAction: throws InputError, stepping nothing, when `action`
  // is not in the space (continuous_action_problem) or the env's actions
  // are not continuous.
  const StepResult& step(const ContinuousValues& action);
  // MultiAgentAction: one action id per controlled vehicle, in their order
  // (its action_config is DiscreteMetaAction: the only type validate lets
  // intersection have). Throws InputError, stepping nothing, for another
  // count, an id out of range, or an env without MultiAgentAction (whose
  // step(int) and step(ContinuousValues) refuse a MultiAgentAction env in turn).
  const StepResult& step(const std::vector<int>& actions);
  // The agents an action is for: controlled_vehicles with MultiAgentAction, else 1.
  int action_agents() const { return config_.multi_agent_action ? config_.controlled_vehicles : 1; }
  // DiscreteMetaAction's action ids and their meta actions (its longitudinal
  // and lateral options).
  const ActionSet& action_set() const { return actions_; }

  // DiscreteMetaAction's available actions; empty for the other action types
  // (highway-env's get_available_actions raises NotImplementedError there).
  AvailableActions available_actions() const;
  // Those of the `agent`-th controlled vehicle (MultiAgentAction's per agent).
  AvailableActions available_actions(int agent) const;
  // The reward terms of the current state (info["rewards"]; after a step
  // they equal last_step().rewards), for action id `action` or ContinuousAction
  // values (merge's lane change term, racetrack's action term) or, without
  // one, the last step's action (IDLE after a reset).
  RewardTerms reward_terms(int action) const { return reward_terms(taken_action(action)); }
  RewardTerms reward_terms(const ContinuousValues& action) const { return reward_terms(taken_action(action)); }
  RewardTerms reward_terms() const { return reward_terms(TakenAction{result_.action, result_.action_norm}); }
  // Reward, end flags and the per-agent info of the current state (a
  // step's, or reset's for its info).
  StepOutcome outcome() const { return rules_->outcome(state_, config_, reward_terms()); }
  const Observation& observation() const { return observation_; }
  // The observation in double for the types highway-env gives float64 values
  // (KinematicsGoal, AttributesObservation; observation() holds them as
  // float32), observation_shape() of them; empty for the other types.
  const std::vector<double>& float64_observation() const { return float64_observation_; }
  const StepResult& last_step() const { return result_; }

  EnvState snapshot() const { return state_; }
  void restore(const EnvState& state);
  const EnvState& state() const { return state_; }
  const EnvConfig& config() const { return config_; }
  const RoadNetwork& road() const { return *road_; }
  const ScenarioRules& rules() const { return *rules_; }
  // info["rewards"]' keys in highway-env's order.
  const std::vector<RewardTermName>& reward_term_names() const { return rules_->reward_term_names(); }

  void set_frame_observer(FrameObserver observer) { frame_observer_ = std::move(observer); }

  // The observation as a rows x columns matrix: Kinematics' vehicles x
  // features; TimeToCollision's (speeds x lanes) x time bins; OccupancyGrid's
  // (layers x x cells) x y cells; Lidar's cells x [distance, speed];
  // Grayscale's (stack x W) x H; AttributesObservation's (attributes x 4) x 1;
  // KinematicsGoal's 3 (observation, achieved_goal, desired_goal) x features.
  int observation_rows() const { return observation_rows_; }
  int observation_columns() const { return observation_columns_; }
  // Its shape as highway-env's observation space has it (2 or 3 axes): one agent's.
  const std::vector<int>& observation_shape() const { return observation_shape_; }
  // The agents observed (MultiAgentObservation: controlled_vehicles; else 1,
  // the first ego), each a block of observation_rows() x observation_columns().
  int observation_agents() const { return observation_agents_; }

 private:
  void start_episode();  // after the scene: time 0, located, observed
  // The frames of one policy step, `act()` applying the actions to the egos at the first.
  template <typename Act>
  const StepResult& run_step(const TakenAction& action, const Act& act);
  // An ego's command for the step (ContinuousAction, DiscreteAction).
  void apply_command(const ContinuousValues& values, Vehicle* ego) const;
  // The checks of step(int) and step(ContinuousValues) for one agent's
  // action (out_of_range, InputError), `agent` naming it in the message (-1: the only one).
  void check_action_id(int action, int agent) const;
  void check_action_values(const ContinuousValues& action, int agent) const;
  void refuse_multi_agent_action() const;
  AvailableActions available_actions_of(const Vehicle& ego) const;
  // The observation of the current state (AttributesObservation's as the
  // state holds it): draws nothing, so restore() reproduces an observation.
  void observe();
  // highway-env's observe(): AttributesObservation's draws and values into the state, then observe().
  void take_observation();
  // The observation of vehicle `observer` into `out`, with agent `agent`'s column scales.
  void observe_one(int agent, int observer, float* out);
  // The rules' terms for `action` as given (a DiscreteMetaAction id turned into its meta action).
  RewardTerms reward_terms(const TakenAction& action) const;
  void evaluate_step_outcome();
  // One simulation sub-step of dt [s], the road's `road_step`-th (ScenarioRules::before_move).
  void substep(double dt, int64_t road_step);
  // How column `col` of the observation is scaled (normalize_obs): lmap from
  // [low, high] onto [-1, 1] when active. Fixed at the start of an episode.
  struct ColumnScale {
    bool active = false;
    double low = 0, high = 0;
  };
  void set_column_scales();  // every agent's

  const EnvConfig config_;
  std::shared_ptr<const RoadNetwork> road_;  // the road of config_, shared with every snapshot
  std::shared_ptr<const ScenarioRules> rules_;  // config_.scenario's, shared by copies of the env
  ActionSet actions_;
  IdmConstants idm_constants_ = IdmConstants::kIdmVehicle;  // rules_'s
  int warm_up_substeps_ = 0;  // rules_'s for config_
  int observation_rows_ = 0, observation_columns_ = 0, observation_agents_ = 1;
  std::vector<int> observation_shape_;
  std::vector<double> grid_;  // TimeToCollision's and OccupancyGrid's scratch
  Image picture_;             // GrayscaleObservation's scratch
  // [agent * columns + column], set at the first observation (KinematicObservation)
  std::vector<ColumnScale> column_scales_;
  EnvState state_;
  Observation observation_;
  std::vector<double> float64_observation_;  // KinematicsGoal's and AttributesObservation's values
  StepResult result_;
  FrameObserver frame_observer_;
  std::vector<int> scratch_;  // observation candidate indices
  LaneId ego_x_lane_ = -1;    // ExitObservation: the lane the ego row's x is measured along
  // scratch of the traffic step, no state: vehicles by x, collision candidates
  RoadOrder road_order_;
  std::vector<std::pair<int, int>> collision_pairs_;
  SpeedBounds ego_speeds_;  // the ego's MIN_SPEED, MAX_SPEED (ContinuousAction's speed_range)
};

}  // namespace sarad::sim
