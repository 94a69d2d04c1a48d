// The paper's DQN agent: an MLP Q-network with a hard-updated target copy,
// and the levers beyond the paper: Double DQN targets, a dueling head,
// n-step targets (the batch's `steps`), importance-weighted rows
// (prioritized replay's `weight`) and DQfD's large-margin loss on expert rows.
//
// Options use stable-baselines3's names and the paper's defaults (every
// lever off). LibTorch stays behind this header (pimpl): including it costs
// nothing.
#pragma once

#include <cstdint>
#include <istream>
#include <memory>
#include <ostream>
#include <vector>

#include "base/key_table.h"
#include "rl/replay_buffer.h"

namespace sarad::rl {

struct DqnOptions {
  std::vector<int> net_arch = {256, 256};  // hidden layer widths (ReLU)
  double learning_rate = 1e-4;             // Adam
  double gamma = 0.9;                      // discount
  double max_grad_norm = 10;               // gradient-norm clip
  bool double_q = false;                   // Double DQN targets
  // Q(s, a) = V(s) + A(s, a) - mean_a A(s, a): a value and an advantage head
  // over the hidden layers (Wang et al. 2016).
  bool dueling = false;
  // DQfD's large-margin loss (Hester et al. 2018), added with this weight:
  // the mean over the batch's expert rows of
  //   max_a [Q(s, a) + margin * (a != a_E)] - Q(s, a_E).
  // 0: off.
  double margin_weight = 0;
  double margin = 0.8;
};

// The options' [agent] keys (stable-baselines3's names; margin is expert_margin).
inline const KeyTable<DqnOptions>& dqn_keys() {
  using D = DqnOptions;
  static const KeyTable<D> keys = {
      real_key<D>("learning_rate", [](auto& d) -> auto& { return d.learning_rate; }, Range::kPositive, "5e-4", "Adam's learning rate of the Q-network"),
      real_key<D>("gamma", [](auto& d) -> auto& { return d.gamma; }, Range::kUnit, "0.99", "discount"),
      real_key<D>("max_grad_norm", [](auto& d) -> auto& { return d.max_grad_norm; }, Range::kPositive, "5.0", "gradient-norm clip"),
      flag_key<D>("double_q", [](auto& d) -> auto& { return d.double_q; }, "Double DQN targets"),
      flag_key<D>("dueling", [](auto& d) -> auto& { return d.dueling; }, "a dueling head: Q = V(s) + A(s, a) - mean_a A(s, a)"),
      real_key<D>("margin_weight", [](auto& d) -> auto& { return d.margin_weight; }, Range::kAny, "1.0", "DQfD's large-margin loss on expert transitions, this weight (0: off)"),
      real_key<D>("expert_margin", [](auto& d) -> auto& { return d.margin; }, Range::kPositive, "0.5", "the margin by which the expert's action must lead the others' Q"),
      widths_key<D>("net_arch", [](auto& d) -> auto& { return d.net_arch; }, "[128, 64]", "hidden layer widths of the Q-network (ReLU)"),
  };
  return keys;
}

struct UpdateStats {
  double loss = 0;         // the minimised loss: weighted Huber plus the margin term
  double mean_q = 0;       // mean Q(s, a) of the batch
  double margin_loss = 0;  // the margin term before its weight (0 without expert rows or weight)
  std::vector<float> td_error;  // |target - Q(s, a)| per row, before the step (prioritized replay's priorities)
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
  // The greedy actions of `n` observations (n x obs_dim floats) in one
  // batched forward pass; `actions` gets n entries. n = 1 is greedy_action.
  void greedy_actions(const float* obs, int n, int* actions) const;
  std::vector<float> q_values(const float* obs) const;
  // V(s): the value head of a dueling network (the mean of its Q-values);
  // max_a Q(s, a) otherwise.
  float state_value(const float* obs) const;

  // One gradient step on the batch: the Huber loss against the target
  // network's r + gamma^steps * max Q(s', .) (rows weighted by `weight` when
  // given), plus the margin term. `reward_bonus`, when not empty, is added
  // to the batch's rewards.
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
  std::vector<int32_t> shape() const;  // obs_dim, num_actions, hidden widths (then a dueling tag)

  struct Impl;
  std::unique_ptr<Impl> impl_;
  int obs_dim_, num_actions_;
};

// Sets LibTorch's intra-op thread count (process-wide).
void set_torch_threads(int threads);

}  // namespace sarad::rl
