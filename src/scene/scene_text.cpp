#include "scene/scene_text.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "sim/traffic_view.h"

namespace sarad::scene {
namespace {

constexpr int kNeighbours = 9;  // closest vehicles considered

std::string ordinal_lane(int lane, int lanes) {
  static const char* kOrdinals[] = {"first", "second", "third", "fourth", "fifth", "sixth"};
  if (lanes == 1) return "the only lane";
  if (lane == 0) return "the leftmost lane";
  if (lane == lanes - 1) return "the rightmost lane";
  if (lane < 6) return std::string("the ") + kOrdinals[lane] + " lane from the left";
  return "lane " + std::to_string(lane + 1) + " from the left";
}

// 2 decimals; a value that rounds to zero is "0.00", never "-0.00".
std::string fixed2(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return std::string(buf) == "-0.00" ? "0.00" : buf;
}

const char* kActionLines[sim::kNumActions] = {
    "Turn-left - change lane to the left of the current lane",
    "IDLE - remain in the current lane with current speed",
    "Turn-right - change lane to the right of the current lane",
    "Acceleration - accelerate the vehicle",
    "Deceleration - decelerate the vehicle",
};

}  // namespace

std::string scene_description(const sim::EnvConfig& config, const sim::EnvState& state) {
  const sim::Vehicle& ego = state.ego();
  std::string text = "You are driving on a road with " + std::to_string(config.lanes_count) +
                     " lanes, and you are currently driving in " + ordinal_lane(ego.lane, config.lanes_count) + ". ";
  text += "Your current position is (" + fixed2(ego.x) + ", " + fixed2(ego.y) + ") m, speed is " + fixed2(ego.speed) +
          " m/s, acceleration is " + fixed2(ego.acceleration) + " m/s^2, and lane position is " + fixed2(ego.x) + " m.";
  if (ego.target_lane != ego.lane) {
    text += " You are changing lanes towards " + ordinal_lane(ego.target_lane, config.lanes_count) + ".";
  }
  text += "\n";
  // the closest vehicles within the perception distance, nearest ahead and behind per lane group
  std::vector<int> close;
  sim::close_vehicles(state, state.ego_index(), /*see_behind=*/true, /*include_obstacles=*/false, &close);
  if (close.size() > kNeighbours) close.resize(kNeighbours);
  struct Group {
    int lane;
    const char* relation;
  };
  // lanes as the meta-actions and the traffic view count them: from the lane the ego drives to
  const int lane = ego.target_lane;
  const Group groups[] = {{lane, "on the same lane as you"},
                          {lane - 1, "on the lane to your left"},
                          {lane + 1, "on the lane to your right"}};
  std::string neighbours;
  for (const Group& g : groups) {
    if (g.lane < 0 || g.lane >= config.lanes_count) continue;
    int ahead = -1, behind = -1;
    for (int k : close) {
      const sim::Vehicle& v = state.vehicles[k];
      if (!sim::occupies_lane(v, g.lane)) continue;
      int& slot = sim::spacing_of(ego, v).ahead ? ahead : behind;
      if (slot < 0) slot = k;  // `close` is nearest first
    }
    for (int k : {ahead, behind}) {
      if (k < 0) continue;
      const sim::Vehicle& v = state.vehicles[k];
      const bool in_front = k == ahead;
      const sim::Spacing spacing = sim::spacing_of(ego, v);
      const bool beside = spacing.beside() && g.lane != lane;
      neighbours += "- Vehicle " + std::to_string(k) + " is driving " + g.relation + " and is " +
                    (beside ? "beside" : in_front ? "ahead of" : "behind") + " you. The position of it is (" +
                    fixed2(v.x) + ", " + fixed2(v.y) + ") m, speed is " + fixed2(v.speed) + " m/s, acceleration is " +
                    fixed2(v.acceleration) + " m/s^2, and lane position is " + fixed2(v.x) + " m. ";
      const std::string relative = "its speed relative to yours is " + fixed2(v.speed - ego.speed) + " m/s";
      if (beside) {
        neighbours += "It overlaps your length: a lane change into its lane would collide now; " + relative + ".\n";
        continue;
      }
      neighbours += "The gap is " + fixed2(spacing.gap) + " m, " + relative + ", and ";
      neighbours += spacing.closing_speed > 0 ? "the time to collision is " + fixed2(spacing.ttc) + " s.\n"
                                              : "the gap is not closing.\n";
    }
  }
  text += neighbours.empty() ? "There are no other vehicles driving near you.\n"
                             : "There are other vehicles driving around you, and below is their basic information:\n" +
                                   neighbours;
  return text;
}

std::string available_actions_text(const sim::AvailableActions& available) {
  std::string text;
  for (int a : available) text += std::string(kActionLines[a]) + " Action_id: " + std::to_string(a) + "\n";
  return text;
}

std::string scene_text(const sim::EnvConfig& config, const sim::EnvState& state, const sim::AvailableActions& available) {
  return scene_description(config, state) + "Available actions:\n" + available_actions_text(available);
}

}  // namespace sarad::scene
