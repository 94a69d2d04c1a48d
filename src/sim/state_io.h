// Binary (de)serialisation of EnvState, for checkpoints.
#pragma once

#include <istream>
#include <ostream>

#include "sim/config.h"
#include "sim/vehicle.h"

namespace sarad::sim {

void write_state(std::ostream& out, const EnvState& state);
// Throws CorruptData on a malformed stream.
EnvState read_state(std::istream& in);
// Throws CorruptData naming the first field that no step of `config`'s env
// could have produced (a lane off the road, a speed index out of range, a
// non-finite number, the ego not first), so a restored state is safe to step.
void check_state(const EnvState& state, const EnvConfig& config);

}  // namespace sarad::sim
