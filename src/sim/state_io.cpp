#include "sim/state_io.h"

#include "base/binary_io.h"

namespace sarad::sim {
namespace {
constexpr uint32_t kStateVersion = 1;
}

void write_state(std::ostream& out, const EnvState& state) {
  write_pod(out, kStateVersion);
  write_pod<uint32_t>(out, sizeof(Vehicle));
  write_vector(out, state.vehicles);
  write_pod(out, state.time);
  write_pod(out, state.steps);
  write_pod(out, state.rng.state());
}

EnvState read_state(std::istream& in) {
  if (read_pod<uint32_t>(in) != kStateVersion) throw CorruptData("unknown env state version");
  if (read_pod<uint32_t>(in) != sizeof(Vehicle)) throw CorruptData("env state from another build");
  EnvState state;
  state.vehicles = read_vector<Vehicle>(in, 1 << 20);
  if (state.vehicles.empty()) throw CorruptData("env state without vehicles");
  state.time = read_pod<double>(in);
  state.steps = read_pod<int64_t>(in);
  state.rng.set_state(read_pod<Pcg64State>(in));
  return state;
}

}  // namespace sarad::sim
