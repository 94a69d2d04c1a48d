// highway-env's highway-v0 / highway-fast-v0 (envs/highway_env.py;
// spec/highway-env.md): `lanes_count` straight lanes "0" -> "1", vehicles
// placed by Vehicle.create_random, the reward of speed and the right lane.
#pragma once

#include <memory>

#include "sim/scenario.h"

namespace sarad::sim {

std::unique_ptr<const ScenarioRules> make_highway_rules(const EnvConfig& config);

}  // namespace sarad::sim
