// Top-down frames of any road network in highway-env's look, from the state
// alone (road/graphics.py, vehicle/graphics.py, envs/common/graphics.py).
//
// A Frame is what a picture needs of one simulation sub-step (vehicle and
// road-object poses, crash flags), so recorded episodes render as well as
// live ones; the road is the sim::RoadNetwork they drive on, its lanes drawn
// from their own geometry (sim::Lane::position). The view follows the ego at
// `centering` of the picture, as highway-env's EnvViewer does, except (in
// episode pictures, ViewOptions::road_centred) across y when the whole road
// fits in the picture's height: then the road stays centred, so a lane
// change shows as the ego moving. The one drawing of a state: episode
// pictures (render/), env.render() and GrayscaleObservation
// (sim/observation.h) all come from render_frame.
#pragma once

#include <vector>

#include "sim/collision.h"
#include "sim/config.h"
#include "sim/image.h"
#include "sim/vehicle.h"

namespace sarad::sim {

// highway-env's drawing constants [m] (road/graphics.py, graphics.py); the
// HTML viewer draws with the same ones.
constexpr double kStripeSpacing = 4.33, kStripeLength = 3, kStripeWidth = 0.3;  // dashed lane markings
constexpr double kHeadlightLength = 0.72;  // along the vehicle
constexpr double kHeadlightWidth = 0.6;    // [m] across (the viewer: 0.6 of the 2 m width's half)

struct VehiclePose {
  float x = 0, y = 0;   // [m] centre
  float heading = 0;    // [rad]
  bool ego = false;
  bool crashed = false;
  bool obstacle = false;  // a static road object: a yellow rectangle (2 x 2 m but parking's walls), red once hit
  bool linear = false;    // a LinearVehicle (or subclass): yellow, not blue (graphics.py get_color)
  bool plain = false;     // a plain Vehicle (ContinuousAction's ego): highway-env's default yellow, with tyres
  float length = kObstacleSize, width = kObstacleSize;  // [m] a road object's rectangle (vehicles: 5 x 2 m)
  bool landmark = false;  // a road object that is parking's goal: highway-env's Landmark, blue (never the
                         // green of a hit one: sarad keeps no hit flag)
};

struct Frame {
  std::vector<VehiclePose> vehicles;  // road order (the ego first but in intersection), road objects last
  // The first ego (the camera's), vehicles[0] when none is marked.
  const VehiclePose& ego() const {
    for (const VehiclePose& v : vehicles) {
      if (v.ego) return v;
    }
    return vehicles.front();
  }
};

Frame frame_of(const sim::EnvState& state);

// The picture: highway-env's screen_width, screen_height, scaling and
// centering_position (defaults: highway-v0's).
struct ViewOptions {
  int width = 600, height = 150;  // [px]
  double scaling = 5.5;           // [px/m]
  double centering_x = 0.3;       // ego position as a fraction of the width
  double centering_y = 0.5;       // ... and of the height (when the road does not fit in it, if road_centred)
  // Across y, the road stays centred when it fits in the height (episode
  // pictures); false: the ego always at centering_y, as in highway-env's
  // EnvViewer (GrayscaleObservation's view).
  bool road_centred = true;
};

// The env's own view (its config's screen and centering keys).
ViewOptions view_of(const sim::EnvConfig& config);

// Throws InputError naming the option when a size or the scaling is out of range.
void validate(const ViewOptions& view);

// World metres to pixels for one frame: (origin_x, origin_y) [m] is the top-left corner.
struct Camera {
  double origin_x = 0, origin_y = 0, scaling = 1;
};
Camera camera_for(const sim::RoadNetwork& road, const VehiclePose& ego, const ViewOptions& view);

// A straight piece of lane marking, as highway-env draws them
// (LaneGraphics): dash `piece` of side `side` (0 left, 1 right) of lane
// `lane`, from `from` to `to` [m]; piece -1 for a whole continuous line.
struct Marking {
  sim::LaneId lane;
  int side, piece;
  sim::Vec2 from, to;
};
// The markings of `road` that may show in `camera`'s view (replacing `out`).
void visible_markings(const sim::RoadNetwork& road, const Camera& camera, const ViewOptions& view,
                      std::vector<Marking>* out);

// Draws `frame` on `road` into `out` (resized to the view). Stateless: equal
// arguments draw equal images.
void render_frame(const sim::RoadNetwork& road, const Frame& frame, const ViewOptions& view, Image* out);

}  // namespace sarad::sim
