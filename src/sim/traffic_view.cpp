#include "sim/traffic_view.h"

#include <cmath>

#include "sim/road.h"

namespace sarad::sim {

Spacing spacing_of(const Vehicle& ego, const Vehicle& other) {
  Spacing s;
  const double dx = other.x - ego.x;
  s.ahead = dx >= 0;
  s.gap = std::max(std::fabs(dx) - Road::kVehicleLength, 0.0);
  s.closing_speed = s.ahead ? ego.speed - other.speed : other.speed - ego.speed;
  s.ttc = s.closing_speed > 0 ? s.gap / s.closing_speed : kFar;
  return s;
}

bool too_close(const EnvState& state, double margin) {
  constexpr double kLaneBand = 3;  // [m] across: the same lane, or half-way into it
  const Vehicle& ego = state.vehicles.front();
  for (size_t i = 1; i < state.vehicles.size(); ++i) {
    const Vehicle& v = state.vehicles[i];
    if (v.is_obstacle || std::fabs(v.y - ego.y) >= kLaneBand) continue;
    if (spacing_of(ego, v).gap < margin) return true;
  }
  return false;
}

bool occupies_lane(const Vehicle& v, int lane) { return v.lane == lane || v.target_lane == lane; }

TrafficView view_of(const EnvConfig& config, const EnvState& state) {
  const Vehicle& ego = state.vehicles.front();
  TrafficView view;
  view.lane = ego.target_lane;
  view.speed = ego.speed;
  for (int k = 0; k < 3; ++k) {
    const int lane = view.lane - 1 + k;
    LaneGaps& g = view.lanes[k];
    g.exists = lane >= 0 && lane < config.lanes_count;
    if (!g.exists) continue;
    for (size_t i = 1; i < state.vehicles.size(); ++i) {
      const Vehicle& v = state.vehicles[i];
      if (!occupies_lane(v, lane)) continue;
      const Spacing s = spacing_of(ego, v);
      if (s.ahead && s.gap < g.gap_ahead) {
        g.gap_ahead = s.gap;
        g.lead_speed = v.speed;
        g.ttc_ahead = s.ttc;
      } else if (!s.ahead && s.gap < g.gap_behind) {
        g.gap_behind = s.gap;
        g.rear_speed = v.speed;
        g.ttc_behind = s.ttc;
      }
    }
  }
  return view;
}

}  // namespace sarad::sim
