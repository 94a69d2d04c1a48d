#include "sim/regulation.h"

#include <cmath>

#include "sim/road.h"

namespace sarad::sim {
namespace {

constexpr int kRegulationFrequency = 2;  // [Hz] RegulatedRoad.REGULATION_FREQUENCY
constexpr double kHorizon = 3, kTimeStep = 0.25;  // [s] is_conflict_possible's
constexpr int kPredictions = 11;                  // np.arange(0.25, 3, 0.25)
constexpr double kRectLength = 1.5 * Road::kVehicleLength, kRectWidth = 0.9 * Road::kVehicleWidth;  // [m]

// utils.point_in_rotated_rectangle: p in the rectangle of `center`,
// `length` x `width`, `angle`, with highway-env's rotation by +angle.
bool point_in_rotated_rectangle(Vec2 p, Vec2 center, double length, double width, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  const double dx = p.x - center.x, dy = p.y - center.y;
  const double ux = c * dx + -s * dy, uy = s * dx + c * dy;
  return -length / 2 <= ux && ux <= length / 2 && -width / 2 <= uy && uy <= width / 2;
}

// utils.has_corner_inside: one of rectangle 1's corners, centre or edge
// midpoints (rect_corners' order) inside rectangle 2.
bool has_corner_inside(const Pose& r1, const Pose& r2) {
  const double hl = kRectLength / 2, hw = kRectWidth / 2;
  const Vec2 local[9] = {{-hl, -hw}, {-hl, hw}, {hl, hw}, {hl, -hw}, {0, 0}, {-hl, 0}, {hl, 0}, {0, -hw}, {0, hw}};
  const double c = std::cos(r1.heading), s = std::sin(r1.heading);
  for (const Vec2& q : local) {
    const Vec2 p = {c * q.x + -s * q.y + r1.position.x, s * q.x + c * q.y + r1.position.y};
    if (point_in_rotated_rectangle(p, r2.position, kRectLength, kRectWidth, r2.heading)) return true;
  }
  return false;
}

// RegulatedRoad.respect_priorities: whether v1 (else v2) yields.
bool first_yields(const RoadNetwork& road, const Vehicle& v1, const Vehicle& v2) {
  const int p1 = road.lane(v1.lane).properties().priority, p2 = road.lane(v2.lane).properties().priority;
  if (p1 != p2) return p1 < p2;
  // the vehicle behind: front_distance_to = (cos h, sin h) . (other - self)
  const double d12 = v1.cos_heading * (v2.x - v1.x) + v1.sin_heading * (v2.y - v1.y);
  const double d21 = v2.cos_heading * (v1.x - v2.x) + v2.sin_heading * (v1.y - v2.y);
  return d12 > d21;
}

}  // namespace

bool regulation_due(int64_t road_step, int simulation_frequency) {
  const double dt = 1.0 / simulation_frequency;
  const auto period = static_cast<int64_t>(1 / dt / kRegulationFrequency);
  return road_step % period == 0;
}

Pose predict_constant_speed(const RoadNetwork& road, const Vehicle& v, double t) {
  // position_heading_along_route(route or [lane], s0 + v t, 0, lane)
  const LaneIndex current = road.index(v.lane);
  auto head = [&](const LaneIndex& step) {
    LaneIndex index = step;
    if (index.id == LaneIndex::kAnyLane) index.id = current.id;  // the current id fits its own road: always taken
    return road.lane_id(index);
  };
  const LaneIndex* step = v.route.empty() ? &current : v.route.data();
  const LaneIndex* const last = v.route.empty() ? &current : v.route.data() + v.route.size() - 1;
  double s = v.coordinates.s + v.speed * t;
  LaneId lane = head(*step);
  while (step != last && s > road.lane(lane).length()) {
    s -= road.lane(lane).length();
    lane = head(*++step);
  }
  const Lane& l = road.lane(lane);
  return {l.position(s, 0), l.heading_at(s)};
}

bool conflict_possible(const std::vector<Pose>& a, const std::vector<Pose>& b) {
  for (size_t k = 0; k < a.size() && k < b.size(); ++k) {
    const double dx = b[k].position.x - a[k].position.x, dy = b[k].position.y - a[k].position.y;
    if (std::sqrt(dx * dx + dy * dy) > Road::kVehicleLength) continue;  // the spherical pre-check
    if (has_corner_inside(a[k], b[k]) || has_corner_inside(b[k], a[k])) return true;
  }
  return false;
}

void enforce_road_rules(const RoadNetwork& road, std::vector<Vehicle>* vehicles) {
  for (Vehicle& v : *vehicles) {
    if (!v.is_yielding) continue;
    v.target_speed = road.lane(v.lane).speed_limit();  // YIELD_DURATION 0: released at once
    v.is_yielding = false;
  }
  // each vehicle's predictions, once (is_conflict_possible recomputes them per pair: the same values)
  thread_local std::vector<std::vector<Pose>> predictions;
  size_t n = 0;  // road.vehicles: road objects come last
  while (n < vehicles->size() && !(*vehicles)[n].is_obstacle) ++n;
  predictions.resize(n);
  for (size_t k = 0; k < n; ++k) {
    predictions[k].clear();
    for (int i = 1; i <= kPredictions; ++i) predictions[k].push_back(predict_constant_speed(road, (*vehicles)[k], i * kTimeStep));
  }
  static_assert(kPredictions * kTimeStep < kHorizon && (kPredictions + 1) * kTimeStep >= kHorizon);
  for (size_t i = 0; i + 1 < n; ++i) {
    for (size_t j = i + 1; j < n; ++j) {
      if (!conflict_possible(predictions[i], predictions[j])) continue;
      Vehicle& yielding = (*vehicles)[first_yields(road, (*vehicles)[i], (*vehicles)[j]) ? i : j];
      if (yielding.is_ego) continue;  // an MDPVehicle never yields
      yielding.target_speed = 0;
      yielding.is_yielding = true;
    }
  }
}

}  // namespace sarad::sim
