// Binary (de)serialisation of EnvState, for checkpoints.
#pragma once

#include <istream>
#include <ostream>

#include "sim/vehicle.h"

namespace sarad::sim {

void write_state(std::ostream& out, const EnvState& state);
// Throws CorruptData on a malformed stream.
EnvState read_state(std::istream& in);

}  // namespace sarad::sim
