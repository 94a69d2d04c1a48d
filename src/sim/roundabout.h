// The roads and scenes of highway-env's roundabout-v0 and
// roundabout-generic-v0 (envs/roundabout_env.py: RoundaboutEnv and
// RoundaboutGenericEnv; docs/spec/roundabout.md s.2-3, s.11): a ring of
// circular lanes around (0, 0), driven counter-clockwise on screen, with
// four straight approach roads joined to it by sine lanes, and four exits
// likewise. Every lane keeps the default speed limit, 20 m/s.
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "sim/numpy_random.h"
#include "sim/road_network.h"
#include "sim/scenario.h"
#include "sim/vehicle.h"

namespace sarad::sim {

// RoundaboutEnv._make_road: a two-lane ring of radius 20 and 24 m, lanes in
// highway-env's graph order (ring nodes se, ex, ee, nx, ne, wx, we, sx, then
// the access roads).
RoadNetwork roundabout_road();

// RoundaboutGenericEnv._make_road: a ring of `lanes` lanes of radius
// `radius` + 4 i [m] (the same eight arcs), its access roads' sine lanes
// meeting the outer lane, the roads 2 max(50, R + 20) [m] across and
// 80 m longer, R the outer radius. REQUIRES: radius > 0, lanes >= 1.
RoadNetwork roundabout_generic_road(double radius, int lanes);

// The exits an other vehicle is routed to: "exr", "sxr", "nxr" (RoundaboutEnv's
// destinations), and "wxr" too in RoundaboutGenericEnv.
inline constexpr int kRoundaboutDestinations = 3;
inline constexpr int kRoundaboutGenericDestinations = 4;

// RoundaboutEnv._make_vehicles (docs/spec/roundabout.md s.3), in road order:
// the ego (MDPVehicle of `target_speeds`, 8 m/s) 125 m along (ser, ses, 0),
// routed to nxs; an IDM vehicle near 5 m along the outer ring lane (we, sx, 1)
// routed to exit `incoming_destination` (an index into the destinations;
// empty: drawn); two near +-20 m along (we, sx, 0) and one near 50 m along
// the east approach (eer, ees, 0), each routed to a drawn exit. Each other
// vehicle draws normal() twice (position, speed about 16 m/s), the exit
// (integers(3)) and its IDM exponent (uniform(3.5, 4.5)) from `rng`, and
// starts on its closest lane, which need not be the lane it was placed along.
std::vector<Vehicle> roundabout_scene(const RoadNetwork& road, const std::vector<double>& target_speeds,
                                      std::optional<int> incoming_destination, NumpyGenerator* rng,
                                      DriverClass drivers = DriverClass::kIdm);

// RoundaboutGenericEnv._make_vehicles (docs/spec/roundabout.md s.3, s.11), in road
// order: the ego (8 m/s) 2.5 m before the end of (ser, ses, 0), routed to
// nxs; up to `vehicles_count` IDM vehicles, each at the first of 10 tries
// (a spawn road of seven, integers(7); a lane of it, integers(lanes); s,
// uniform(5, max(5, length - 5))) at least 7 m from the ego and every vehicle
// placed, at 14 + 2 normal() m/s, routed to exit `destination` (an index into
// the four; empty: integers(4)), its IDM exponent uniform(3.5, 4.5).
std::vector<Vehicle> roundabout_generic_scene(const RoadNetwork& road, int vehicles_count,
                                              const std::vector<double>& target_speeds,
                                              std::optional<int> destination, NumpyGenerator* rng,
                                              DriverClass drivers = DriverClass::kIdm);

// RoundaboutEnv's rules (docs/spec/roundabout.md s.7) on roundabout_road()
// with roundabout_scene, or, for Scenario::kRoundaboutGeneric,
// RoundaboutGenericEnv's: the same rules on roundabout_generic_road of the
// config's roundabout_radius and roundabout_lanes with roundabout_generic_scene.
std::unique_ptr<const ScenarioRules> make_roundabout_rules(const EnvConfig& config);

}  // namespace sarad::sim
