// The action types of highway-env's envs/common/action.py, on every road:
//
// - DiscreteMetaAction: the five meta actions (ids and names below, the
//   ones available in a state); the ego is an MDPVehicle tracking a target
//   lane and one of EnvConfig::target_speeds.
// - ContinuousAction: `continuous_size` values in [-1, 1], [acceleration,
//   steering] (or the one enabled), mapped linearly onto acceleration_range
//   [m/s^2] and steering_range [rad]; the ego is a plain Vehicle
//   (Vehicle::controlled false) driven by that command, held for the whole
//   policy step, its speed clipped to speed_range (or +-40 m/s).
// - DiscreteAction: ContinuousAction quantised, actions_per_axis values per
//   axis (numpy.linspace(-1, 1, n) in float32), action k the k-th of their
//   product, acceleration major.
//
// HighwayEnv::step(int) takes DiscreteMetaAction and DiscreteAction ids,
// HighwayEnv::step(ContinuousValues) ContinuousAction values.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>

namespace sarad::sim {

// DiscreteMetaAction ids.
enum Action : int { kLaneLeft = 0, kIdle = 1, kLaneRight = 2, kFaster = 3, kSlower = 4 };
constexpr int kNumActions = 5;

const char* action_name(int action);
// "LANE_LEFT".."SLOWER" or "0".."4"; throws InputError naming the token.
int parse_action(std::string_view token);

// DiscreteMetaAction's action ids for its `longitudinal` and `lateral`
// options (docs/spec/road-network.md s.13): both, the five above; only
// longitudinal, 0 SLOWER, 1 IDLE, 2 FASTER (intersection); only lateral,
// 0 LANE_LEFT, 1 IDLE, 2 LANE_RIGHT.
struct ActionSet {
  std::array<int, kNumActions> meta{};  // [action id] -> the meta action (Action)
  int count = 0;
  // The id of meta action `action`, -1 when the set lacks it.
  int id_of(int action) const;
};
// REQUIRES: longitudinal or lateral.
ActionSet action_set(bool longitudinal, bool lateral);

// The actions highway-env reports as available, in its order
// (IDLE, LANE_LEFT, LANE_RIGHT, FASTER, SLOWER when they apply).
struct AvailableActions {
  std::array<int, kNumActions> ids{};
  int count = 0;
  bool contains(int action) const;
  const int* begin() const { return ids.data(); }
  const int* end() const { return ids.data() + count; }
};

// highway-env's action "type".
enum class ActionType { kDiscreteMeta, kContinuous, kDiscrete };
const char* action_type_name(ActionType type);  // "DiscreteMetaAction", ...

// The action sub-config's keys beyond DiscreteMetaAction's target_speeds
// (EnvConfig::target_speeds). ContinuousAction and DiscreteAction read every
// key here but actions_per_axis (DiscreteAction only) and speed_range
// (ContinuousAction only).
struct ActionConfig {
  ActionType type = ActionType::kDiscreteMeta;
  double acceleration_range[2] = {-5, 5};  // [m/s^2]: action -1 maps onto [0], 1 onto [1]
  double steering_range[2] = {-0.78539816339744828, 0.78539816339744828};  // [rad], +-pi/4
  // The ego's MIN_SPEED and MAX_SPEED [m/s]; empty: Vehicle's -40, 40.
  std::optional<std::array<double, 2>> speed_range;
  bool longitudinal = true;  // an acceleration axis
  bool lateral = true;       // a steering axis
  bool clip = true;          // np.clip to [-1, 1]: a no-op, actions outside the space are refused
  // The ego is a BicycleVehicle (vehicle/dynamics.py: lateral slip and yaw
  // rate, EnvState::bicycle) instead of a kinematic Vehicle.
  bool dynamical = false;
  int actions_per_axis = 3;  // DiscreteAction, >= 1

  bool operator==(const ActionConfig&) const = default;
};

// ContinuousAction's and DiscreteAction's axes: 2, or 1 with one of
// longitudinal and lateral off.
inline int continuous_size(const ActionConfig& c) { return c.longitudinal && c.lateral ? 2 : 1; }
// The ids of a discrete action type: DiscreteMetaAction's action_set (5 meta
// actions, or 3 with longitudinal or lateral off), or actions_per_axis^size.
int discrete_action_count(const ActionConfig& c);

// ContinuousAction values: continuous_size(config) of them, each in [-1, 1].
struct ContinuousValues {
  std::array<double, 2> values{};
  int size = 0;
};
// Why `action` is not in the action space of `c` (a NaN, a value outside
// [-1, 1], the wrong number of values), or "" when it is.
std::string continuous_action_problem(const ActionConfig& c, const ContinuousValues& action);
// DiscreteAction id `index` (REQUIRES 0 <= index < discrete_action_count)
// as the continuous action it stands for.
ContinuousValues discrete_action_values(const ActionConfig& c, int index);

// The ego's low-level command (Vehicle.act's dict): ContinuousAction.get_action.
struct Command {
  double acceleration = 0;  // [m/s^2]
  double steering = 0;      // [rad]
};
Command continuous_command(const ActionConfig& c, const ContinuousValues& action);

// What highway-env's `action in [0, 2]` (merge's and roundabout's lane
// change term) makes of a ContinuousAction: kLaneLeft for a one-value action
// of exactly 0 (2 lies outside the space), IDLE for any other. (A two-value
// action makes numpy raise; such configs are refused, EnvConfig's validate.)
int reward_action(const ContinuousValues& action);

// The action as a step's reward terms read it (_rewards(action)).
struct TakenAction {
  // A DiscreteMetaAction or DiscreteAction id as given; for ContinuousAction
  // values, reward_action of them.
  int id = kIdle;
  // np.linalg.norm of the action as given (racetrack's action_reward): |id|
  // for an id; for values, their Euclidean norm in float32, the Box's dtype
  // (squares, sum and square root each rounded to float32, as numpy does).
  double norm = 0;
};
TakenAction taken_action(int id);
TakenAction taken_action(const ContinuousValues& action);

}  // namespace sarad::sim
