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
