#include "sim/regulation.h"

#include <algorithm>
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

// The bounding box of some poses' positions [m].
struct Box {
  double min_x, max_x, min_y, max_y;
};
Box bounding_box(const std::vector<Pose>& poses) {
  Box box{poses[0].position.x, poses[0].position.x, poses[0].position.y, poses[0].position.y};
  for (const Pose& p : poses) {
    box.min_x = std::min(box.min_x, p.position.x), box.max_x = std::max(box.max_x, p.position.x);
    box.min_y = std::min(box.min_y, p.position.y), box.max_y = std::max(box.max_y, p.position.y);
  }
  return box;
}

// Boxes more than a vehicle length apart along x or y: every pair of their
// positions differs by more than that along it (rounded differences are
// monotone), so conflict_possible's pre-check rejects every time.
bool apart(const Box& a, const Box& b) {
  constexpr double kApart = Road::kVehicleLength + 1e-6;  // [m]
  return b.min_x - a.max_x > kApart || a.min_x - b.max_x > kApart || b.min_y - a.max_y > kApart ||
         a.min_y - b.max_y > kApart;
}

}  // namespace

bool regulation_due(int64_t road_step, int simulation_frequency) {
  const double dt = 1.0 / simulation_frequency;
  const auto period = static_cast<int64_t>(1 / dt / kRegulationFrequency);
  return road_step % period == 0;
}

namespace {

// The lanes position_heading_along_route walks for a vehicle: its route's
// (its lane without one), a step naming only its road taken with the
// vehicle's lane id (the current id fits its own road: always taken); each
// looked up once, when first reached.
class RouteLanes {
 public:
  RouteLanes(const RoadNetwork& road, const Vehicle& v, std::vector<LaneId>* cache)
      : road_(road), v_(v), current_id_(road.index(v.lane).id), lanes_(*cache) {
    lanes_.clear();
  }
  size_t count() const { return v_.route.empty() ? 1 : v_.route.size(); }
  LaneId operator[](size_t k) {
    while (lanes_.size() <= k) {
      if (v_.route.empty()) {
        lanes_.push_back(v_.lane);
        continue;
      }
      LaneIndex step = v_.route[lanes_.size()];
      if (step.id == LaneIndex::kAnyLane) step.id = current_id_;
      lanes_.push_back(road_.lane_id(step));
    }
    return lanes_[k];
  }

 private:
  const RoadNetwork& road_;
  const Vehicle& v_;
  const int current_id_;
  std::vector<LaneId>& lanes_;
};

// position_heading_along_route(lanes, s, 0): s [m] along the first lane,
// carried over to the next ones past each one's length, the last extended.
Pose along_route(const RoadNetwork& road, RouteLanes& lanes, double s) {
  size_t k = 0;
  while (k + 1 < lanes.count() && s > road.lane(lanes[k]).length()) s -= road.lane(lanes[k++]).length();
  const Lane& l = road.lane(lanes[k]);
  return {l.position(s, 0), l.heading_at(s)};
}

}  // namespace

Pose predict_constant_speed(const RoadNetwork& road, const Vehicle& v, double t) {
  std::vector<LaneId> cache;
  RouteLanes lanes(road, v, &cache);
  return along_route(road, lanes, v.coordinates.s + v.speed * t);
}

void predict_plain_vehicle(const Vehicle& v, const PlainEgoMotion& motion, std::vector<Pose>* out) {
  Vehicle copy = v;
  copy.acceleration = 0;  // the steering held: v's, as its last command left it
  BicycleState bicycle = motion.bicycle ? *motion.bicycle : BicycleState{};
  out->clear();
  for (int i = 1; i <= kPredictions; ++i) {
    if (motion.bicycle) {
      bicycle_step(kTimeStep, motion.speeds, &copy, &bicycle);
    } else {
      vehicle_step(kTimeStep, motion.speeds, &copy);
    }
    out->push_back({copy.position(), copy.heading});
  }
}

bool conflict_possible(const std::vector<Pose>& a, const std::vector<Pose>& b) {
  for (size_t k = 0; k < a.size() && k < b.size(); ++k) {
    const double dx = b[k].position.x - a[k].position.x, dy = b[k].position.y - a[k].position.y;
    // the spherical pre-check; a squared distance above 26 has a root above 5 whatever its rounding
    const double squared = dx * dx + dy * dy;
    static_assert(Road::kVehicleLength * Road::kVehicleLength < 26);
    if (squared > 26 || std::sqrt(squared) > Road::kVehicleLength) continue;
    if (has_corner_inside(a[k], b[k]) || has_corner_inside(b[k], a[k])) return true;
  }
  return false;
}

void enforce_road_rules(const RoadNetwork& road, const PlainEgoMotion& plain_ego, std::vector<Vehicle>* vehicles) {
  for (Vehicle& v : *vehicles) {
    if (!v.is_yielding) continue;
    v.target_speed = road.lane(v.lane).speed_limit();  // YIELD_DURATION 0: released at once
    v.is_yielding = false;
  }
  // each vehicle's predictions, once (is_conflict_possible recomputes them per pair: the same values)
  thread_local std::vector<std::vector<Pose>> predictions;
  thread_local std::vector<Box> boxes;  // [k]: the bounding box of predictions[k]'s positions
  size_t n = 0;  // road.vehicles: road objects come last
  while (n < vehicles->size() && !(*vehicles)[n].is_obstacle) ++n;
  predictions.resize(n);
  boxes.resize(n);
  thread_local std::vector<LaneId> lanes;
  for (size_t k = 0; k < n; ++k) {
    const Vehicle& v = (*vehicles)[k];
    if (v.controlled) {
      RouteLanes route(road, v, &lanes);
      predictions[k].clear();
      for (int i = 1; i <= kPredictions; ++i) predictions[k].push_back(along_route(road, route, v.coordinates.s + v.speed * (i * kTimeStep)));
    } else {
      predict_plain_vehicle(v, plain_ego, &predictions[k]);
    }
    boxes[k] = bounding_box(predictions[k]);
  }
  static_assert(kPredictions * kTimeStep < kHorizon && (kPredictions + 1) * kTimeStep >= kHorizon);
  for (size_t i = 0; i + 1 < n; ++i) {
    for (size_t j = i + 1; j < n; ++j) {
      if (apart(boxes[i], boxes[j]) || !conflict_possible(predictions[i], predictions[j])) continue;
      Vehicle& yielding = (*vehicles)[first_yields(road, (*vehicles)[i], (*vehicles)[j]) ? i : j];
      if (yielding.is_ego) continue;  // an MDPVehicle never yields
      yielding.target_speed = 0;
      yielding.is_yielding = true;
    }
  }
}

}  // namespace sarad::sim
