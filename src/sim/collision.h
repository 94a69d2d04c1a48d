// Swept separating-axis collisions between vehicles (spec/highway-env.md s.8).
#pragma once

#include <utility>
#include <vector>

#include "sim/traffic.h"
#include "sim/vehicle.h"

namespace sarad::sim {

// Road.step's pairwise pass, after every vehicle has stepped: for each pair
// i < j where either checks collisions, flags overlapping rectangles as
// crashed now and sets the half-translation impact of rectangles that will
// touch within dt (applied at their next step).
// REQUIRES: `order` sorted for the current positions (RoadOrder::locate).
// `pairs` is scratch reused between calls; it holds nothing that affects results.
void resolve_collisions(double dt, std::vector<Vehicle>* vehicles, RoadOrder* order,
                        std::vector<std::pair<int, int>>* pairs);

}  // namespace sarad::sim
