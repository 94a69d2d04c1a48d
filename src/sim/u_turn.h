// The road of highway-env's u-turn-v0 / -v1 (envs/u_turn_env.py:
// UTurnEnv._make_road; docs/spec/u-turn.md s.2): two lanes a -> b along +x
// (y = 44 and 48), a half circle b -> c around (128, 24) turning left (radii
// 20 and 24), and two lanes c -> d back along -x (y = 4 and 0), 128 m each;
// lane 0 is the inner lane of every road. Speed limits 20 m/s.
#pragma once

#include "sim/road_network.h"

namespace sarad::sim {

RoadNetwork u_turn_road();

}  // namespace sarad::sim
