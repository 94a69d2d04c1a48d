#include "sim/collision.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "sim/traffic.h"

namespace sarad::sim {
namespace {

constexpr double kDiagonal = 5.385164807134504;  // [m] a vehicle's sqrt(LENGTH^2 + WIDTH^2)

// RoadObject.diagonal [m]: sqrt(LENGTH^2 + WIDTH^2) (a vehicle's is the constant).
inline double diagonal(const Vehicle& v) {
  const double length = v.length, width = v.width;
  return v.is_obstacle ? std::sqrt(length * length + width * width) : kDiagonal;
}

struct Point {
  double x, y;
};

// Corners in upstream order, then the first corner again (5 points).
struct Polygon {
  Point p[5];
};

[[gnu::always_inline]] inline Polygon polygon_of(const Vehicle& v) {
  const std::array<Vec2, 4> corners = rectangle_corners(v);
  Polygon poly;
  for (int k = 0; k < 4; ++k) poly.p[k] = {corners[k].x, corners[k].y};
  poly.p[4] = poly.p[0];
  return poly;
}

void project(const Polygon& poly, Point axis, double* lo, double* hi) {
  *lo = *hi = poly.p[0].x * axis.x + poly.p[0].y * axis.y;
  for (int k = 1; k < 5; ++k) {
    const double q = poly.p[k].x * axis.x + poly.p[k].y * axis.y;
    if (q < *lo) *lo = q;
    if (q > *hi) *hi = q;
  }
}

double interval_distance(double min_a, double max_a, double min_b, double max_b) {
  return min_a < min_b ? min_b - max_a : min_a - max_b;
}

Point centre(const Polygon& poly) {
  const double x = ((poly.p[0].x + poly.p[1].x) + poly.p[2].x) + poly.p[3].x;
  const double y = ((poly.p[0].y + poly.p[1].y) + poly.p[2].y) + poly.p[3].y;
  return {x / 4, y / 4};
}

struct Contact {
  bool intersecting = true;
  bool will_intersect = true;
  Point translation{0, 0};
};

// utils.are_polygons_intersecting
Contact polygons_intersecting(const Polygon& a, const Polygon& b, Point displacement_a, Point displacement_b) {
  Contact out;
  double min_distance = std::numeric_limits<double>::infinity();
  Point axis_of_min{0, 0};
  for (const Polygon* poly : {&a, &b}) {
    for (int k = 0; k < 4; ++k) {
      const Point p1 = poly->p[k], p2 = poly->p[k + 1];
      Point normal{-p2.y + p1.y, p2.x - p1.x};
      const double norm = std::sqrt(normal.x * normal.x + normal.y * normal.y);
      normal = {normal.x / norm, normal.y / norm};
      double min_a, max_a, min_b, max_b;
      project(a, normal, &min_a, &max_a);
      project(b, normal, &min_b, &max_b);
      if (interval_distance(min_a, max_a, min_b, max_b) > 0) out.intersecting = false;
      const double velocity_projection =
          normal.x * (displacement_a.x - displacement_b.x) + normal.y * (displacement_a.y - displacement_b.y);
      if (velocity_projection < 0) {
        min_a += velocity_projection;
      } else {
        max_a += velocity_projection;
      }
      const double distance = interval_distance(min_a, max_a, min_b, max_b);
      if (distance > 0) out.will_intersect = false;
      if (!out.intersecting && !out.will_intersect) break;
      if (std::fabs(distance) < min_distance) {
        min_distance = std::fabs(distance);
        const Point ca = centre(a), cb = centre(b);
        const double along = (ca.x - cb.x) * normal.x + (ca.y - cb.y) * normal.y;
        axis_of_min = along > 0 ? normal : Point{-normal.x, -normal.y};
      }
    }
  }
  if (out.will_intersect) out.translation = {min_distance * axis_of_min.x, min_distance * axis_of_min.y};
  return out;
}

// RoadObject.handle_collisions(other, dt)'s pre-check for vehicle a (never
// an object) against b (a vehicle or a solid road object): false when they
// are too far apart to touch within dt. Inline: most pairs the sweep finds
// end here.
[[gnu::always_inline]] inline bool may_collide(double dt, const Vehicle& a, const Vehicle& b) {
  const double dx = b.x - a.x, dy = b.y - a.y;
  const double reach = b.is_obstacle ? (kDiagonal + diagonal(b)) / 2 : kDiagonal;
  if (std::sqrt(dx * dx + dy * dy) > reach + a.speed * dt) return false;
  if (b.is_obstacle) {
    // An object (parking's 70 m walls, which every point of the lot is
    // within reach of): its own axes are among the SAT's, and a vehicle's
    // corners lie within half its diagonal of its centre. So a clear of b's
    // rectangle by that, its motion within dt (forwards or in reverse) and a
    // rounding allowance along either of b's axes separates both rectangles
    // and the sweep: nothing is reported. Exact shortcut.
    const double along = dx * b.cos_heading + dy * b.sin_heading;
    const double across = dy * b.cos_heading - dx * b.sin_heading;
    const double a_reach = kDiagonal / 2 + std::fabs(a.speed) * dt + 1e-6;
    if (std::fabs(along) > b.length / 2 + a_reach || std::fabs(across) > b.width / 2 + a_reach) return false;
  }
  // Both aligned with the road (heading exactly 0, so no lateral motion) and
  // more than their half widths apart sideways: the SAT's y axis separates
  // the rectangles and their sweeps, so it reports nothing. Exact shortcut.
  return !(a.heading == 0 && b.heading == 0 && std::fabs(dy) > (a.width + b.width) / 2 + 1e-6);
}

// The rest of handle_collisions, for a pair may_collide let through.
[[gnu::noinline]] void handle_collision(double dt, Vehicle* a, Vehicle* b) {
  const Contact c = polygons_intersecting(polygon_of(*a), polygon_of(*b), {a->vx() * dt, a->vy() * dt},
                                          {b->vx() * dt, b->vy() * dt});
  if (c.will_intersect && b->is_obstacle) {  // the vehicle takes the whole translation
    a->has_impact = true;
    a->impact_x = c.translation.x;
    a->impact_y = c.translation.y;
  } else if (c.will_intersect) {
    a->has_impact = b->has_impact = true;
    a->impact_x = c.translation.x / 2;
    a->impact_y = c.translation.y / 2;
    b->impact_x = -c.translation.x / 2;
    b->impact_y = -c.translation.y / 2;
  }
  if (c.intersecting) a->crashed = b->crashed = true;
}

}  // namespace

void resolve_collisions(double dt, std::vector<Vehicle>* vehicles, RoadOrder* road_order,
                        std::vector<std::pair<int, int>>* pairs) {
  // Find the pairs close enough along x for the pre-check, then handle them
  // in upstream's (i, j) order: with the objects last, vehicle i meets the
  // later vehicles, then the objects, as Road.step; two objects never meet,
  // and a landmark meets nothing (not solid, it only marks itself hit).
  const int n = static_cast<int>(vehicles->size());
  Vehicle* v = vehicles->data();
  double max_speed = 0, max_diagonal = kDiagonal;
  int checking = 0;
  for (int k = 0; k < n; ++k) {
    max_speed = std::max(max_speed, v[k].speed);
    checking += v[k].check_collisions;
    if (v[k].is_obstacle) max_diagonal = std::max(max_diagonal, diagonal(v[k]));
  }
  const double reach = max_diagonal + max_speed * dt + 1;  // >= any pair's pre-check radius
  pairs->clear();
  if (2 * checking < n) {
    // few vehicles check (highway-fast-v0: the ego only): pair each with all
    for (int c = 0; c < n; ++c) {
      if (!v[c].check_collisions) continue;
      for (int j = 0; j < n; ++j) {
        if (j == c || (v[j].check_collisions && j < c) || std::fabs(v[j].x - v[c].x) > reach) continue;
        if ((v[j].is_obstacle && v[c].is_obstacle) || v[j].is_landmark) continue;
        pairs->emplace_back(std::min(c, j), std::max(c, j));
      }
    }
  } else {
    // sweep over the vehicles sorted by x (x_i + reach rounds, but no more
    // than the 1 m of reach to spare)
    const int* order = road_order->order().data();
    for (int k = 0; k + 1 < n; ++k) {
      const int i = order[k];
      const double limit = v[i].x + reach;
      if (!(v[order[k + 1]].x <= limit)) continue;  // most vehicles: the next is out of reach
      for (int m = k + 1; m < n && v[order[m]].x <= limit; ++m) {
        const int j = order[m];
        if (!v[i].check_collisions && !v[j].check_collisions) continue;
        if ((v[i].is_obstacle && v[j].is_obstacle) || v[i].is_landmark || v[j].is_landmark) continue;
        pairs->emplace_back(std::min(i, j), std::max(i, j));
      }
    }
  }
  std::sort(pairs->begin(), pairs->end());
  for (const auto& [i, j] : *pairs) {
    if (may_collide(dt, v[i], v[j])) handle_collision(dt, &v[i], &v[j]);
  }
}

}  // namespace sarad::sim
