// Evaluation of a driving policy on fresh, seeded episodes.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "sim/highway_env.h"
#include "train/metrics.h"

namespace sarad::train {

// Picks the action for the env's current state.
using Policy = std::function<int(const sim::HighwayEnv&)>;

struct EvalResult {
  std::string policy;
  uint64_t seed = 0;  // episode i starts from reset(seed + i)
  std::vector<EpisodeRecord> episodes;
  MeanCi collision, steps, total_reward, mean_speed, lane_changes;
};

EvalResult evaluate(const sim::EnvConfig& config, const Policy& policy, const std::string& policy_name, int episodes,
                    uint64_t seed);
// {"policy", "episodes", "seed", and per metric {"mean", "ci95"}}.
std::string eval_json(const EvalResult& result);

}  // namespace sarad::train
