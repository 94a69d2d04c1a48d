// The flags of the commands that drive a policy (`sarad eval`, `sarad render`).
#pragma once

#include <CLI/CLI.hpp>

#include "train/policy_registry.h"

namespace sarad::cli {

// --run, --checkpoint, --policy, --env, --llm, --no-reask, --horizon, --budget, --lookahead, --memory, --shield, --predictor, --threshold.
void add_policy_options(CLI::App* cmd, train::PolicyOptions* options);

}  // namespace sarad::cli
