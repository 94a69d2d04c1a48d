// The ego's surroundings as gaps, speeds and times to collision per lane.
// Shared by the rule expert, the safety features and fallbacks, and the
// memory's scene embedder.
#pragma once

#include <array>

#include "sim/config.h"
#include "sim/vehicle.h"

namespace sarad::sim {

// Nearest vehicles ahead and behind the ego on one lane. A vehicle changing
// lanes counts on both its current and its target lane.
struct LaneGaps {
  bool exists = false;       // the lane is on the road
  double gap_ahead = 1e9;    // [m] bumper to bumper, 1e9 when nobody is ahead
  double lead_speed = 0;     // [m/s]
  double ttc_ahead = 1e9;    // [s] while the ego closes in, 1e9 otherwise
  double gap_behind = 1e9;   // [m]
  double rear_speed = 0;     // [m/s]
  double ttc_behind = 1e9;   // [s] while the follower closes in
};

struct TrafficView {
  int lane = 0;        // the lane the ego drives to (its target lane)
  double speed = 0;    // [m/s]
  std::array<LaneGaps, 3> lanes;  // lane - 1, lane, lane + 1
  const LaneGaps& left() const { return lanes[0]; }
  const LaneGaps& own() const { return lanes[1]; }
  const LaneGaps& right() const { return lanes[2]; }
};

TrafficView view_of(const EnvConfig& config, const EnvState& state);

}  // namespace sarad::sim
