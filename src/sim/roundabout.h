// The road and scene of highway-env's roundabout-v0 (envs/roundabout_env.py:
// RoundaboutEnv; docs/spec/roundabout.md s.2-3): a two-lane ring of radius
// 20 and 24 m around (0, 0), driven counter-clockwise on screen, with four
// straight approach roads joined to it by sine lanes, and four exits likewise.
// Every lane keeps the default speed limit, 20 m/s.
#pragma once

#include <optional>
#include <memory>
#include <vector>

#include "sim/numpy_random.h"
#include "sim/scenario.h"
#include "sim/road_network.h"
#include "sim/vehicle.h"

namespace sarad::sim {

// RoundaboutEnv._make_road: lanes in highway-env's graph order (ring nodes
// se, ex, ee, nx, ne, wx, we, sx, then the access roads).
RoadNetwork roundabout_road();

// The exits an other vehicle is routed to: "exr", "sxr", "nxr" (RoundaboutEnv's destinations).
inline constexpr int kRoundaboutDestinations = 3;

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
                                      std::optional<int> incoming_destination, NumpyGenerator* rng);

// RoundaboutEnv's rules (docs/spec/roundabout.md s.4-5) on roundabout_road().
std::unique_ptr<const ScenarioRules> make_roundabout_rules(const EnvConfig& config);

}  // namespace sarad::sim
