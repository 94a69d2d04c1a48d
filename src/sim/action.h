// DiscreteMetaAction (highway-env's envs/common/action.py): the five meta
// actions' ids and names, and the ones available in a state.
#pragma once

#include <array>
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

}  // namespace sarad::sim
