#include "render/frame.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "base/error.h"
#include "sim/road.h"

namespace sarad::render {

namespace {

using sim::Lane;
using sim::LineType;
using sim::Road;
using sim::Vec2;

struct Point {
  double x, y;  // [px]
};

Point to_pixels(const Camera& camera, Vec2 p) {
  return {(p.x - camera.origin_x) * camera.scaling, (p.y - camera.origin_y) * camera.scaling};
}

// The lowest and highest y [m] of any lane's sides: straight lanes from
// their ends, curved ones sampled every metre.
struct Extent {
  double top = 1e300, bottom = -1e300;
};
Extent y_extent(const sim::RoadNetwork& road) {
  Extent e;
  const auto add = [&e](Vec2 p) {
    e.top = std::min(e.top, p.y);
    e.bottom = std::max(e.bottom, p.y);
  };
  for (sim::LaneId id = 0; id < road.lane_count(); ++id) {
    const Lane& lane = road.lane(id);
    const double step = lane.shape() == Lane::Shape::kStraight ? lane.length() : 1;  // [m]
    for (double s = 0;; s = std::min(s + step, lane.length())) {
      const double half = lane.width_at(s) / 2;
      add(lane.position(s, -half));
      add(lane.position(s, half));
      if (s >= lane.length()) break;
    }
  }
  return e;
}

// Fills the pixels whose centres lie inside the convex polygon `p` (either
// orientation). One interval per row from the edges' crossings.
void fill_convex(const std::array<Point, 4>& p, uint8_t colour, Image* image) {
  double top = p[0].y, bottom = p[0].y;
  for (const Point& q : p) {
    top = std::min(top, q.y);
    bottom = std::max(bottom, q.y);
  }
  const int row_first = std::max(0, static_cast<int>(std::ceil(top - 0.5)));
  const int row_last = std::min(image->height - 1, static_cast<int>(std::floor(bottom - 0.5)));
  for (int row = row_first; row <= row_last; ++row) {
    const double yc = row + 0.5;
    double left = 1e300, right = -1e300;
    for (size_t i = 0; i < p.size(); ++i) {
      const Point& a = p[i];
      const Point& b = p[(i + 1) % p.size()];
      if ((a.y <= yc) == (b.y <= yc)) continue;  // the edge does not cross this row
      const double x = a.x + (yc - a.y) * (b.x - a.x) / (b.y - a.y);
      left = std::min(left, x);
      right = std::max(right, x);
    }
    const int col_first = std::max(0, static_cast<int>(std::ceil(left - 0.5)));
    const int col_last = std::min(image->width - 1, static_cast<int>(std::floor(right - 0.5)));
    if (col_first > col_last) continue;
    uint8_t* line = image->pixels.data() + static_cast<size_t>(row) * image->width;
    std::fill(line + col_first, line + col_last + 1, colour);
  }
}

// The rectangle [front_min, front_max] x [side_min, side_max] of a vehicle's
// own frame (metres forward and to its right of its centre), in pixels.
std::array<Point, 4> vehicle_rectangle(const Camera& camera, const VehiclePose& v, double front_min, double front_max,
                                       double side_min, double side_max) {
  const double c = std::cos(v.heading), s = std::sin(v.heading);
  const auto corner = [&](double f, double r) { return to_pixels(camera, {v.x + f * c - r * s, v.y + f * s + r * c}); };
  return {corner(front_min, side_min), corner(front_max, side_min), corner(front_max, side_max),
          corner(front_min, side_max)};
}

void draw_vehicle(const Camera& camera, const VehiclePose& v, Image* image) {
  const double border = 1 / camera.scaling;  // one pixel of outline, in metres
  if (v.obstacle) {  // RoadObjectGraphics: a filled rectangle with a dark outline, no lights
    const double half_l = v.length / 2, half_w = v.width / 2;
    fill_convex(vehicle_rectangle(camera, v, -half_l, half_l, -half_w, half_w), kOutline, image);
    fill_convex(vehicle_rectangle(camera, v, -half_l + border, half_l - border, -half_w + border, half_w - border),
                v.crashed ? kCrashed : kObstacle, image);
    return;
  }
  const uint8_t body = v.crashed ? kCrashed : (v.ego ? kEgo : (v.linear ? kLinear : kOther));
  const uint8_t light = static_cast<uint8_t>(body + 1);  // each body colour is followed by its lightened one
  const double half_l = Road::kVehicleLength / 2, half_w = Road::kVehicleWidth / 2;
  fill_convex(vehicle_rectangle(camera, v, -half_l, half_l, -half_w, half_w), kOutline, image);
  fill_convex(vehicle_rectangle(camera, v, -half_l + border, half_l - border, -half_w + border, half_w - border), body,
              image);
  const double light_back = half_l - border - kHeadlightLength, light_front = half_l - border;
  const double light_span = kHeadlightWidth * half_w;
  fill_convex(vehicle_rectangle(camera, v, light_back, light_front, -half_w + border, -half_w + border + light_span),
              light, image);
  fill_convex(vehicle_rectangle(camera, v, light_back, light_front, half_w - border - light_span, half_w - border),
              light, image);
}

// A line `thickness` pixels thick from a to b, the end excluded: along its
// major axis one run of pixels per column (or row) whose centre it passes,
// `thickness` pixels across, centred on the line.
void draw_line(Point a, Point b, int thickness, Image* image) {
  const double dx = b.x - a.x, dy = b.y - a.y;
  const bool x_major = std::fabs(dx) >= std::fabs(dy);
  if (!x_major) {  // the same with the axes swapped
    std::swap(a.x, a.y);
    std::swap(b.x, b.y);
  }
  const double along = b.x - a.x, across = b.y - a.y;
  if (along == 0) return;
  const int major_size = x_major ? image->width : image->height, minor_size = x_major ? image->height : image->width;
  const int first = std::max(0, static_cast<int>(std::lround(std::min(a.x, b.x))));
  const int last = std::min(major_size, static_cast<int>(std::lround(std::max(a.x, b.x))));
  const auto first_across = [thickness](double centre) {
    return static_cast<int>(std::floor(centre - thickness / 2.0 + 0.5));
  };
  if (across == 0 && x_major) {  // a horizontal line (the common case): one run per row
    const int row_first = first_across(a.y);
    for (int row = std::max(0, row_first); row < std::min(minor_size, row_first + thickness) && first < last; ++row) {
      uint8_t* line = image->pixels.data() + static_cast<size_t>(row) * image->width;
      std::fill(line + first, line + last, kMarking);
    }
    return;
  }
  const double slope = across / along;
  for (int major = first; major < last; ++major) {
    const int minor_first = first_across(a.y + (major + 0.5 - a.x) * slope);
    for (int minor = std::max(0, minor_first); minor < std::min(minor_size, minor_first + thickness); ++minor) {
      const int x = x_major ? major : minor, y = x_major ? minor : major;
      image->pixels[static_cast<size_t>(y) * image->width + x] = kMarking;
    }
  }
}

// The pieces of one side of a lane over [s_from, s_to] (LaneGraphics): a
// striped side in dashes of kStripeLength every kStripeSpacing, a continuous
// curve in pieces of kStripeSpacing, both from s = 0 and clipped to the lane,
// those clipped to at most half a dash left out; a continuous line in one
// piece from the lane's start to its end.
void side_markings(sim::LaneId id, const Lane& lane, int side, double s_from, double s_to, std::vector<Marking>* out) {
  const LineType type = lane.properties().line_types[side];
  if (type == LineType::kNone) return;
  const auto piece = [&](int k, double from, double to) {
    from = std::clamp(from, 0.0, lane.length());
    to = std::clamp(to, 0.0, lane.length());
    if (!(std::fabs(to - from) > 0.5 * kStripeLength)) return;
    out->push_back({id, side, k, lane.position(from, (side - 0.5) * lane.width_at(from)),
                    lane.position(to, (side - 0.5) * lane.width_at(from))});
  };
  if (type == LineType::kContinuousLine) {
    piece(-1, 0, lane.length());
    return;
  }
  const double length = type == LineType::kStriped ? kStripeLength : kStripeSpacing;
  s_to = std::min(s_to, lane.length());
  for (int k = static_cast<int>(std::floor(std::max(s_from, 0.0) / kStripeSpacing)); k * kStripeSpacing < s_to; ++k) {
    piece(k, k * kStripeSpacing, k * kStripeSpacing + length);
  }
}

}  // namespace

Frame frame_of(const sim::EnvState& state) {
  Frame frame;
  frame.vehicles.reserve(state.vehicles.size());
  for (const sim::Vehicle& v : state.vehicles) {
    frame.vehicles.push_back({static_cast<float>(v.x), static_cast<float>(v.y), static_cast<float>(v.heading), v.is_ego,
                              v.crashed, v.is_obstacle, v.driver != sim::DriverClass::kIdm, v.length, v.width});
  }
  return frame;
}

ViewOptions view_of(const sim::EnvConfig& config) {
  return {config.screen_width, config.screen_height, config.scaling, config.centering_position[0],
          config.centering_position[1]};
}

void validate(const ViewOptions& view) {
  if (view.width < 16 || view.width > 8192) throw InputError("--width: expected 16..8192 pixels, got " + std::to_string(view.width));
  if (view.height < 16 || view.height > 8192)
    throw InputError("--height: expected 16..8192 pixels, got " + std::to_string(view.height));
  if (!(view.scaling >= 0.5 && view.scaling <= 100))
    throw InputError("--scaling: expected 0.5..100 pixels per metre, got " + std::to_string(view.scaling));
  if (!(view.centering_x >= 0 && view.centering_x <= 1 && view.centering_y >= 0 && view.centering_y <= 1))
    throw InputError("centering_position: expected two fractions 0..1");
}

Camera camera_for(const sim::RoadNetwork& road, const VehiclePose& ego, const ViewOptions& view) {
  const double view_w = view.width / view.scaling, view_h = view.height / view.scaling;  // [m]
  const Extent road_y = y_extent(road);
  const double origin_y = road_y.bottom - road_y.top <= view_h ? (road_y.top + road_y.bottom - view_h) / 2
                                                               : ego.y - view.centering_y * view_h;
  return {ego.x - view.centering_x * view_w, origin_y, view.scaling};
}

void visible_markings(const sim::RoadNetwork& road, const Camera& camera, const ViewOptions& view,
                      std::vector<Marking>* out) {
  out->clear();
  const double view_w = view.width / camera.scaling, view_h = view.height / camera.scaling;  // [m]
  const Vec2 corners[4] = {{camera.origin_x, camera.origin_y},
                           {camera.origin_x + view_w, camera.origin_y},
                           {camera.origin_x, camera.origin_y + view_h},
                           {camera.origin_x + view_w, camera.origin_y + view_h}};
  const Vec2 centre = {camera.origin_x + view_w / 2, camera.origin_y + view_h / 2};
  const double reach = std::hypot(view_w, view_h) / 2;  // [m] from the centre to a corner
  for (sim::LaneId id = 0; id < road.lane_count(); ++id) {
    const Lane& lane = road.lane(id);
    if (road.distance_lower_bound(id, centre) > reach + lane.width_at(0)) continue;
    // The lane's s over the view: straight and sine lanes by projecting its
    // corners on the lane's line (sine offsets are across it), the whole of a circular one.
    double s_from = 0, s_to = lane.length();
    if (lane.shape() != Lane::Shape::kCircular) {
      s_from = 1e300;
      s_to = -1e300;
      for (const Vec2& c : corners) {
        const double s = lane.longitudinal(c);
        s_from = std::min(s_from, s);
        s_to = std::max(s_to, s);
      }
    }
    for (int side = 0; side < 2; ++side) side_markings(id, lane, side, s_from, s_to, out);
  }
}

void render_frame(const sim::RoadNetwork& road, const Frame& frame, const ViewOptions& view, Image* out) {
  out->resize(view.width, view.height);
  if (frame.vehicles.empty()) return;
  const Camera camera = camera_for(road, frame.ego(), view);
  thread_local std::vector<Marking> markings;  // reused storage
  visible_markings(road, camera, view, &markings);
  const int thickness = std::max(1, static_cast<int>(kStripeWidth * camera.scaling));
  for (const Marking& m : markings) draw_line(to_pixels(camera, m.from), to_pixels(camera, m.to), thickness, out);
  // The ego last, on top of anything it overlaps.
  for (size_t i = frame.vehicles.size(); i-- > 0;) draw_vehicle(camera, frame.vehicles[i], out);
}

}  // namespace sarad::render
