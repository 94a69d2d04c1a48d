#include "render/frame.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "base/error.h"
#include "sim/road.h"

namespace sarad::render {

namespace {

using sim::Road;

struct Point {
  double x, y;  // [px]
};

// World metres to pixels for one frame.
struct Camera {
  double origin_x, origin_y, scaling;
  Point to_pixels(double x, double y) const { return {(x - origin_x) * scaling, (y - origin_y) * scaling}; }
};

Camera camera_for(int lanes, const VehiclePose& ego, const ViewOptions& view) {
  const double view_w = view.width / view.scaling, view_h = view.height / view.scaling;  // [m]
  const double road_top = -Road::kLaneWidth / 2, road_bottom = (lanes - 0.5) * Road::kLaneWidth;
  const double origin_y = road_bottom - road_top <= view_h ? (road_top + road_bottom - view_h) / 2 : ego.y - view_h / 2;
  return {ego.x - view.centering * view_w, origin_y, view.scaling};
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
  const auto corner = [&](double f, double r) { return camera.to_pixels(v.x + f * c - r * s, v.y + f * s + r * c); };
  return {corner(front_min, side_min), corner(front_max, side_min), corner(front_max, side_max),
          corner(front_min, side_max)};
}

void draw_vehicle(const Camera& camera, const VehiclePose& v, Image* image) {
  const uint8_t body = v.crashed ? kCrashed : (v.ego ? kEgo : kOther);
  const uint8_t light = static_cast<uint8_t>(body + 1);  // each body colour is followed by its lightened one
  const double half_l = Road::kVehicleLength / 2, half_w = Road::kVehicleWidth / 2;
  const double border = 1 / camera.scaling;  // one pixel of outline, in metres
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

// A horizontal marking at road offset y [m] over the road's x in [x_from, x_to).
void draw_marking(const Camera& camera, double y, double x_from, double x_to, Image* image) {
  const int thickness = std::max(1, static_cast<int>(kStripeWidth * camera.scaling));
  const int row_first = static_cast<int>(std::floor(camera.to_pixels(0, y).y - thickness / 2.0 + 0.5));
  const int col_first = std::max(0, static_cast<int>(std::lround(camera.to_pixels(std::max(x_from, 0.0), 0).x)));
  const int col_last =
      std::min(image->width, static_cast<int>(std::lround(camera.to_pixels(std::min(x_to, Road::kLength), 0).x)));
  for (int row = std::max(0, row_first); row < std::min(image->height, row_first + thickness); ++row) {
    uint8_t* line = image->pixels.data() + static_cast<size_t>(row) * image->width;
    if (col_first < col_last) std::fill(line + col_first, line + col_last, kMarking);
  }
}

void draw_road(int lanes, const Camera& camera, const ViewOptions& view, Image* image) {
  const double x_from = camera.origin_x, x_to = camera.origin_x + view.width / view.scaling;
  for (int boundary = 0; boundary <= lanes; ++boundary) {
    const double y = (boundary - 0.5) * Road::kLaneWidth;
    if (boundary == 0 || boundary == lanes) {  // continuous edge lines
      draw_marking(camera, y, x_from, x_to, image);
      continue;
    }
    for (double s = std::floor(x_from / kStripeSpacing) * kStripeSpacing; s < x_to; s += kStripeSpacing) {
      draw_marking(camera, y, s, s + kStripeLength, image);
    }
  }
}

}  // namespace

Frame frame_of(const sim::EnvState& state) {
  Frame frame;
  frame.vehicles.reserve(state.vehicles.size());
  for (const sim::Vehicle& v : state.vehicles) {
    frame.vehicles.push_back({static_cast<float>(v.x), static_cast<float>(v.y), static_cast<float>(v.heading), v.is_ego,
                              v.crashed});
  }
  return frame;
}

void validate(const ViewOptions& view) {
  if (view.width < 16 || view.width > 8192) throw InputError("--width: expected 16..8192 pixels, got " + std::to_string(view.width));
  if (view.height < 16 || view.height > 8192)
    throw InputError("--height: expected 16..8192 pixels, got " + std::to_string(view.height));
  if (!(view.scaling >= 0.5 && view.scaling <= 100))
    throw InputError("--scaling: expected 0.5..100 pixels per metre, got " + std::to_string(view.scaling));
  if (!(view.centering >= 0 && view.centering <= 1)) throw InputError("view centering: expected 0..1");
}

void render_frame(int lanes, const Frame& frame, const ViewOptions& view, Image* out) {
  out->resize(view.width, view.height);
  if (frame.vehicles.empty()) return;
  const Camera camera = camera_for(lanes, frame.vehicles.front(), view);
  draw_road(lanes, camera, view, out);
  // The ego last, on top of anything it overlaps.
  for (size_t i = frame.vehicles.size(); i-- > 0;) draw_vehicle(camera, frame.vehicles[i], out);
}

}  // namespace sarad::render
