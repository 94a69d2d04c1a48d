// The collision predictors' input: one vector per (state, action).
//
// Layout (kFeatureVersion), for the sarad preset's 10 x [x, y, vx, vy]
// observation (40 values; other observation shapes change only that part):
//   [0, obs)        the raw observation, as the agent sees it
//   +5              the action, one-hot (LANE_LEFT, IDLE, LANE_RIGHT, FASTER, SLOWER)
//   +21             per lane offset -1 / 0 / +1 of the ego's target lane:
//                   exists, gap ahead [m], lead speed - ego speed [m/s], TTC ahead [s],
//                   gap behind [m], rear speed - ego speed [m/s], TTC behind [s]
//   +5              ego speed [m/s], ego target speed [m/s], lane / (lanes - 1),
//                   changing lanes (0/1), lateral offset from the target lane centre [m]
//   +1              the action is available (0/1)
//   +6              the lane the action leads to: exists, gap ahead, TTC ahead,
//                   gap behind, TTC behind; the target speed after the action [m/s]
// Gaps are capped at 200 m, TTCs at 100 s (1e9 in the traffic view = none).
// The same code serves training and the shield at run time.
#pragma once

#include <string>
#include <vector>

#include "sim/config.h"
#include "sim/highway_env.h"
#include "sim/vehicle.h"

namespace sarad::safety {

inline constexpr const char* kFeatureVersion = "sarad-features-v1";

// What a predictor sees of one situation (the action comes separately).
struct Situation {
  const sim::EnvConfig* config = nullptr;
  const sim::EnvState* state = nullptr;
  const float* observation = nullptr;  // config->observation rows x columns
  sim::AvailableActions available;
};

Situation situation_of(const sim::HighwayEnv& env);

int feature_count(const sim::EnvConfig& config);
std::vector<std::string> feature_names(const sim::EnvConfig& config);
// Writes feature_count(config) values to `out`.
void features(const Situation& s, int action, float* out);

}  // namespace sarad::safety
