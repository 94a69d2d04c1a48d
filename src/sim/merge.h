// The road of highway-env's merge-v0 (envs/merge_env.py: MergeEnv._make_road;
// docs/spec/merge.md s.2): two lanes a -> b -> c -> d, 460 m, and a ramp
// j -> k -> b (straight, then a sine lane converging onto the highway) that
// becomes the third, forbidden lane of b -> c, closed at its end by an
// obstacle. Every lane keeps StraightLane's speed limit, 20 m/s.
#pragma once

#include <memory>
#include <vector>

#include "sim/numpy_random.h"
#include "sim/scenario.h"
#include "sim/road_network.h"
#include "sim/vehicle.h"

namespace sarad::sim {

struct MergeRoad {
  RoadNetwork network;  // lanes in highway-env's graph order (nodes a, b, c, j, k)
  Vec2 obstacle;        // [m] centre of the Obstacle at the end of (b, c, 2)
  LaneId merge_lane;    // (b, c, 2), the end of the ramp
};

// MergeEnv._is_terminated, a crash aside: the ego is past the ramp [m].
inline constexpr double kMergeEndX = 370;

MergeRoad merge_road();

// MergeEnv._make_vehicles (docs/spec/merge.md s.3), in road order: the ego
// (MDPVehicle of `target_speeds`, 30 m/s) 30 m along (a, b, 1); three IDM
// vehicles on a random lane of a -> b near 90, 70 and 5 m at about 29, 31 and
// 31.5 m/s; the merging vehicle 110 m along the ramp (j, k, 0) at 20 m/s,
// targeting 30; then the obstacle. Draws integers(2), uniform, uniform per
// IDM vehicle from `rng`.
std::vector<Vehicle> merge_scene(const MergeRoad& road, const std::vector<double>& target_speeds,
                                 NumpyGenerator* rng);

// MergeEnv's rules (docs/spec/merge.md s.4-5) on merge_road().
std::unique_ptr<const ScenarioRules> make_merge_rules(const EnvConfig& config);

}  // namespace sarad::sim
