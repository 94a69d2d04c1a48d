// Swept separating-axis collisions between vehicles (spec/highway-env.md s.8).
#pragma once

#include <array>
#include <utility>
#include <vector>

#include "sim/traffic.h"
#include "sim/vehicle.h"

namespace sarad::sim {

// utils.rect_corners of a vehicle's or road object's rectangle (its length x
// width) at its heading: rear-right, rear-left, front-left, front-right in the
// vehicle's frame (y to its right), rotated and moved as upstream does it.
[[gnu::always_inline]] inline std::array<Vec2, 4> rectangle_corners(const Vehicle& v) {
  const double hl = static_cast<double>(v.length) / 2;
  const double hw = static_cast<double>(v.width) / 2;
  const double c = v.cos_heading, s = v.sin_heading;
  const Vec2 local[4] = {{-hl, -hw}, {-hl, +hw}, {+hl, +hw}, {+hl, -hw}};
  std::array<Vec2, 4> out;
  for (int k = 0; k < 4; ++k) out[k] = {c * local[k].x + (-s) * local[k].y + v.x, s * local[k].x + c * local[k].y + v.y};
  return out;
}

// Road.step's pairwise pass, after every vehicle has stepped: for each pair
// i < j where either checks collisions, flags overlapping rectangles as
// crashed now and sets the half-translation impact of rectangles that will
// touch within dt (applied at their next step).
// REQUIRES: `order` sorted for the current positions (RoadOrder::locate).
// `pairs` is scratch reused between calls; it holds nothing that affects results.
void resolve_collisions(double dt, std::vector<Vehicle>* vehicles, RoadOrder* order,
                        std::vector<std::pair<int, int>>* pairs);

}  // namespace sarad::sim
