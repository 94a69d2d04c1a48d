#include "sim/u_turn.h"

namespace sarad::sim {

RoadNetwork u_turn_road() {
  constexpr double kPi = 3.14159265358979323846;
  constexpr double kLength = 128;  // [m] of the straight roads
  constexpr double kWidth = 4;     // [m] StraightLane.DEFAULT_WIDTH
  constexpr double kRadius = 20;   // [m] of the inner arc
  auto lines = [](LineType left, LineType right) {
    LaneProperties p;
    p.line_types = {left, right};
    return p;
  };
  constexpr LineType n = LineType::kNone, c = LineType::kContinuous, s = LineType::kStriped,
                     cl = LineType::kContinuousLine;
  auto deg2rad = [&](double degrees) { return degrees * (kPi / 180.0); };  // numpy's deg2rad
  RoadNetwork net;
  // added in upstream's order: c -> d, b -> c, a -> b (the graph order c, b, a)
  net.add_lane("c", "d", Lane::straight({kLength, kWidth}, {0, kWidth}, lines(cl, s)));
  net.add_lane("c", "d", Lane::straight({kLength, 0}, {0, 0}, lines(n, cl)));
  const Vec2 centre = {kLength, kWidth + kRadius};
  const LaneProperties arc[2] = {lines(c, s), lines(n, c)};
  for (int lane = 0; lane < 2; ++lane) {
    net.add_lane("b", "c",
                 Lane::circular(centre, kRadius + lane * kWidth, deg2rad(90), deg2rad(-90), false, arc[lane]));
  }
  const double offset = 2 * kRadius;
  const double y0 = (2 * kWidth + offset) - kWidth, y1 = 2 * kWidth + offset;
  net.add_lane("a", "b", Lane::straight({0, y0}, {kLength, y0}, lines(cl, s)));
  net.add_lane("a", "b", Lane::straight({0, y1}, {kLength, y1}, lines(n, cl)));
  return net;
}

}  // namespace sarad::sim
