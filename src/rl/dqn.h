// The paper's DQN agent: an MLP Q-network with a hard-updated target copy.
//
// Options use stable-baselines3's names and the paper's defaults. LibTorch
// stays behind this header (pimpl): including it costs nothing.
#pragma once

#include <cstdint>
#include <istream>
#include <memory>
#include <ostream>
#include <vector>

#include "rl/replay_buffer.h"

namespace sarad::rl {

struct DqnOptions {
  std::vector<int> net_arch = {256, 256};  // hidden layer widths (ReLU)
  double learning_rate = 1e-4;             // Adam
  double gamma = 0.9;                      // discount
  double max_grad_norm = 10;               // gradient-norm clip
  bool double_q = false;                   // Double DQN targets
};

struct UpdateStats {
  double loss = 0;    // Huber loss of the batch
  double mean_q = 0;  // mean Q(s, a) of the batch
};

class DqnAgent {
 public:
  // Network weights are initialised from `seed` (LibTorch's default init).
  DqnAgent(const DqnOptions& options, int obs_dim, int num_actions, uint64_t seed);
  ~DqnAgent();
  DqnAgent(const DqnAgent&) = delete;
  DqnAgent& operator=(const DqnAgent&) = delete;

  // argmax_a Q(obs, a), lowest index on ties. `obs` has obs_dim floats.
  int greedy_action(const float* obs) const;
  std::vector<float> q_values(const float* obs) const;

  // One gradient step on the batch (Huber loss against the target network).
  // `reward_bonus`, when not empty, is added to the batch's rewards.
  UpdateStats update(const Batch& batch, const std::vector<float>& reward_bonus = {});
  // Copies the online network into the target network.
  void sync_target();

  // Online and target networks and the optimizer state.
  void save(std::ostream& out) const;
  // Throws CorruptData when the stream does not hold this agent's shape.
  void load(std::istream& in);

  int obs_dim() const { return obs_dim_; }
  int num_actions() const { return num_actions_; }

 private:
  std::vector<int32_t> shape() const;  // obs_dim, num_actions, hidden widths

  struct Impl;
  std::unique_ptr<Impl> impl_;
  int obs_dim_, num_actions_;
};

// Sets LibTorch's intra-op thread count (process-wide).
void set_torch_threads(int threads);

}  // namespace sarad::rl
