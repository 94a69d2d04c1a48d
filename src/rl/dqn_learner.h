// The paper's DQN as a learner (rl/algorithm.h): the Q-network (rl/dqn.h),
// its exploration schedule, the replay buffer (uniform or prioritized, one
// n-step window per env), the penalty buffer of the shield's replaced
// proposals, and a companion that trains beside it on its batches (the
// attention discriminator).
//
// Each env step stores its transition, then after learning_starts every
// train_freq steps a phase of gradient_steps updates on batch_size rows;
// every target_update_interval steps the target network is synced
// (stable-baselines3's DQN schedule).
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

struct DqnLearnerOptions {
  DqnOptions dqn;
  int buffer_size = 15000;          // replay capacity [transitions]
  int learning_starts = 200;        // env steps before the first update
  int batch_size = 32;              // rows per gradient step
  int train_freq = 1;               // env steps between gradient phases
  int gradient_steps = 1;           // gradient steps per phase
  int target_update_interval = 50;  // env steps between hard target updates
  int n_step = 1;                   // env steps a replayed transition spans
  bool prioritized_replay = false;
  PrioritizedReplayOptions priority;
  // Share of each batch drawn from the penalty transitions, kept in their
  // own buffer of this share of buffer_size; 0: they enter the replay buffer.
  double penalty_share = 0;
  ExplorationOptions exploration;   // its total_steps is the run's (prioritized replay's beta anneals over it too)
  int n_envs = 1;
  int learner_threads = 2;          // with a companion: its step runs beside the Q-network's (1: in turn)
};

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
  DqnLearner(const DqnLearnerOptions& options, int obs_dim, int num_actions, uint64_t torch_seed,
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

  const DqnLearnerOptions options_;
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
};

}  // namespace sarad::rl
