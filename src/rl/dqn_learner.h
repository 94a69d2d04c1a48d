// The paper's DQN as a learner (rl/algorithm.h): the Q-network (rl/dqn.h),
// its exploration schedule, the replay buffer (uniform or prioritized, one
// n-step window per env), the penalty buffer of the shield's replaced
// proposals, and a companion that trains beside it on its batches (the
// attention discriminator).
//
// A round (one step of each of the n_envs envs) chooses the agent's actions
// in one batched forward pass and stores each env's transition. Then, as
// stable-baselines3's DQN with n_envs envs: once more than learning_starts
// env steps are done, every train_freq rounds a phase of gradient_steps
// updates on batch_size rows (gradient_steps = -1: as many as the phase's
// env steps, train_freq * n_envs); every max(target_update_interval /
// n_envs, 1) rounds the target network is synced, after the round's phase.
// One env is the paper's protocol: a gradient step per env step.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "base/thread_pool.h"
#include "rl/algorithm.h"
#include "rl/dqn.h"
#include "rl/exploration.h"
#include "rl/n_step.h"
#include "rl/prioritized_replay.h"
#include "rl/replay_buffer.h"

namespace sarad::rl {

// The learner's own options (a config's [agent] keys), with
// stable-baselines3's names and the paper's defaults: the one place they
// are declared.
struct DqnLearnerOptions {
  DqnOptions dqn;
  int buffer_size = 15000;          // replay capacity [transitions]
  int learning_starts = 200;        // env steps of exploration only before the first update
  int batch_size = 32;              // rows per gradient step
  int train_freq = 1;               // rounds (n_envs env steps each) between gradient phases
  int gradient_steps = 1;           // gradient steps per phase; -1: train_freq * n_envs
  int target_update_interval = 50;  // env steps between hard target updates (rounded down to whole rounds)
  int n_step = 1;                   // env steps a replayed transition spans
  bool prioritized_replay = false;  // draw by TD error instead of uniformly
  PrioritizedReplayOptions priority;
  ExplorationOptions exploration;
};

// The options' [agent] keys: the Q-network's, the learner's own,
// prioritized replay's and the exploration's.
inline const KeyTable<DqnLearnerOptions>& dqn_learner_keys() {
  using L = DqnLearnerOptions;
  static const KeyTable<L> keys = joined_keys<L>({
      nested_keys<L>(dqn_keys(), [](auto& l) -> auto& { return l.dqn; }),
      {
          whole_key<L>("n_step", [](auto& l) -> auto& { return l.n_step; }, 1, 10, "3", "n-step targets: rewards summed over n env steps, bootstrapped gamma^n on"),
          flag_key<L>("prioritized_replay", [](auto& l) -> auto& { return l.prioritized_replay; }, "draw transitions in proportion to their TD error (Schaul et al.), importance-weighted"),
      },
      nested_keys<L>(prioritized_replay_keys(), [](auto& l) -> auto& { return l.priority; }),
      {
          whole_key<L>("buffer_size", [](auto& l) -> auto& { return l.buffer_size; }, 1, kKeyMaxInt, "20000", "replay capacity [transitions]"),
          whole_key<L>("learning_starts", [](auto& l) -> auto& { return l.learning_starts; }, 0, kKeyMaxInt, "500", "env steps of exploration only before learning"),
          whole_key<L>("batch_size", [](auto& l) -> auto& { return l.batch_size; }, 1, 1 << 16, "64", "transitions per gradient step"),
          whole_key<L>("train_freq", [](auto& l) -> auto& { return l.train_freq; }, 1, kKeyMaxInt, "2",
                       "rounds between gradient phases (a round steps each of run.n_envs envs once: SB3's train_freq in steps)"),
          whole_key<L>("gradient_steps", [](auto& l) -> auto& { return l.gradient_steps; }, -1, 1024, "-1",
                       "gradient steps per phase (-1: as many as the phase's env steps, train_freq * n_envs)"),
          whole_key<L>("target_update_interval", [](auto& l) -> auto& { return l.target_update_interval; }, 1, kKeyMaxInt, "100",
                       "env steps between hard target updates (every max(this / n_envs, 1) rounds)"),
      },
      nested_keys<L>(exploration_keys(), [](auto& l) -> auto& { return l.exploration; }),
  });
  return keys;
}

// What the run sets around its learner (the run's and the shield's keys).
struct DqnRun {
  int n_envs = 1;
  int64_t total_steps = 0;  // the run's env steps: epsilon decays and prioritized replay's beta anneals over them
  // Share of each batch drawn from the penalty transitions, kept in their
  // own buffer of this share of buffer_size; 0: they enter the replay buffer.
  double penalty_share = 0;
  int learner_threads = 1;  // with a companion: 2 runs its step beside the Q-network's (1: in turn)
};

// What is due after the round that ended at env step `step` (the env steps
// done so far): the gradient steps of its phase (0 when none is due) and
// whether the target network syncs. A run's last round may step fewer than
// n_envs envs; it counts as a round.
struct DqnDue {
  int gradient_steps = 0;
  bool sync_target = false;
};
DqnDue dqn_due(const DqnLearnerOptions& options, int n_envs, int64_t step);

// A learner that trains beside the Q-network on each of its batches
// (train/imitation_learner.h: the attention discriminator).
class BatchCompanion {
 public:
  virtual ~BatchCompanion() = default;
  // A reward bonus per row of `batch` (drawn from `replay`), drawing what it
  // needs from `rng`; sets *step_due when train_step() should follow.
  virtual std::vector<float> bonus(const Batch& batch, const ReplayBuffer& replay, std::mt19937_64* rng,
                                   bool* step_due) = 0;
  // One step on what bonus() drew; may run on another thread beside the
  // Q-network's update.
  virtual void train_step() = 0;
};

class DqnLearner : public Algorithm {
 public:
  // The network from `torch_seed`, exploration and replay sampling from
  // their own streams. `companion` (may be null) must outlive the learner.
  DqnLearner(const DqnLearnerOptions& options, const DqnRun& run, int obs_dim, int num_actions, uint64_t torch_seed,
             uint64_t exploration_seed, uint64_t replay_seed, BatchCompanion* companion);

  void act(const float* obs, int n, int64_t first_step, Choice* out) override;
  void observe(const Transition& t) override;
  int update(int64_t step) override;
  int greedy_action(const float* obs) const override { return agent_.greedy_action(obs); }
  void save(Sections* sections) const override;
  void load(const Sections& sections) override;
  std::string summary_json() const override;

 private:
  void store(const float* obs, int action, float reward, const float* next_obs, bool terminated, ActionSource source,
             int steps);
  void gradient_step(int64_t step, int penalty_rows);

  const DqnLearnerOptions options_;
  const DqnRun run_;
  const int obs_dim_;
  DqnAgent agent_;
  Exploration exploration_;
  ReplayBuffer replay_;
  std::unique_ptr<PrioritizedReplay> prioritized_;  // prioritized_replay runs
  std::vector<int> sampled_;                        // the indices of batch_ (prioritized replay)
  std::unique_ptr<ReplayBuffer> penalty_replay_;    // penalty_share runs
  std::vector<NStepWindow> windows_;                // per env: the steps whose n-step transition is not complete
  BatchCompanion* companion_;
  ThreadPool threads_;  // runs the Q-network's and the companion's steps side by side
  std::mt19937_64 replay_rng_;
  Batch batch_, penalty_batch_;
  std::vector<int> agent_rows_;       // act(): the envs the agent decides for
  std::vector<float> agent_obs_;      // their observations
  std::vector<int> agent_actions_;    // their greedy actions
};

}  // namespace sarad::rl
