#include "sim/two_way.h"

#include "sim/traffic.h"

namespace sarad::sim {

RoadNetwork two_way_road() {
  constexpr double kLength = 800;  // [m]
  constexpr double kWidth = 4;     // [m] StraightLane.DEFAULT_WIDTH
  auto lines = [](LineType left, LineType right) {
    LaneProperties p;
    p.line_types = {left, right};
    return p;
  };
  constexpr LineType c = LineType::kContinuousLine, s = LineType::kStriped, n = LineType::kNone;
  RoadNetwork net;
  net.add_lane("a", "b", Lane::straight({0, 0}, {kLength, 0}, lines(c, s)));
  net.add_lane("a", "b", Lane::straight({0, kWidth}, {kLength, kWidth}, lines(n, c)));
  net.add_lane("b", "a", Lane::straight({kLength, 0}, {0, 0}, lines(n, n)));
  return net;
}

std::vector<Vehicle> two_way_scene(const RoadNetwork& road, const std::vector<double>& target_speeds,
                                   NumpyGenerator* rng) {
  const Lane& ahead = road.lane(road.lane_id("a", "b", 1));
  const LaneId oncoming_id = road.lane_id("b", "a", 0);
  const Lane& oncoming = road.lane(oncoming_id);
  std::vector<Vehicle> vehicles;
  Vehicle ego = make_vehicle(road, ahead.position(30.0, 0.0), 0, 30.0);
  make_ego(target_speeds, &ego);
  vehicles.push_back(ego);
  // an IDM vehicle s0 + 10 z along `lane`, heading as at s0, at v0 + dv z' [m, m/s]
  auto add = [&](const Lane& lane, double s0, double v0, double dv) {
    const Vec2 position = lane.position(s0 + 10.0 * rng->normal(), 0.0);
    const double speed = v0 + dv * rng->normal();
    Vehicle v = make_vehicle(road, position, lane.heading_at(s0), speed);
    v.timer = initial_timer(position);
    v.enable_lane_change = false;
    vehicles.push_back(v);
  };
  for (int i = 0; i < 3; ++i) add(ahead, 70.0 + 40.0 * i, 24.0, 2.0);
  for (int i = 0; i < 2; ++i) {
    add(oncoming, 200.0 + 100.0 * i, 20.0, 5.0);
    vehicles.back().target_lane = oncoming_id;
  }
  return vehicles;
}

}  // namespace sarad::sim
