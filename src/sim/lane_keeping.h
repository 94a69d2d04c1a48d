// The road and rules of highway-env's lane-keeping-v0 (envs/lane_keeping_env.py:
// LaneKeepingEnv; docs/spec/lane-keeping.md): a BicycleVehicle ego, alone,
// on a road of one sine lane (a, b, 0) along +x and two straight lanes
// (c, d, 0), (d, a, 0) leading onto it, each 10 m wide. Its reward follows a
// reference lane, (c, d, 0) until the ego first starts a step off it, then
// the sine lane.
#pragma once

#include <memory>

#include "sim/road_network.h"
#include "sim/scenario.h"

namespace sarad::sim {

// LaneKeepingEnv._make_road, lanes in its order.
RoadNetwork lane_keeping_road();

// LaneKeepingEnv's rules (docs/spec/lane-keeping.md s.2-5) on lane_keeping_road().
std::unique_ptr<const ScenarioRules> make_lane_keeping_rules(const EnvConfig& config);

}  // namespace sarad::sim
