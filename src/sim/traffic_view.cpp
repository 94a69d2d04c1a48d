#include "sim/traffic_view.h"

#include <cmath>

namespace sarad::sim {

TrafficView view_of(const EnvConfig& config, const EnvState& state) {
  const Vehicle& ego = state.vehicles.front();
  constexpr double kLength = 5;  // [m] vehicle length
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
      if (v.lane != lane && v.target_lane != lane) continue;
      const double dx = v.x - ego.x;
      if (dx >= 0) {
        const double gap = std::max(dx - kLength, 0.0);
        if (gap < g.gap_ahead) {
          g.gap_ahead = gap;
          g.lead_speed = v.speed;
          g.ttc_ahead = ego.speed > v.speed ? gap / (ego.speed - v.speed) : 1e9;
        }
      } else {
        const double gap = std::max(-dx - kLength, 0.0);
        if (gap < g.gap_behind) {
          g.gap_behind = gap;
          g.rear_speed = v.speed;
          g.ttc_behind = v.speed > ego.speed ? gap / (v.speed - ego.speed) : 1e9;
        }
      }
    }
  }
  return view;
}

}  // namespace sarad::sim
