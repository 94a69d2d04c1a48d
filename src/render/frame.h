// Top-down frames of the highway in highway-env's look, from the state alone.
//
// A Frame is what a picture needs of one simulation sub-step (vehicle poses
// and crash flags), so recorded episodes render as well as live ones. The
// view follows the ego along the road: it sits at `centering` of the width,
// as in highway-env's EnvViewer. Across the road the view stays centred on
// the road when the road fits (highway-env follows the ego there too), so a
// lane change shows as the ego moving.
#pragma once

#include <vector>

#include "render/image.h"
#include "sim/vehicle.h"

namespace sarad::render {

// highway-env's drawing constants [m] (road/graphics.py, graphics.py); the
// HTML viewer draws with the same ones.
constexpr double kStripeSpacing = 4.33, kStripeLength = 3, kStripeWidth = 0.3;  // dashed lane markings
constexpr double kHeadlightLength = 0.72;  // along the vehicle
constexpr double kHeadlightWidth = 0.6;    // fraction of half the vehicle's width

struct VehiclePose {
  float x = 0, y = 0;   // [m] centre
  float heading = 0;    // [rad]
  bool ego = false;
  bool crashed = false;
};

struct Frame {
  std::vector<VehiclePose> vehicles;  // ego first
};

Frame frame_of(const sim::EnvState& state);

// highway-env's screen defaults: 600 x 150 pixels, 5.5 pixels per metre, the
// ego at 30 % of the width.
struct ViewOptions {
  int width = 600, height = 150;  // [px]
  double scaling = 5.5;           // [px/m]
  double centering = 0.3;         // ego position as a fraction of the width
};

// Throws InputError naming the option when a size or the scaling is out of range.
void validate(const ViewOptions& view);

// Draws `frame` on the straight road of `lanes` lanes into `out` (resized to
// the view). Stateless: equal arguments draw equal images.
void render_frame(int lanes, const Frame& frame, const ViewOptions& view, Image* out);

}  // namespace sarad::render
