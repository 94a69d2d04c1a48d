// Swept separating-axis collisions between vehicles (spec/highway-env.md s.8).
#pragma once

#include <vector>

#include "sim/vehicle.h"

namespace sarad::sim {

// Road.step's pairwise pass, after every vehicle has stepped: for each pair
// i < j where either checks collisions, flags overlapping rectangles as
// crashed now and sets the half-translation impact of rectangles that will
// touch within dt (applied at their next step).
void resolve_collisions(double dt, std::vector<Vehicle>* vehicles);

}  // namespace sarad::sim
