// The road of highway-env's u-turn-v0 / -v1 (envs/u_turn_env.py:
// UTurnEnv._make_road; docs/spec/u-turn.md s.2): two lanes a -> b along +x
// (y = 44 and 48), a half circle b -> c around (128, 24) turning left (radii
// 20 and 24), and two lanes c -> d back along -x (y = 4 and 0), 128 m each;
// lane 0 is the inner lane of every road. Speed limits 20 m/s.
#pragma once

#include <memory>
#include <vector>

#include "sim/numpy_random.h"
#include "sim/scenario.h"
#include "sim/road_network.h"
#include "sim/vehicle.h"

namespace sarad::sim {

RoadNetwork u_turn_road();

// UTurnEnv._make_vehicles (docs/spec/u-turn.md s.3), in road order: the ego
// (MDPVehicle of `target_speeds`, 16 m/s) at the start of (a, b, 0); six IDM
// vehicles placed along the lanes with a normal offset of 2 m and speed
// noise of 2 m/s, blocking the turn and the return road; the first with a
// random IDM exponent (uniform in [3.5, 4.5]). Every vehicle plans its
// route to node d from its closest lane. Draws normal, normal per vehicle,
// and the uniform after the first vehicle's, from `rng`.
std::vector<Vehicle> u_turn_scene(const RoadNetwork& road, const std::vector<double>& target_speeds,
                                  NumpyGenerator* rng, DriverClass drivers = DriverClass::kIdm);

// UTurnEnv's rules (docs/spec/u-turn.md s.4-5) on u_turn_road().
std::unique_ptr<const ScenarioRules> make_u_turn_rules(const EnvConfig& config);

}  // namespace sarad::sim
