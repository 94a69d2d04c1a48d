#include "sim/observation.h"

#include <algorithm>
#include <cmath>

#include "sim/parking.h"
#include "sim/traffic.h"

namespace sarad::sim {

int ttc_time_bins(const EnvConfig& config) {
  return static_cast<int>(config.observation.horizon / (1.0 / config.policy_frequency));
}

void observe_time_to_collision(const EnvState& state, const EnvConfig& config, std::vector<double>* grid,
                               float* out) {
  const RoadNetwork& road = *state.road;
  const std::vector<Vehicle>& vehicles = state.vehicles;
  const Vehicle& ego = vehicles.front();
  const std::vector<double>& speeds = config.target_speeds;
  const int n_speeds = static_cast<int>(speeds.size());
  const int n_lanes = road.lanes_on_road(ego.lane);
  const int bins = ttc_time_bins(config);
  const double quantum = 1.0 / config.policy_frequency;  // [s] a time bin
  constexpr double kMargin = Road::kVehicleLength / 2 + Road::kVehicleLength / 2;  // [m]
  struct CollisionPoint {
    double offset, cost;
  };
  constexpr CollisionPoint kPoints[3] = {{0, 1}, {-kMargin, 0.5}, {kMargin, 0.5}};
  // compute_ttc_grid: [speed][lane][bin]
  grid->assign(static_cast<size_t>(n_speeds) * n_lanes * bins, 0.0);
  auto cell = [&](int k, int lane, int bin) -> double& {
    return (*grid)[(static_cast<size_t>(k) * n_lanes + lane) * bins + bin];
  };
  for (size_t j = 1; j < vehicles.size(); ++j) {
    const Vehicle& other = vehicles[j];
    if (other.is_obstacle) break;  // road objects come last, and are not road.vehicles
    // neither depends on the ego speed or the collision point
    if (!road.is_connected_road(ego.lane, other.lane, ego.route, 3)) continue;
    const bool own_lane = road.lanes_on_road(other.lane) == n_lanes;
    const int lane_id = road.index(other.lane).id;
    const double distance = lane_distance(road, ego, other);
    const double projected_speed = other.speed * (other.cos_heading * ego.cos_heading + other.sin_heading * ego.sin_heading);
    for (int k = 0; k < n_speeds; ++k) {
      const double ego_speed = speeds[k];
      if (ego_speed == other.speed) continue;
      for (const CollisionPoint& point : kPoints) {
        const double ttc = (distance + point.offset) / not_zero(ego_speed - projected_speed);
        if (ttc < 0) continue;
        const double t = ttc / quantum;
        // the bins on both sides of t (int() truncates: t >= 0)
        for (const double bin : {std::floor(t), std::ceil(t)}) {
          if (!(bin < bins)) continue;
          const int b = static_cast<int>(bin);
          for (int lane = own_lane ? lane_id : 0; lane < (own_lane ? lane_id + 1 : n_lanes); ++lane) {
            cell(k, lane, b) = std::max(cell(k, lane, b), point.cost);
          }
        }
      }
    }
  }
  // the window around the ego's speed index and lane
  const int ego_lane = road.index(ego.lane).id;
  for (int i = 0; i < kTtcSpeeds; ++i) {
    const int k = std::clamp(ego.speed_index - 1 + i, 0, n_speeds - 1);
    for (int l = 0; l < kTtcLanes; ++l) {
      const int lane = ego_lane - 1 + l;
      const bool on_road = lane >= 0 && lane < n_lanes;
      float* row = out + (static_cast<size_t>(i) * kTtcLanes + l) * bins;
      for (int b = 0; b < bins; ++b) row[b] = on_road ? static_cast<float>(cell(k, lane, b)) : 1.0f;
    }
  }
}

double goal_feature(const Vehicle& v, Feature f) {
  switch (f) {
    case Feature::kPresence: return 1;
    case Feature::kX: return v.x;
    case Feature::kY: return v.y;
    case Feature::kVx: return v.is_obstacle ? 0.0 : v.vx();
    case Feature::kVy: return v.is_obstacle ? 0.0 : v.vy();
    case Feature::kCosH: return v.cos_heading;
    case Feature::kSinH: return v.sin_heading;
    default: break;  // the config admits no other (RoadObject.to_dict has none)
  }
  return 0;
}

void observe_kinematics_goal(const EnvState& state, const ObservationConfig& oc, float* out) {
  const Vehicle& ego = state.vehicles.front();
  const Vehicle& goal = parking_goal(state.vehicles);
  const size_t n = oc.features.size();
  for (size_t col = 0; col < n; ++col) {
    const double achieved = goal_feature(ego, oc.features[col]) / oc.scales[col];
    out[col] = out[n + col] = static_cast<float>(achieved);
    out[2 * n + col] = static_cast<float>(goal_feature(goal, oc.features[col]) / oc.scales[col]);
  }
}

}  // namespace sarad::sim
