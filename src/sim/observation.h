// Observation types other than Kinematics (HighwayEnv::observe holds that
// one): highway-env's TimeToCollisionObservation
// (envs/common/observation.py, envs/common/finite_mdp.py: compute_ttc_grid;
// docs/spec/road-network.md s.12), OccupancyGridObservation (s.17),
// LidarObservation (s.18) and GrayscaleObservation (s.19), on any road,
// parking's KinematicsGoalObservation and lane-keeping's AttributesObservation
// (docs/spec/lane-keeping.md s.4); and the vehicle features (Vehicle.to_dict)
// they share with Kinematics.
#pragma once

#include <limits>
#include <vector>

#include "sim/config.h"
#include "sim/image.h"
#include "sim/top_down.h"
#include "sim/vehicle.h"

namespace sarad::sim {

// The grid's time bins: int(horizon / (1 / policy_frequency)).
int ttc_time_bins(const EnvConfig& config);

// The observation's shape: 3 ego speeds (its speed index - 1, itself, + 1,
// the edge speed repeated beyond the ends) x 3 lanes (its lane id - 1,
// itself, + 1 on its road; 1 beyond the road) x ttc_time_bins(config).
inline constexpr int kTtcSpeeds = 3, kTtcLanes = 3;

// TimeToCollisionObservation.observe for vehicle `observer` (an ego, the
// observer_vehicle; state.ego_index() but with MultiAgentObservation): for
// each of those speeds and lanes, the cost in {0, 0.5, 1} of meeting a
// vehicle in each time bin of 1 / policy_frequency s: 1 for its centre,
// 0.5 for its ends (+-5 m), at constant speeds along the ego's lane, for
// the vehicles on its road or a road connected to it within 3 roads (on a
// road with another lane count: every lane). Road objects are not counted.
// Writes kTtcSpeeds x kTtcLanes x ttc_time_bins floats, row-major, to `out`.
// `grid` is scratch storage.
void observe_time_to_collision(const EnvState& state, int observer, const EnvConfig& config,
                               std::vector<double>* grid, float* out);

// Vehicle.to_dict(ego)[f] of `v` (a road object's x .. sin_h alike), before any
// normalisation: x, y, vx, vy relative to the ego when `relative`; heading
// unwrapped; long_off, lat_off (v.coordinates) and ang_off on v's lane.
// REQUIRES: f != Feature::kOnRoad.
inline double vehicle_feature(Feature f, const Vehicle& v, const Vehicle& ego, bool relative, const RoadNetwork& road) {
  switch (f) {
    case Feature::kPresence: return 1;
    case Feature::kX: return relative ? v.x - ego.x : v.x;
    case Feature::kY: return relative ? v.y - ego.y : v.y;
    case Feature::kVx: return relative ? v.vx() - ego.vx() : v.vx();
    case Feature::kVy: return relative ? v.vy() - ego.vy() : v.vy();
    case Feature::kHeading: return v.heading;
    case Feature::kCosH: return v.cos_heading;
    case Feature::kSinH: return v.sin_heading;
    case Feature::kLongOff: return v.coordinates.s;
    case Feature::kLatOff: return v.coordinates.r;
    case Feature::kAngOff: return road.lane(v.lane).local_angle(v.heading, v.coordinates.s);
    case Feature::kOnRoad: break;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

// Whether the observation holds uint8 values (0..255, as floats here):
// OccupancyGrid's as_image, GrayscaleObservation; highway-env's space then has dtype uint8.
inline bool observation_is_uint8(const ObservationConfig& observation) {
  return (observation.type == ObservationType::kOccupancyGrid && observation.as_image) ||
         observation.type == ObservationType::kGrayscale;
}
// Whether highway-env's values are float64 (HighwayEnv::float64_observation
// holds them): KinematicsGoal's and AttributesObservation's.
inline bool observation_is_float64(const ObservationConfig& observation) {
  return observation.type == ObservationType::kKinematicsGoal || observation.type == ObservationType::kAttributes;
}

// OccupancyGrid's shape: a layer per feature x floor((x max - x min) / x
// step) cells along x x floor((y max - y min) / y step) along y.
struct GridShape {
  int layers = 0, x_cells = 0, y_cells = 0;
};
GridShape occupancy_grid_shape(const ObservationConfig& observation);

// OccupancyGridObservation.observe for vehicle `observer` (the ego): every
// vehicle (the ego included, road objects not) fills the cell its relative
// position falls in (the grid's axes the ego's when align_to_vehicle_axes)
// with its features, normalised by features_range (empty: vx and vy over
// +-80 m/s); of several in one cell, the first in road order. The on_road
// layer is 1 at the cells of every lane's centre-line points s = its s of
// the ego +- 100 m every min(grid_step) m, clipped to [0, length]. Then
// clipped to [-1, 1] if clip, empty cells 0, and as_image maps [-1, 1] onto
// 0..255 (uint8 truncation; empty cells 0). Writes layers x x_cells x
// y_cells floats, row-major, to `out`. `grid` is scratch storage.
void observe_occupancy_grid(const EnvState& state, int observer, const ObservationConfig& observation,
                            std::vector<double>* grid, float* out);

// LidarObservation.observe for vehicle `observer` (the ego): `cells` rays from its centre at
// angles k 2 pi / cells; for each, the distance [m] to the nearest other
// vehicle or road object (maximum_range when none) and that one's speed
// relative to the ego along the ray [m/s], both divided by maximum_range
// when normalize. An object within maximum_range of the ego (centre to
// centre) counts on the ray of its centre at its centre distance - 1 m,
// and on every ray of the sector its corners span at the ray's distance to
// its rectangle. float32 as upstream: the distances kept and compared as
// floats. Writes cells x 2 floats, row-major, to `out`.
void observe_lidar(const EnvState& state, int observer, const ObservationConfig& observation, float* out);

// AttributesObservation of lane-keeping: per attribute of
// `config.observation.attributes`, in that order, kAttributeRows float64
// values (highway-env's (4, 1) arrays), of the ego (a BicycleVehicle):
// - state: [y, heading, lateral_speed, yaw_rate] + the attribute's noise;
// - derivative: bicycle_derivative of the state and the ego's command as its
//   action set it, [dy, dheading, dlateral_speed, dyaw_rate], + its noise;
// - reference_state: [y - lat, heading_at(s) of the reference lane, 0, 0],
//   (s, lat) the ego's coordinates on state.reference_lane.
// Each noise is 4 uniform(-n, n) draws from state->rng, n the config's
// state_noise or derivative_noise, drawn attribute by attribute in the
// observation's order (as every observe() of highway-env's draws them).
// Writes attributes x kAttributeRows doubles to state->attribute_observation
// (the rest zero).
void observe_attributes(const EnvConfig& config, EnvState* state);
// The uniform draws one AttributesObservation takes: 4 per state or
// derivative attribute.
int attribute_draws(const ObservationConfig& observation);

// KinematicsGoalObservation.observe (docs/spec/parking.md s.4) as
// kGoalObservationRows rows of the configured features: observation and
// achieved_goal (both the ego's features over `scales`), then desired_goal
// (its goal landmark's: RoadObject.to_dict, vx = vy = 0 as its speed is 0).
// Writes 3 x features floats, row-major, to `out`.
// In double, as highway-env's float64 arrays: HER's compute_reward on them
// gives the step's reward exactly.
// REQUIRES: state.vehicles holds a landmark (parking's goal).
inline constexpr int kGoalObservationRows = 3;
void observe_kinematics_goal(const EnvState& state, const ObservationConfig& observation, double* out);

// GrayscaleObservation's view (its EnvViewer): observation_shape pixels,
// its scaling and centering_position or else the env's, the ego always at
// the centering (no road_centred).
ViewOptions grayscale_view(const EnvConfig& config);

// GrayscaleObservation.observe for the observer (state.ego()): the stack
// (stack_size x W x H, highway-env's axes: x then y) rolls one frame
// toward the front and the newest, state's picture in grayscale_view, goes
// last; each pixel trunc(clip(weights . (r, g, b), 0, 255)). A stack of
// another size (a fresh state) starts as zeros, as highway-env's observation
// does at every reset. `picture` is scratch storage.
void observe_grayscale(const EnvConfig& config, EnvState* state, Image* picture);

}  // namespace sarad::sim
