// The road of highway-env's highway (spec/highway-env.md s.2): its geometry
// and the vehicles' size. Public: the renderer and the traffic view draw and
// measure with these numbers.
#pragma once

#include <algorithm>
#include <cmath>

namespace sarad::sim {

// A straight road of `lanes` parallel lanes, 4 m wide, 10 km long, 30 m/s limit.
struct Road {
  int lanes = 4;
  static constexpr double kLaneWidth = 4;        // [m]
  static constexpr double kLength = 10000;       // [m]
  static constexpr double kSpeedLimit = 30;      // [m/s]
  static constexpr double kVehicleLength = 5;    // [m]
  static constexpr double kVehicleWidth = 2;     // [m]

  static double lane_centre(int lane) { return lane * kLaneWidth; }
  // The lane with the smallest |y - centre|, ties to the lower id.
  int closest_lane(double y) const {
    int low = static_cast<int>(std::floor(y / kLaneWidth));
    low = std::clamp(low, 0, lanes - 1);
    const int high = std::min(low + 1, lanes - 1);
    return std::fabs(y - lane_centre(high)) < std::fabs(y - lane_centre(low)) ? high : low;
  }
  // |r| <= 2 + margin and -5 <= x < 10005.
  static bool on_lane(double x, double r, double margin) {
    return std::fabs(r) <= kLaneWidth / 2 + margin && -kVehicleLength <= x && x < kLength + kVehicleLength;
  }
  // |r| <= 8 and 0 <= x < 10005.
  static bool reachable(double x, double r) {
    return std::fabs(r) <= 2 * kLaneWidth && 0 <= x && x < kLength + kVehicleLength;
  }
};

}  // namespace sarad::sim
