#include "sim/action.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "base/error.h"
#include "sim/scenario.h"

namespace sarad::sim {
namespace {

constexpr const char* kActionNames[kNumActions] = {"LANE_LEFT", "IDLE", "LANE_RIGHT", "FASTER", "SLOWER"};

// numpy.linspace(-1, 1, n)[k] of float32 bounds, computed as numpy does in
// float32: k * (2 / (n - 1)) - 1, the last one 1 exactly.
float linspace_value(int n, int k) {
  if (n == 1) return -1.0f;
  if (k == n - 1) return 1.0f;
  const float step = 2.0f / static_cast<float>(n - 1);
  const float scaled = static_cast<float>(k) * step;
  return scaled + -1.0f;
}

std::string number(double x) {
  std::ostringstream out;
  out.precision(10);
  out << x;
  return out.str();
}

}  // namespace

const char* action_name(int action) {
  return action >= 0 && action < kNumActions ? kActionNames[action] : "?";
}

int parse_action(std::string_view token) {
  for (int a = 0; a < kNumActions; ++a) {
    if (token == kActionNames[a] || token == std::to_string(a)) return a;
  }
  throw InputError("unknown action '" + std::string(token) +
                   "'; actions: LANE_LEFT, IDLE, LANE_RIGHT, FASTER, SLOWER or 0..4");
}

ActionSet action_set(bool longitudinal, bool lateral) {
  ActionSet set;
  auto add = [&](int action) { set.meta[set.count++] = action; };
  if (longitudinal && lateral) {
    for (int a = 0; a < kNumActions; ++a) add(a);
  } else if (longitudinal) {
    add(kSlower), add(kIdle), add(kFaster);
  } else {
    add(kLaneLeft), add(kIdle), add(kLaneRight);
  }
  return set;
}

int ActionSet::id_of(int action) const {
  for (int id = 0; id < count; ++id) {
    if (meta[id] == action) return id;
  }
  return -1;
}

bool AvailableActions::contains(int action) const { return std::find(begin(), end(), action) != end(); }

const char* action_type_name(ActionType type) {
  switch (type) {
    case ActionType::kDiscreteMeta: return "DiscreteMetaAction";
    case ActionType::kContinuous: return "ContinuousAction";
    case ActionType::kDiscrete: return "DiscreteAction";
  }
  return "?";
}

int discrete_action_count(const ActionConfig& c) {
  if (c.type == ActionType::kDiscreteMeta) return action_set(c.longitudinal, c.lateral).count;
  if (c.type == ActionType::kContinuous) return 0;
  int count = 1;
  for (int axis = 0; axis < continuous_size(c); ++axis) count *= c.actions_per_axis;
  return count;
}

std::string continuous_action_problem(const ActionConfig& c, const ContinuousValues& action) {
  const int size = continuous_size(c);
  if (action.size != size)
    return "a ContinuousAction of this config has " + std::to_string(size) + " value" + (size == 1 ? "" : "s") +
           ", got " + std::to_string(action.size);
  for (int k = 0; k < size; ++k) {
    const double v = action.values[k];
    if (std::isnan(v)) return "action[" + std::to_string(k) + "] is NaN";
    if (!(-1 <= v && v <= 1)) return "action[" + std::to_string(k) + "] " + number(v) + " is outside [-1, 1]";
  }
  return "";
}

ContinuousValues discrete_action_values(const ActionConfig& c, int index) {
  ContinuousValues out;
  out.size = continuous_size(c);
  const int n = c.actions_per_axis;
  if (out.size == 2) {
    out.values = {linspace_value(n, index / n), linspace_value(n, index % n)};
  } else {
    out.values[0] = linspace_value(n, index);
  }
  return out;
}

Command continuous_command(const ActionConfig& c, const ContinuousValues& action) {
  // np.clip(action, -1, 1), then utils.lmap of each enabled axis
  auto value = [&](int k) { return c.clip ? std::clamp(action.values[k], -1.0, 1.0) : action.values[k]; };
  Command command;
  int axis = 0;
  if (c.longitudinal) command.acceleration = lmap(value(axis++), -1, 1, c.acceleration_range[0], c.acceleration_range[1]);
  if (c.lateral) command.steering = lmap(value(axis), -1, 1, c.steering_range[0], c.steering_range[1]);
  return command;
}

int reward_action(const ContinuousValues& action) {
  return action.size == 1 && action.values[0] == 0 ? kLaneLeft : kIdle;
}

TakenAction taken_action(int id) { return {id, static_cast<double>(id < 0 ? -id : id)}; }

TakenAction taken_action(const ContinuousValues& action) {
  float squares = 0;
  for (int k = 0; k < action.size; ++k) {
    const float v = static_cast<float>(action.values[k]);
    const float square = v * v;
    squares = k == 0 ? square : squares + square;
  }
  return {reward_action(action), static_cast<double>(std::sqrt(squares))};
}

}  // namespace sarad::sim
