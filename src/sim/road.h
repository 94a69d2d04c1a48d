// The numbers of highway-env's highway (spec/highway-env.md s.2): its lanes'
// width and length, its speed limit and the vehicles' size. Public: the
// renderer and the traffic view draw and measure with them. The road itself
// is a RoadNetwork (sim/road_network.h): RoadNetwork::straight_road.
#pragma once

namespace sarad::sim {

struct Road {
  static constexpr double kLaneWidth = 4;        // [m]
  static constexpr double kLength = 10000;       // [m]
  static constexpr double kSpeedLimit = 30;      // [m/s]
  static constexpr double kVehicleLength = 5;    // [m]
  static constexpr double kVehicleWidth = 2;     // [m]
};

}  // namespace sarad::sim
