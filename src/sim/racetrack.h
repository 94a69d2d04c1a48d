// The tracks and scenes of highway-env's racetrack-v0, racetrack-large-v0
// and racetrack-oval-v0 (envs/racetrack_env.py: RacetrackEnv,
// RacetrackEnvLarge, RacetrackEnvOval; docs/spec/racetrack.md s.2-3): closed
// loops of straight and circular lanes 5 m wide, nodes a -> b -> ... -> a,
// the ego starting on the straight (a, b) under ContinuousAction.
#pragma once

#include <memory>
#include <vector>

#include "sim/config.h"
#include "sim/numpy_random.h"
#include "sim/road_network.h"
#include "sim/scenario.h"
#include "sim/vehicle.h"

namespace sarad::sim {

// RacetrackEnv._make_road: two lanes, eight sections a..i, 10 m/s everywhere.
RoadNetwork racetrack_road();
// RacetrackEnvLarge._make_road: three lanes, eight sections a..i, every lane
// at `speed_limit` [m/s].
RoadNetwork racetrack_large_road(double speed_limit);
// RacetrackEnvOval._make_road: `lanes` lanes (lane 0 inner; with 1, two
// coinciding lanes, as highway-env builds them) round two straights of
// `length` + 1 [m] and two shorter ones, eight sections a..i, 10 m/s; no
// road objects (racetrack_oval_objects has them). REQUIRES: lanes >= 1.
RoadNetwork racetrack_oval_road(double length, int lanes);
// The oval's Obstacles, in road.objects order: with `block_lane`, two at
// each of x = length - 40, 43, 46, 49 (y 3.75 and 6.25); with
// `force_decision`, four at x = length - 90 (y -1.25, 1.25, 8.85, 11.25).
std::vector<Vehicle> racetrack_oval_objects(const RoadNetwork& road, double length, bool block_lane,
                                            bool force_decision);

// _make_vehicles (docs/spec/racetrack.md s.3), in road order: the ego, a
// plain Vehicle at the lane's speed limit uniform(20, 50) m along (a, b,
// integers(ego_lanes)); with other_vehicles > 0, an IDMVehicle
// uniform(0, length of (b, c, 0)) m along (b, c, the ego's lane id) at
// 6 + uniform(0, 3) m/s, then integers(other_vehicles) tries of an IDM
// vehicle on a random lane (random_lane_index: choice of from-node, of
// to-node, integers(lanes)) uniform(0, its length) m along it at 6 +
// uniform(0, 3) m/s, kept when 20 m or more from every vehicle placed.
// ego_lanes: 2 on racetrack-v0 and the large track, no_lanes on the oval.
std::vector<Vehicle> racetrack_scene(const RoadNetwork& road, int ego_lanes, int other_vehicles,
                                     NumpyGenerator* rng);

// RacetrackEnv's reward, termination and truncation (docs/spec/racetrack.md
// s.4-5) on the track of config.scenario.
std::unique_ptr<const ScenarioRules> make_racetrack_rules(const EnvConfig& config);

}  // namespace sarad::sim
