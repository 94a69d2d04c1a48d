// Evaluation of a driving policy on fresh, seeded episodes.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "policy/policy.h"
#include "sim/highway_env.h"
#include "train/metrics.h"

namespace sarad::train {

struct EvalResult {
  std::string policy;
  uint64_t seed = 0;  // episode i starts from reset(seed + i)
  std::vector<EpisodeRecord> episodes;
  MeanCi collision, steps, total_reward, lane_changes;
  MeanCi mean_speed;  // [m/s] highway: forward speed v cos(heading); the other roads: v
  std::optional<MeanCi> success;  // exit and intersection (see evaluate.cpp); empty on the other roads
};

// Episode i from reset(seed + i), driven by `policy` to its end.
EvalResult evaluate(const sim::EnvConfig& config, policy::Policy& policy, const std::string& policy_name, int episodes,
                    uint64_t seed);
// {"policy", "episodes", "seed", and per metric {"mean", "ci95"}; "success_rate" where defined}.
std::string eval_json(const EvalResult& result);

}  // namespace sarad::train
