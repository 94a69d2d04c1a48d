// highway-env's exit-v0 / exit-v1 (envs/exit_env.py: ExitEnv,
// ConnectedLaneExitEnv; docs/spec/exit.md): a `lanes_count`-lane highway
// "0" -> "1" -> "2" -> "3" (400, 100 and 500 m) whose middle road has one
// more lane, from whose end an exit ramp (2, exit, 0) bends off; the ego
// earns goal_reward while it targets that extra lane or the ramp.
#pragma once

#include <memory>
#include <vector>

#include "sim/numpy_random.h"
#include "sim/road_network.h"
#include "sim/scenario.h"
#include "sim/vehicle.h"

namespace sarad::sim {

// ExitEnv._create_road(1000, 400, 100) (docs/spec/exit.md s.2): the lane of
// index i on each of the three roads has speed limit 26 - 3.4 i [m/s]; the
// ramp is a forbidden clockwise quarter circle of radius 150 m around
// (500, 4 lanes + 150), speed limit 20 m/s.
RoadNetwork exit_road(int lanes);

// ExitEnv._create_vehicles (docs/spec/exit.md s.3), in road order: the ego
// (MDPVehicle of `target_speeds`, 25 m/s) placed by create_random on
// (0, 1, 0) with `ego_spacing`; then `vehicles` IDM vehicles, each on a lane
// of (0, 1) drawn with p(i) = i / sum(lanes) (one random()), at that lane's
// speed limit, placed by create_random with spacing 1 / `density`, routed to
// node 3, never changing lane, IDM exponent 4.
std::vector<Vehicle> exit_scene(const RoadNetwork& road, const EnvConfig& config, NumpyGenerator* rng);

// ExitEnv's rules (docs/spec/exit.md s.7-8) on exit_road(lanes_count).
std::unique_ptr<const ScenarioRules> make_exit_rules(const EnvConfig& config);

}  // namespace sarad::sim
