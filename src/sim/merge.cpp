#include "sim/merge.h"

namespace sarad::sim {

MergeRoad merge_road() {
  constexpr double kPi = 3.14159265358979323846;
  constexpr double kBefore = 150, kConverging = 80, kMerge = 80, kAfter = 150;  // [m] ends
  constexpr double kWidth = 4;        // [m] StraightLane.DEFAULT_WIDTH
  constexpr double kAmplitude = 3.25;  // [m] of the converging sine
  constexpr LineType c = LineType::kContinuousLine, s = LineType::kStriped, n = LineType::kNone;
  auto lines = [](LineType left, LineType right, bool forbidden = false) {
    LaneProperties p;
    p.line_types = {left, right};
    p.forbidden = forbidden;
    return p;
  };
  MergeRoad out;
  RoadNetwork& net = out.network;
  // the highway: lane i of a -> b, b -> c, c -> d in turn (the order fixes the graph order)
  const LaneProperties highway[2] = {lines(c, s), lines(n, c)};
  const LaneProperties merging[2] = {lines(c, s), lines(n, s)};
  for (int i = 0; i < 2; ++i) {
    const double y = i * kWidth;
    net.add_lane("a", "b", Lane::straight({0, y}, {kBefore + kConverging, y}, highway[i]));
    net.add_lane("b", "c", Lane::straight({kBefore + kConverging, y}, {kBefore + kConverging + kMerge, y}, merging[i]));
    net.add_lane("c", "d", Lane::straight({kBefore + kConverging + kMerge, y},
                                          {kBefore + kConverging + kMerge + kAfter, y}, highway[i]));
  }
  // the ramp, each lane derived from the previous one's positions as upstream does
  const double y_ramp = 6.5 + 4 + 4;
  const Lane ljk = Lane::straight({0, y_ramp}, {kBefore, y_ramp}, lines(c, c, true));
  const Lane lkb = Lane::sine(ljk.position(kBefore, -kAmplitude), ljk.position(kBefore + kConverging, -kAmplitude),
                              kAmplitude, 2 * kPi / (2 * kConverging), kPi / 2, lines(c, c, true));
  const Vec2 merge_start = lkb.position(kConverging, 0);
  const Lane lbc = Lane::straight(merge_start, {merge_start.x + kMerge, merge_start.y}, lines(n, c, true));
  net.add_lane("j", "k", ljk);
  net.add_lane("k", "b", lkb);
  net.add_lane("b", "c", lbc);
  out.obstacle = lbc.position(kMerge, 0);
  return out;
}

}  // namespace sarad::sim
