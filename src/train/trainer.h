// Training runs (module train): N envs in lockstep, the learner
// (rl/algorithm.h: DQN or PPO), the epsilon-expert, the shield, the
// discriminator, the memory writer, and checkpoints, each a part of the run
// (train/part.h) that keeps its own checkpoint sections. Its files go to a
// run directory (train/run_directory.h: config.toml, episodes.csv,
// summary.json, train.log, the event logs and checkpoints/latest.ckpt),
// every append checked.
// Single-threaded runs are deterministic given the seed; a resumed run
// continues exactly as the uninterrupted one would have.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rl/algorithm.h"
#include "rl/dqn.h"
#include "safety/shield.h"
#include "train/config.h"
#include "train/counts.h"

namespace sarad::train {

struct TrainOutcome {
  int64_t steps = 0;         // env steps done in all
  int64_t grad_steps = 0;
  bool interrupted = false;  // stopped by request_stop() (SIGINT)
  double env_steps_per_s = 0;
  double grad_steps_per_s = 0;
};

// Starts a run in `run_dir`, which must not hold a run already. Throws
// InputError (nothing in an existing directory is touched), or
// EnvironmentError when a file cannot be written (the run stops there; its
// last checkpoint stays). `variant` (train/config.h: variant_name) goes
// into summary.json, and its note, when there is one, on the first line of
// train.log; the checkpoint keeps both for a resume.
TrainOutcome train(const TrainConfig& config, const std::string& run_dir, const VariantName& variant = {});
// Continues the run in `run_dir` from its last checkpoint, optionally with a
// new step budget. Throws InputError when it is not a run or the checkpoint
// is missing or corrupt.
TrainOutcome resume(const std::string& run_dir, std::optional<int64_t> total_timesteps);
// Trains without a run directory (for benchmarks): no files, no checkpoints.
TrainOutcome train_in_memory(const TrainConfig& config);

// Asks running loops to stop after the current step with a final
// checkpoint. Async-signal-safe.
void request_stop();

// Path of a run's latest checkpoint.
std::string latest_checkpoint(const std::string& run_dir);
// The keys ("table.key (old -> new)") in which `config` differs from the
// config `run_dir`'s checkpoint was trained with, but for those a resume may
// change (train/config.h: keys_resume_may_change); none when the run has no
// checkpoint. resume() refuses a run whose config.toml shows any. Throws
// InputError when the checkpoint is corrupt or of another version.
std::vector<std::string> config_changes_since_checkpoint(const std::string& run_dir, const TrainConfig& config);

// Every part's counts (train/counts.h).
struct RunCounters {
  TrainerCounts trainer;
  ExpertCounts expert;
  ImitationCounts imitation;
  safety::ShieldCounts shield;
  MemoryWriterCounts memory;
};

// Every part's counts in a checkpoint (zero for parts the run has not).
// Throws InputError when it is missing or corrupt.
RunCounters read_checkpoint_counters(const std::string& path);
// An annealed shield's state in a checkpoint (ThresholdSchedule::agent_risk),
// none for a run without one. Throws InputError as above.
std::optional<double> read_checkpoint_agent_risk(const std::string& path);

}  // namespace sarad::train

namespace sarad::train {

// The learner of a checkpoint (any algorithm), for evaluation: its
// greedy_action. Throws InputError when the file is missing, corrupt, of
// another version or of another network shape.
std::unique_ptr<rl::Algorithm> load_checkpoint_learner(const std::string& path, const TrainConfig& config);
// The Q-network of a DQN checkpoint (its Q-values). Throws InputError as above.
std::unique_ptr<rl::DqnAgent> load_checkpoint_agent(const std::string& path, const TrainConfig& config);

}  // namespace sarad::train
