// highway-env's intersection-v0 / intersection-v1 / intersection-v2
// (envs/intersection_env.py: IntersectionEnv, ContinuousIntersectionEnv,
// ConnectedLaneIntersectionEnv; docs/spec/intersection.md): a four-way
// crossing of one-lane roads (a RegulatedRoad: the horizontal road has the
// right of way), traffic spawned at random during the episode and cleared
// once it leaves, and egos that drive on after the other vehicles in road
// order (intersection-v1's: one BicycleVehicle under ContinuousAction, s.11).
#pragma once

#include <memory>

#include "sim/road_network.h"
#include "sim/scenario.h"

namespace sarad::sim {

// IntersectionEnv._make_road (docs/spec/intersection.md s.2): for corner k
// = 0..3 (south, west, north, east) the incoming road (o_k, ir_k), its right,
// left and straight turns to il_{k-1}, il_{k+1}, il_{k+2} and the exit
// (il_{k-1}, o_{k-1}); every lane 4 m wide, speed limit 10 m/s, priority 3
// on the horizontal roads, 1 on the vertical ones, one less on left turns.
RoadNetwork intersection_road();

// IntersectionEnv's rules (docs/spec/intersection.md s.3-8): the scene of
// initial_vehicle_count - 1 spawn attempts, a 3 s warm-up, the challenger
// and the egos; regulation every int(simulation_frequency / 2) sub-steps;
// per step, vehicles leaving the exits cleared and one spawn attempt with
// spawn_probability; the IDM constants of s.3.
std::unique_ptr<const ScenarioRules> make_intersection_rules(const EnvConfig& config);

}  // namespace sarad::sim
