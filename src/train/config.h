// A training run's configuration: a TOML file with three tables.
//
//   [env]    highway-env's keys (preset = "sarad" | "highway-v0" | ...),
//            nested [env.observation] / [env.action] as in highway-env.
//   [agent]  stable-baselines3's DQN names (learning_rate, buffer_size, ...).
//   [run]    total_timesteps, seed, checkpoint and log intervals, threads.
//
// Every key has the paper's default; unknown keys are errors.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "rl/dqn.h"
#include "sim/config.h"

namespace sarad::train {

struct AgentConfig {
  rl::DqnOptions dqn;
  int buffer_size = 15000;
  int learning_starts = 200;  // uniform random actions before this step
  int batch_size = 32;
  int train_freq = 1;        // env steps between gradient phases
  int gradient_steps = 1;    // gradient steps per phase
  int target_update_interval = 50;  // env steps between hard target updates
  double exploration_fraction = 0.1;  // share of the run over which epsilon decays
  double exploration_initial_eps = 1.0;
  double exploration_final_eps = 0.05;
};

struct RunConfig {
  int64_t total_timesteps = 160000;
  uint64_t seed = 0;
  int64_t checkpoint_interval = 20000;  // env steps
  int64_t log_interval = 2000;          // env steps between plain log lines
  int torch_threads = 1;                // LibTorch intra-op threads
  int64_t summary_window = 80000;       // "last N steps" of summary.json (half the run when shorter)
};

struct TrainConfig {
  std::string env_preset = "sarad";
  std::string env_overrides_json = "{}";  // the [env] keys other than preset
  sim::EnvConfig env;                       // resolved
  AgentConfig agent;
  RunConfig run;
};

// Parses `path`, then applies each "key=value" of `sets` ("agent.gamma=0.99",
// or a bare key when only one table has it; values in TOML syntax).
// Throws InputError naming the file and key.
TrainConfig load_train_config(const std::string& path, const std::vector<std::string>& sets);
// Parses TOML text the same way; `source` names it in errors.
TrainConfig parse_train_config(const std::string& toml_text, const std::string& source,
                               const std::vector<std::string>& sets);
// The fully resolved config as TOML, every default written out. Parsing it
// gives the same config.
std::string to_toml(const TrainConfig& config);

}  // namespace sarad::train
