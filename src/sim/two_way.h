// The road and scene of highway-env's two-way-v0 (envs/two_way_env.py:
// TwoWayEnv; docs/spec/two-way.md s.2-3): an 800 m road a -> b of two lanes
// along +x (lane 0 at y = 0, the overtaking lane, lane 1 at y = 4) and the
// oncoming lane b -> a on lane 0's line, towards -x. Speed limits 20 m/s.
#pragma once

#include <memory>
#include <vector>

#include "sim/numpy_random.h"
#include "sim/scenario.h"
#include "sim/road_network.h"
#include "sim/vehicle.h"

namespace sarad::sim {

RoadNetwork two_way_road();

// TwoWayEnv._make_vehicles, in road order: the ego (MDPVehicle of
// `target_speeds`, 30 m/s) 30 m along (a, b, 1); three IDM vehicles ahead
// of it on (a, b, 1) near 70, 110 and 150 m at about 24 m/s; two oncoming
// ones on (b, a, 0) near 200 and 300 m along it at about 20 m/s. None of
// them changes lanes. Draws two normals per IDM vehicle (position, then
// speed) from `rng`.
std::vector<Vehicle> two_way_scene(const RoadNetwork& road, const std::vector<double>& target_speeds,
                                   NumpyGenerator* rng, DriverClass drivers = DriverClass::kIdm);

// TwoWayEnv's rules (docs/spec/two-way.md s.4-5) on two_way_road().
std::unique_ptr<const ScenarioRules> make_two_way_rules(const EnvConfig& config);

}  // namespace sarad::sim
