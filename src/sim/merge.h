// The road of highway-env's merge-v0 (envs/merge_env.py: MergeEnv._make_road;
// docs/spec/merge.md s.2): two lanes a -> b -> c -> d, 460 m, and a ramp
// j -> k -> b (straight, then a sine lane converging onto the highway) that
// becomes the third, forbidden lane of b -> c, closed at its end by an
// obstacle. Every lane keeps StraightLane's speed limit, 20 m/s.
#pragma once

#include "sim/road_network.h"

namespace sarad::sim {

struct MergeRoad {
  RoadNetwork network;  // lanes in highway-env's graph order (nodes a, b, c, j, k)
  Vec2 obstacle;        // [m] centre of the Obstacle at the end of (b, c, 2)
};

MergeRoad merge_road();

}  // namespace sarad::sim
