#include "sim/observation.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "sim/collision.h"
#include "sim/parking.h"
#include "sim/scenario.h"
#include "sim/traffic.h"

namespace sarad::sim {

int ttc_time_bins(const EnvConfig& config) {
  return static_cast<int>(config.observation.horizon / (1.0 / config.policy_frequency));
}

void observe_time_to_collision(const EnvState& state, int observer, const EnvConfig& config,
                               std::vector<double>* grid, float* out) {
  const RoadNetwork& road = *state.road;
  const std::vector<Vehicle>& vehicles = state.vehicles;
  const Vehicle& ego = vehicles[observer];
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
  for (size_t j = 0; j < vehicles.size(); ++j) {
    const Vehicle& other = vehicles[j];
    if (other.is_obstacle) break;  // road objects come last, and are not road.vehicles
    if (static_cast<int>(j) == observer) continue;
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

void observe_kinematics_goal(const EnvState& state, const ObservationConfig& oc, double* out) {
  const Vehicle& ego = state.vehicles.front();
  const Vehicle& goal = parking_goal(state.vehicles);
  const size_t n = oc.features.size();
  for (size_t col = 0; col < n; ++col) {
    out[col] = out[n + col] = vehicle_feature(oc.features[col], ego, ego, false, *state.road) / oc.scales[col];
    out[2 * n + col] = vehicle_feature(oc.features[col], goal, ego, false, *state.road) / oc.scales[col];
  }
}

GridShape occupancy_grid_shape(const ObservationConfig& oc) {
  auto cells = [&](int axis) {
    return static_cast<int>(std::floor((oc.grid_size[axis][1] - oc.grid_size[axis][0]) / oc.grid_step[axis]));
  };
  return {static_cast<int>(oc.features.size()), cells(0), cells(1)};
}

namespace {

// OccupancyGridObservation.normalize's range of `f`: features_range's entry,
// or by default vx and vy over +-2 MAX_SPEED. Null when not normalised.
const FeatureScale* grid_scale(const ObservationConfig& oc, Feature f) {
  static const FeatureScale kDefault[] = {{Feature::kVx, -2 * kMaxSpeed, 2 * kMaxSpeed},
                                          {Feature::kVy, -2 * kMaxSpeed, 2 * kMaxSpeed}};
  if (oc.features_range.empty()) {
    for (const FeatureScale& s : kDefault) {
      if (s.feature == f) return &s;
    }
    return nullptr;
  }
  for (const FeatureScale& s : oc.features_range) {
    if (s.feature == f) return &s;
  }
  return nullptr;
}

// pos_to_index of a position relative to the ego: its cell, or {-1, -1} off the grid.
struct Cell {
  int i = -1, j = -1;
};
Cell grid_cell(const ObservationConfig& oc, const GridShape& shape, const Vehicle& ego, double x, double y) {
  if (oc.align_to_vehicle_axes) {  // [[c, s], [-s, c]] @ (x, y)
    const double c = ego.cos_heading, s = ego.sin_heading;
    const double ax = c * x + s * y, ay = -s * x + c * y;
    x = ax;
    y = ay;
  }
  const double i = std::floor((x - oc.grid_size[0][0]) / oc.grid_step[0]);
  const double j = std::floor((y - oc.grid_size[1][0]) / oc.grid_step[1]);
  if (!(0 <= i && i < shape.x_cells && 0 <= j && j < shape.y_cells)) return {};
  return {static_cast<int>(i), static_cast<int>(j)};
}

}  // namespace

void observe_occupancy_grid(const EnvState& state, int observer, const ObservationConfig& oc,
                            std::vector<double>* grid, float* out) {
  const RoadNetwork& road = *state.road;
  const std::vector<Vehicle>& vehicles = state.vehicles;
  const Vehicle& ego = vehicles[observer];
  const GridShape shape = occupancy_grid_shape(oc);
  const size_t layer_size = static_cast<size_t>(shape.x_cells) * shape.y_cells;
  grid->assign(layer_size * shape.layers, std::numeric_limits<double>::quiet_NaN());
  auto at = [&](int layer, Cell c) -> double& {
    return (*grid)[layer * layer_size + static_cast<size_t>(c.i) * shape.y_cells + c.j];
  };
  auto normalised = [&](Feature f, double value) {
    const FeatureScale* scale = grid_scale(oc, f);
    return scale ? lmap(value, scale->low, scale->high, -1, 1) : value;
  };
  // the vehicles' cells, from their positions normalised and back when features_range has x or y
  const FeatureScale* x_scale = grid_scale(oc, Feature::kX);
  const FeatureScale* y_scale = grid_scale(oc, Feature::kY);
  thread_local std::vector<Cell> cells;
  cells.clear();
  for (const Vehicle& v : vehicles) {
    if (v.is_obstacle) break;  // road objects come last, and are not road.vehicles
    double x = v.x - ego.x, y = v.y - ego.y;
    if (x_scale) x = lmap(lmap(x, x_scale->low, x_scale->high, -1, 1), -1, 1, x_scale->low, x_scale->high);
    if (y_scale) y = lmap(lmap(y, y_scale->low, y_scale->high, -1, 1), -1, 1, y_scale->low, y_scale->high);
    cells.push_back(grid_cell(oc, shape, ego, x, y));
  }
  for (int layer = 0; layer < shape.layers; ++layer) {
    const Feature f = oc.features[layer];
    if (f == Feature::kOnRoad) {  // fill_road_layer_by_lanes
      constexpr double kPerception = 100;  // [m] lane_perception_distance
      const double spacing = std::min(oc.grid_step[0], oc.grid_step[1]);
      // No point farther than `reach` [m] from the ego falls in a cell, whatever the grid's axes (a
      // rounding allowance included): lanes and waypoints known to lie beyond it are skipped, which
      // leaves the layer as it is.
      const double reach_x = std::max(std::fabs(oc.grid_size[0][0]), std::fabs(oc.grid_size[0][1]));
      const double reach_y = std::max(std::fabs(oc.grid_size[1][0]), std::fabs(oc.grid_size[1][1]));
      const double reach = std::sqrt(reach_x * reach_x + reach_y * reach_y) * (1 + 1e-9) + 1e-6;
      for (LaneId id = 0; id < road.lane_count(); ++id) {
        if (road.distance_lower_bound(id, ego.position()) > reach) continue;
        const Lane& lane = road.lane(id);
        const double origin = lane.local_coordinates(ego.position()).s;
        // np.arange(start, stop, spacing): start, start + spacing, then start + k ((start + spacing) - start)
        const double start = origin - kPerception, stop = origin + kPerception;
        const double count = std::ceil((stop - start) / spacing);
        const double delta = (start + spacing) - start;
        // a bound of |position(s) - position(s')| / |s - s'| (1: s is the arc length; a sine lane's
        // offset adds amplitude x pulsation), times a bound of the waypoints' spacing in s
        const double slope = lane.shape() == Lane::Shape::kSine
                                 ? std::sqrt(1 + std::pow(lane.amplitude() * lane.pulsation(), 2))
                                 : 1.0;
        const double stride = slope * std::max(delta, spacing) * (1 + 1e-9);
        for (int k = 0; k < count; ++k) {
          const double s = std::clamp(k == 0 ? start : k == 1 ? start + spacing : start + k * delta, 0.0, lane.length());
          const Vec2 p = lane.position(s, 0);
          const double dx = p.x - ego.x, dy = p.y - ego.y;
          const Cell c = grid_cell(oc, shape, ego, dx, dy);
          if (c.i >= 0) at(layer, c) = 1;
          // the next waypoints within (distance - reach) / stride of this one lie beyond reach too
          const double beyond = std::sqrt(dx * dx + dy * dy) - reach;
          if (beyond > stride) k += static_cast<int>(std::min(std::floor(beyond / stride) - 1, count));
        }
      }
      continue;
    }
    // the vehicles from the last: the first in a cell is the one left there
    for (int k = static_cast<int>(cells.size()) - 1; k >= 0; --k) {
      if (cells[k].i < 0) continue;
      at(layer, cells[k]) = normalised(f, vehicle_feature(f, vehicles[k], ego, true, road));
    }
  }
  for (size_t k = 0; k < grid->size(); ++k) {
    double value = (*grid)[k];
    if (oc.clip || oc.as_image) value = std::clamp(value, -1.0, 1.0);  // NaN stays NaN
    if (oc.as_image) value = std::isnan(value) ? 0 : std::trunc((value + 1) / 2 * 255);
    out[k] = std::isnan(value) ? 0.0f : static_cast<float>(value);
  }
}

namespace {

// utils.distance_to_rect: the distance from r along the segment r -> q to
// the rectangle abcd, or infinity when the segment misses it (IEEE
// arithmetic throughout: a ray parallel to a side divides by 0 as upstream).
double distance_to_rectangle(Vec2 r, Vec2 q, const std::array<Vec2, 4>& rect) {
  const Vec2 a = rect[0], b = rect[1], d = rect[3];
  auto dot = [](double x0, double y0, Vec2 w) { return x0 * w.x + y0 * w.y; };
  auto unit = [](double x, double y) {
    const double norm = std::sqrt(x * x + y * y);
    return Vec2{x / norm, y / norm};
  };
  const Vec2 u = unit(b.x - a.x, b.y - a.y), v = unit(d.x - a.x, d.y - a.y);
  const double rq_x = q.x - r.x, rq_y = q.y - r.y;
  const double rqu = dot(rq_x, rq_y, u), rqv = dot(rq_x, rq_y, v);
  double i1[2] = {dot(a.x - r.x, a.y - r.y, u) / rqu, dot(b.x - r.x, b.y - r.y, u) / rqu};
  double i2[2] = {dot(a.x - r.x, a.y - r.y, v) / rqv, dot(d.x - r.x, d.y - r.y, v) / rqv};
  if (!(rqu >= 0)) std::swap(i1[0], i1[1]);
  if (!(rqv >= 0)) std::swap(i2[0], i2[1]);
  // utils.interval_distance
  auto interval_distance = [](double min_a, double max_a, double min_b, double max_b) {
    return min_a < min_b ? min_b - max_a : min_a - max_b;
  };
  if (interval_distance(i1[0], i1[1], i2[0], i2[1]) <= 0 && interval_distance(0, 1, i1[0], i1[1]) <= 0 &&
      interval_distance(0, 1, i2[0], i2[1]) <= 0) {
    const double nearest = i2[0] > i1[0] ? i2[0] : i1[0];  // Python's max(i1[0], i2[0])
    return nearest * std::sqrt(rq_x * rq_x + rq_y * rq_y);
  }
  return std::numeric_limits<double>::infinity();
}

}  // namespace

void observe_lidar(const EnvState& state, int observer, const ObservationConfig& oc, float* out) {
  const std::vector<Vehicle>& vehicles = state.vehicles;
  const Vehicle& ego = vehicles[observer];
  const int cells = oc.cells;
  const double range = oc.maximum_range;
  const double angle = 2 * M_PI / cells;  // [rad] a ray's sector
  const Vec2 origin = ego.position();
  const double ego_vx = ego.vx(), ego_vy = ego.vy();
  // the grid is float32 upstream: every distance is kept, and compared, rounded to float
  for (int k = 0; k < cells; ++k) {
    out[2 * k] = static_cast<float>(range);
    out[2 * k + 1] = static_cast<float>(range);
  }
  auto angle_of = [&](double x, double y) { return std::atan2(y - origin.y, x - origin.x) + angle / 2; };
  auto index_of = [&](double a) {
    const int k = static_cast<int>(std::floor(a / angle)) % cells;  // Python's modulo
    return k < 0 ? k + cells : k;
  };
  auto hit = [&](int k, double distance, const Vehicle& v) {
    if (!(distance <= out[2 * k])) return;
    const double cos_k = std::cos(k * angle), sin_k = std::sin(k * angle);
    const double speed = (v.vx() - ego_vx) * cos_k + (v.vy() - ego_vy) * sin_k;
    out[2 * k] = static_cast<float>(distance);
    out[2 * k + 1] = static_cast<float>(speed);
  };
  for (size_t j = 0; j < vehicles.size(); ++j) {  // road.vehicles + road.objects but the observer
    if (static_cast<int>(j) == observer) continue;
    const Vehicle& v = vehicles[j];
    const double dx = v.x - origin.x, dy = v.y - origin.y;
    const double center_distance = std::sqrt(dx * dx + dy * dy);
    if (center_distance > range) continue;
    const double half_width = static_cast<double>(v.width) / 2;  // obstacle.WIDTH / 2
    hit(index_of(angle_of(v.x, v.y)), center_distance - half_width, v);
    // the sector the corners span
    const std::array<Vec2, 4> corners = rectangle_corners(v);
    double min_angle = angle_of(corners[0].x, corners[0].y), max_angle = min_angle;
    for (int c = 1; c < 4; ++c) {  // Python's min() and max(): the first of equals
      const double a = angle_of(corners[c].x, corners[c].y);
      if (a < min_angle) min_angle = a;
      if (a > max_angle) max_angle = a;
    }
    if (min_angle < -M_PI / 2 && M_PI / 2 < max_angle) {  // the corners wrap around +-pi
      const double wrapped = min_angle + 2 * M_PI;
      min_angle = max_angle;
      max_angle = wrapped;
    }
    const int start = index_of(min_angle), end = index_of(max_angle);
    // start < end: start .. end; otherwise start .. cells - 1, then 0 .. end (every ray when equal)
    const int count = start < end ? end - start + 1 : cells - start + end + 1;
    for (int n = 0; n < count; ++n) {
      const int k = (start + n) % cells;
      const Vec2 q = {origin.x + range * std::cos(k * angle), origin.y + range * std::sin(k * angle)};
      hit(k, distance_to_rectangle(origin, q, corners), v);
    }
  }
  if (oc.normalize) {  // float32 / float32(maximum_range), as numpy's in-place division
    const float divisor = static_cast<float>(range);
    for (int k = 0; k < 2 * cells; ++k) out[k] = out[k] / divisor;
  }
}

int attribute_draws(const ObservationConfig& observation) {
  int draws = 0;
  for (Attribute a : observation.attributes) draws += a == Attribute::kReferenceState ? 0 : kAttributeRows;
  return draws;
}

void observe_attributes(const EnvConfig& config, EnvState* state) {
  const Vehicle& ego = state->ego();
  const BicycleState& b = state->bicycle;
  double* out = state->attribute_observation.data();
  state->attribute_observation.fill(0);
  // value + uniform(-noise, noise), 4 draws
  auto noisy = [&](const double (&values)[kAttributeRows], double noise) {
    for (int i = 0; i < kAttributeRows; ++i) *out++ = values[i] + state->rng.uniform(-noise, noise);
  };
  for (Attribute a : config.observation.attributes) {
    switch (a) {
      case Attribute::kState:
        noisy({ego.y, ego.heading, b.lateral_speed, b.yaw_rate}, config.state_noise);
        break;
      case Attribute::kDerivative: {
        const BicycleDerivative d = bicycle_derivative(ego.heading, ego.speed, b, ego.steering, ego.acceleration);
        noisy({d.y, d.heading, d.lateral_speed, d.yaw_rate}, config.derivative_noise);
        break;
      }
      case Attribute::kReferenceState: {
        const Lane& lane = state->road->lane(state->reference_lane);
        const LaneCoordinates c = lane.local_coordinates(ego.position());
        *out++ = ego.y - c.r;
        *out++ = lane.heading_at(c.s);
        *out++ = 0;
        *out++ = 0;
        break;
      }
    }
  }
}

}  // namespace sarad::sim

namespace sarad::sim {

ViewOptions grayscale_view(const EnvConfig& config) {
  const ObservationConfig& oc = config.observation;
  ViewOptions view = view_of(config);
  view.width = oc.image_width;
  view.height = oc.image_height;
  if (oc.image_scaling) view.scaling = *oc.image_scaling;
  if (oc.image_centering) {
    view.centering_x = (*oc.image_centering)[0];
    view.centering_y = (*oc.image_centering)[1];
  }
  view.road_centred = false;
  return view;
}

void observe_grayscale(const EnvConfig& config, EnvState* state, Image* picture) {
  const ObservationConfig& oc = config.observation;
  const size_t frame = static_cast<size_t>(oc.image_width) * oc.image_height;
  std::vector<uint8_t>& stack = state->frames;
  if (stack.size() != frame * oc.stack_size) {
    stack.assign(frame * oc.stack_size, 0);
  } else {  // np.roll(obs, -1, axis=0)
    std::copy(stack.begin() + static_cast<std::ptrdiff_t>(frame), stack.end(), stack.begin());
  }
  // each palette colour's grey: np.dot(rgb, weights).clip(0, 255).astype(uint8)
  std::array<uint8_t, kPaletteSize> grey{};
  const std::array<double, 3>& w = *oc.weights;
  for (int i = 0; i < kPaletteSize; ++i) {
    const Rgb& c = palette()[i];
    grey[i] = static_cast<uint8_t>(std::clamp(c.r * w[0] + c.g * w[1] + c.b * w[2], 0.0, 255.0));
  }
  render_frame(*state->road, frame_of(*state), grayscale_view(config), picture);
  uint8_t* newest = stack.data() + frame * (oc.stack_size - 1);
  // the picture is row-major (y, x); the observation x-major (x, y)
  for (int y = 0; y < oc.image_height; ++y) {
    const uint8_t* row = picture->pixels.data() + static_cast<size_t>(y) * oc.image_width;
    for (int x = 0; x < oc.image_width; ++x) newest[static_cast<size_t>(x) * oc.image_height + y] = grey[row[x]];
  }
}

}  // namespace sarad::sim
