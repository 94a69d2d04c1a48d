#include "sim/action.h"

#include <algorithm>
#include <string>

#include "base/error.h"

namespace sarad::sim {
namespace {

constexpr const char* kActionNames[kNumActions] = {"LANE_LEFT", "IDLE", "LANE_RIGHT", "FASTER", "SLOWER"};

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

}  // namespace sarad::sim
