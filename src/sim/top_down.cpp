#include "sim/top_down.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>

#include "base/error.h"
#include "sim/road.h"

namespace sarad::sim {

namespace {

using sim::Lane;
using sim::LineType;
using sim::Road;
using sim::Vec2;

struct Point {
  double x, y;  // [px]
};

// WorldSurface.pos2pix: int((p - origin) * scaling), truncated toward 0.
struct Pixel {
  int x, y;
};
Pixel pixel_of(const Camera& camera, Vec2 p) {
  return {static_cast<int>((p.x - camera.origin_x) * camera.scaling),
          static_cast<int>((p.y - camera.origin_y) * camera.scaling)};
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

// WorldSurface.pix: a length [m] in whole pixels, truncated.
int pix(double metres, double scaling) { return static_cast<int>(metres * scaling); }

// How highway-env places a sprite (VehicleGraphics / RoadObjectGraphics:
// blit_rotate): a square surface of `size` pixels whose centre lands on
// the object's pixel, turned by its heading, snapped to 0 within 2 degrees.
// Unturned, the surface's top-left corner is the pixel minus half the size,
// truncated (pygame's blit of a float position), so an odd size sits half a
// pixel up-left as pygame's does.
struct Sprite {
  Pixel centre;      // the object's pixel (WorldSurface.pos2pix)
  Point pivot;       // [px] where the surface's centre lands
  double half_size;  // [px] half the surface's side
  double cos_h, sin_h;

  // The rectangle [x, x + w) x [y, y + h) of the surface's pixels on the picture.
  std::array<Point, 4> rectangle(int x, int y, int w, int h) const {
    const auto corner = [&](double u, double v) {
      const double du = u - half_size, dv = v - half_size;
      return Point{pivot.x + du * cos_h - dv * sin_h, pivot.y + du * sin_h + dv * cos_h};
    };
    return {corner(x, y), corner(x + w, y), corner(x + w, y + h), corner(x, y + h)};
  }
  // pygame.draw.rect(surface, colour, rect, 0) on the surface.
  void fill(int x, int y, int w, int h, uint8_t colour, Image* image) const {
    fill_convex(rectangle(x, y, w, h), colour, image);
  }
};

Sprite sprite_of(const Camera& camera, const VehiclePose& v, int size) {
  const double heading = std::fabs(v.heading) > 2 * std::numbers::pi / 180 ? v.heading : 0;
  const Pixel centre = pixel_of(camera, {v.x, v.y});
  const double half = size / 2.0;
  const auto unturned = [half](int c) { return static_cast<int>(c - half) + half; };
  const Point pivot = heading == 0 ? Point{unturned(centre.x), unturned(centre.y)}
                                   : Point{static_cast<double>(centre.x), static_cast<double>(centre.y)};
  return {centre, pivot, half, std::cos(heading), std::sin(heading)};
}

// VehicleGraphics.display: within 50 px of the picture, a body of LENGTH x
// WIDTH in a surface LENGTH + 2 tyre lengths square; the two headlights
// lightened; a one-pixel dark outline; a plain Vehicle (no class colour:
// the default yellow) with its four tyres (drawn straight, whatever its steering).
// RoadObjectGraphics.display: a road object's filled LENGTH x WIDTH rectangle
// with its outline, across the middle of a LENGTH-square surface (2 x 2 m but
// parking's walls).
void draw_vehicle(const Camera& camera, const VehiclePose& v, Image* image) {
  const double s = camera.scaling;
  if (v.obstacle) {
    const int side = pix(v.length, s), y = pix(v.length / 2 - v.width / 2, s), h = pix(v.width, s);
    const Sprite sprite = sprite_of(camera, v, side);
    sprite.fill(0, y, side, h, kOutline, image);
    sprite.fill(1, y + 1, side - 2, h - 2, v.crashed ? kCrashed : v.landmark ? kOther : kObstacle, image);
    return;
  }
  constexpr double kTyreLength = 1, kTyreWidth = 0.3;  // [m]
  const double length = Road::kVehicleLength, width = Road::kVehicleWidth, span = length + 2 * kTyreLength;
  const Sprite sprite = sprite_of(camera, v, pix(span, s));
  const int margin = 50;  // WorldSurface.is_visible
  if (!(-margin < sprite.centre.x && sprite.centre.x < image->width + margin && -margin < sprite.centre.y &&
        sprite.centre.y < image->height + margin))
    return;
  const uint8_t body = v.crashed ? kCrashed : v.plain ? kLinear : v.ego ? kEgo : v.linear ? kLinear : kOther;
  const uint8_t light = static_cast<uint8_t>(body + 1);  // each body colour is followed by its lightened one
  const int x = pix(kTyreLength, s), y = pix(span / 2 - width / 2, s), w = pix(length, s), h = pix(width, s);
  sprite.fill(x, y, w, h, kOutline, image);
  sprite.fill(x + 1, y + 1, w - 2, h - 2, body, image);
  // the headlights, inside the outline drawn over them
  const int light_x = pix(kTyreLength + length - kHeadlightLength, s);
  const int light_w = std::min(pix(kHeadlightLength, s), x + w - 1 - light_x), light_h = pix(kHeadlightWidth, s);
  for (const double top : {span / 2 - 1.4 * width / 3, span / 2 + 0.6 * width / 5}) {
    const int light_y = pix(top, s);
    const int clipped_h = std::min(light_h, y + h - 1 - light_y);
    sprite.fill(light_x, std::max(light_y, y + 1), light_w, clipped_h - std::max(0, y + 1 - light_y), light, image);
  }
  if (!v.plain) return;
  const int tyre_l = pix(kTyreLength, s), tyre_w = pix(kTyreWidth, s);
  for (const int cx : {pix(kTyreLength, s), pix(span - kTyreLength, s)}) {
    for (const int cy : {pix(span / 2 - width / 2, s), pix(span / 2 + width / 2, s)}) {
      sprite.fill(cx - tyre_l / 2, cy - tyre_w / 2, tyre_l, tyre_w, kOutline, image);
    }
  }
}

// pygame.draw.line(surface, WHITE, a, b, thickness): Bresenham's line from a
// to b, both ends included, each point widened across the line's minor
// axis to `thickness` pixels (from -thickness / 2 + (1 - thickness % 2) to
// +thickness / 2); clipped to the picture.
void draw_line(Pixel a, Pixel b, int thickness, Image* image) {
  const bool widen_x = std::abs(a.x - b.x) <= std::abs(a.y - b.y);  // thickness along x for steep lines
  const int half = thickness / 2, first = thickness == 1 ? 0 : -half + (1 - thickness % 2), last = thickness == 1 ? 0 : half;
  const auto plot = [&](int x, int y) {
    for (int k = first; k <= last; ++k) {
      const int px = widen_x ? x + k : x, py = widen_x ? y : y + k;
      if (px >= 0 && px < image->width && py >= 0 && py < image->height)
        image->pixels[static_cast<size_t>(py) * image->width + px] = kMarking;
    }
  };
  const int dx = std::abs(b.x - a.x), sx = a.x < b.x ? 1 : -1;
  const int dy = std::abs(b.y - a.y), sy = a.y < b.y ? 1 : -1;
  int err = (dx > dy ? dx : -dy) / 2;
  int x = a.x, y = a.y;
  while (x != b.x || y != b.y) {
    plot(x, y);
    const int e2 = err;
    if (e2 > -dx) {
      err -= dy;
      x += sx;
    }
    if (e2 < dy) {
      err += dx;
      y += sy;
    }
  }
  plot(b.x, b.y);
}

// LaneGraphics.display of one side of a lane: `count` pieces from s0 every
// kStripeSpacing, a striped side in dashes of kStripeLength, a continuous
// curve in pieces of kStripeSpacing, a continuous line in one piece from s0
// to s0 + count kStripeSpacing + kStripeLength; each clipped to the lane,
// those then at most half a dash long left out.
void side_markings(sim::LaneId id, const Lane& lane, int side, double s0, int count, std::vector<Marking>* out) {
  const LineType type = lane.properties().line_types[side];
  if (type == LineType::kNone) return;
  const auto piece = [&](int k, double from, double to) {
    const double r = (side - 0.5) * lane.width_at(from);
    from = std::clamp(from, 0.0, lane.length());
    to = std::clamp(to, 0.0, lane.length());
    if (!(std::fabs(to - from) > 0.5 * kStripeLength)) return;
    out->push_back({id, side, k, lane.position(from, r), lane.position(to, r)});
  };
  if (type == LineType::kContinuousLine) {
    piece(-1, s0, s0 + count * kStripeSpacing + kStripeLength);
    return;
  }
  const double length = type == LineType::kStriped ? kStripeLength : kStripeSpacing;
  for (int k = 0; k < count; ++k) {
    const double start = s0 + k * kStripeSpacing;
    piece(static_cast<int>(std::lround(start / kStripeSpacing)), start, start + length);
  }
}

}  // namespace

Frame frame_of(const sim::EnvState& state) {
  Frame frame;
  frame.vehicles.reserve(state.vehicles.size());
  for (const sim::Vehicle& v : state.vehicles) {
    frame.vehicles.push_back({static_cast<float>(v.x), static_cast<float>(v.y), static_cast<float>(v.heading), v.is_ego,
                              v.crashed, v.is_obstacle, v.driver != sim::DriverClass::kIdm,
                              v.is_ego && !v.controlled, v.length, v.width, v.is_landmark});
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
  double origin_y = ego.y - view.centering_y * view_h;
  if (view.road_centred) {
    const Extent road_y = y_extent(road);
    if (road_y.bottom - road_y.top <= view_h) origin_y = (road_y.top + road_y.bottom - view_h) / 2;
  }
  return {ego.x - view.centering_x * view_w, origin_y, view.scaling};
}

void visible_markings(const sim::RoadNetwork& road, const Camera& camera, const ViewOptions& view,
                      std::vector<Marking>* out) {
  out->clear();
  const double view_w = view.width / camera.scaling, view_h = view.height / camera.scaling;  // [m]
  const Vec2 origin = {camera.origin_x, camera.origin_y};
  const Vec2 centre = {camera.origin_x + view_w / 2, camera.origin_y + view_h / 2};
  const double reach = std::hypot(view_w, view_h) / 2;  // [m] from the centre to a corner
  // LaneGraphics: stripes_count, and s0 from the lane's s of the picture's top-left corner
  const int count = static_cast<int>(2 * (view.width + view.height) / (kStripeSpacing * camera.scaling));
  for (sim::LaneId id = 0; id < road.lane_count(); ++id) {
    const Lane& lane = road.lane(id);
    // a lane farther than the view's reach draws nothing in it (its pieces are chords within the lane's width)
    if (road.distance_lower_bound(id, centre) > reach + lane.width_at(0)) continue;
    const double s_origin = static_cast<double>(static_cast<int64_t>(lane.local_coordinates(origin).s));
    const double s0 = (std::floor(s_origin / kStripeSpacing) - count / 2) * kStripeSpacing;
    for (int side = 0; side < 2; ++side) side_markings(id, lane, side, s0, count, out);
  }
}

void render_frame(const sim::RoadNetwork& road, const Frame& frame, const ViewOptions& view, Image* out) {
  out->resize(view.width, view.height);
  if (frame.vehicles.empty()) return;
  const Camera camera = camera_for(road, frame.ego(), view);
  thread_local std::vector<Marking> markings;  // reused storage
  visible_markings(road, camera, view, &markings);
  const int thickness = std::max(1, pix(kStripeWidth, camera.scaling));
  for (const Marking& m : markings) draw_line(pixel_of(camera, m.from), pixel_of(camera, m.to), thickness, out);
  // EnvViewer.display: the road objects (last in the frame), then the vehicles in road order
  for (const VehiclePose& v : frame.vehicles) {
    if (v.obstacle) draw_vehicle(camera, v, out);
  }
  for (const VehiclePose& v : frame.vehicles) {
    if (!v.obstacle) draw_vehicle(camera, v, out);
  }
}

}  // namespace sarad::sim
