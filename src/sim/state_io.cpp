#include "sim/state_io.h"

#include <cmath>
#include <string>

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

void check_state(const EnvState& state, const EnvConfig& config) {
  if (!std::isfinite(state.time) || state.time < 0) throw CorruptData("env state: time is not a finite time");
  if (state.steps < 0) throw CorruptData("env state: negative step count");
  const int speeds = static_cast<int>(config.target_speeds.size());
  for (size_t k = 0; k < state.vehicles.size(); ++k) {
    const Vehicle& v = state.vehicles[k];
    const std::string name = "env state: vehicle " + std::to_string(k) + " ";
    for (double x : {v.x, v.y, v.heading, v.speed, v.cos_heading, v.sin_heading, v.steering, v.acceleration,
                     v.target_speed, v.impact_x, v.impact_y, v.delta, v.timer}) {
      if (!std::isfinite(x)) throw CorruptData(name + "has a non-finite number");
    }
    if (v.lane < 0 || v.lane >= config.lanes_count || v.target_lane < 0 || v.target_lane >= config.lanes_count)
      throw CorruptData(name + "is on a lane this road does not have");
    if (v.is_ego != (k == 0)) throw CorruptData(name + (k == 0 ? "is not the ego" : "claims to be the ego"));
    if (k == 0 && (v.speed_index < 0 || v.speed_index >= speeds))
      throw CorruptData(name + "has a target speed index out of range");
  }
}

}  // namespace sarad::sim
