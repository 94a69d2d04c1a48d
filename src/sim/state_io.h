// Binary (de)serialisation of EnvState, for checkpoints.
#pragma once

#include <istream>
#include <ostream>
#include <string>

#include "sim/config.h"
#include "sim/traffic.h"
#include "sim/vehicle.h"

namespace sarad::sim {

void write_state(std::ostream& out, const EnvState& state);
// Where a vehicle can be: on the road or not, its speeds within `speeds` [m/s].
struct VehicleLimits {
  bool off_road = false;
  SpeedBounds speeds;  // Vehicle's [kMinSpeed, kMaxSpeed] by default
};
// The first field of `v` that no step on `road` could have produced, e.g.
// "speed 1e+308 m/s is outside highway-env's vehicle limits [-40, 40]"; ""
// when there is none. The one rule for a state given
// from outside (a scene file, a restored state): numbers are finite, speeds
// and target speeds within `limits`, lanes on the road, the position on it
// (on_lane of its closest lane) unless `limits.off_road`, sizes finite and
// > 0, a landmark a road object.
std::string vehicle_problem(const Vehicle& v, const RoadNetwork& road, const VehicleLimits& limits = {});
// Throws CorruptData on a malformed stream.
EnvState read_state(std::istream& in);
// Throws CorruptData naming the vehicle and the first field that no step of
// `config`'s env on `road` could have produced (vehicle_problem, a speed
// index out of range, the ego not first), so a restored state is safe to step.
void check_state(const EnvState& state, const EnvConfig& config, const RoadNetwork& road);

}  // namespace sarad::sim
