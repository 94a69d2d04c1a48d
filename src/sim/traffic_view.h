// The ego's surroundings as gaps, speeds and times to collision per lane:
// the one rule for how far another vehicle is and how soon it is reached.
// The rule expert, the shield's fallbacks, the safety features, the scene
// embedder and the scene text the LLM reads all take it from here.
// Highway only, one ego: it reads the straight road of lanes_count lanes and
// takes vehicles[0] as the ego (as highway's road order has it).
#pragma once

#include <array>

#include "sim/config.h"
#include "sim/vehicle.h"

namespace sarad::sim {

inline constexpr double kFar = 1e9;  // [m] or [s]: nobody there, or never reached

// How another vehicle stands to the ego along the road (the x axis).
struct Spacing {
  bool ahead = false;        // its centre is level with or ahead of the ego's (dx >= 0)
  double gap = kFar;         // [m] bumper to bumper (Road::kVehicleLength), 0 when they overlap
  double closing_speed = 0;  // [m/s] > 0 while the gap shrinks
  double ttc = kFar;         // [s] gap / closing_speed while it shrinks, kFar otherwise
  // Their lengths overlap (gap 0): on another lane it drives beside the ego,
  // where closing along the road cannot end in a collision but a lane change
  // into its lane collides now.
  bool beside() const { return gap == 0; }
};
Spacing spacing_of(const Vehicle& ego, const Vehicle& other);

// Whether another vehicle (not a road object) is within `margin` [m] bumper
// to bumper of the ego and less than 3 m across from it (in its lane band,
// or changing into it).
bool too_close(const EnvState& state, double margin);

// Whether `v` counts on `lane`: its current lane and, while it changes
// lanes, its target lane too.
bool occupies_lane(const Vehicle& v, int lane);

// Nearest vehicles ahead and behind the ego on one lane. A vehicle changing
// lanes counts on both its current and its target lane.
struct LaneGaps {
  bool exists = false;       // the lane is on the road
  double gap_ahead = kFar;    // [m] bumper to bumper, kFar when nobody is ahead
  double lead_speed = 0;     // [m/s]
  double ttc_ahead = kFar;    // [s] while the ego closes in, kFar otherwise
  double gap_behind = kFar;  // [m]
  double rear_speed = 0;     // [m/s]
  double ttc_behind = kFar;  // [s] while the follower closes in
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
