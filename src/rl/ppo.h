// PPO (Schulman et al. 2017) as a learner (rl/algorithm.h), after
// stable-baselines3's PPO: its hyper-parameter names and defaults, its
// actor-critic MLP (tanh, orthogonal init), the clipped surrogate, optional
// value clipping, GAE over a rollout of n_steps rounds of n_envs envs
// (rl/rollout.h), truncation bootstrapped with V(final observation).
//
// Each round's actions are sampled from the policy in one batched forward
// pass (which also gives the values); once the rollout is full, n_epochs
// passes of minibatches of batch_size rows train on it, and it starts over.
// The shield, when one screens, is part of the env for PPO: the rollout
// keeps the action the policy sampled, not its replacement.
//
// With bc_coef > 0 PPO also learns from a teacher (behaviour cloning beside
// the surrogate, as in DAPG or "PPO + BC" of Rajeswaran et al. 2018 and
// Nair et al. 2018): each round asks the caller for the teacher's label of
// every observation (Choice::label, as DAgger does), and each minibatch adds
// bc_coef times the cross-entropy between the policy and those labels
// (bc_label_coef for the rows labelled bc_label); the linear schedule takes
// bc_coef to bc_coef_final over the run, and bc_label_coef in proportion.
// LibTorch stays behind this header.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <vector>

#include "base/key_table.h"
#include "rl/algorithm.h"
#include "rl/rollout.h"

namespace sarad::rl {

struct PpoOptions {
  int n_steps = 2048;        // rounds per rollout: env steps per env between updates
  int batch_size = 64;       // minibatch rows; divides n_steps * n_envs
  int n_epochs = 10;         // passes over a rollout
  double gamma = 0.99;       // discount
  double gae_lambda = 0.95;  // GAE's bias-variance trade-off
  double clip_range = 0.2;   // the surrogate's ratio stays within 1 +- this
  // The value prediction stays within this of the rollout's value (in
  // reward units); unset: no value clipping (SB3's None).
  std::optional<double> clip_range_vf;
  double ent_coef = 0.0;        // weight of the entropy bonus
  double vf_coef = 0.5;         // weight of the value loss
  double max_grad_norm = 0.5;   // gradient-norm clip
  double learning_rate = 3e-4;  // Adam (eps 1e-5, as SB3)
  // The learning rate falls linearly to 0 over the run (SB3's
  // progress_remaining schedule); false: constant.
  bool linear_schedule = false;
  bool normalize_advantage = true;  // per minibatch: (A - mean) / (std + 1e-8)
  std::vector<int> net_arch = {64, 64};  // hidden widths (tanh)
  // One trunk of net_arch under both heads; false: a policy and a value MLP
  // of net_arch each (SB3's default).
  bool shared_network = false;
  // Weight of the cross-entropy between the policy and the teacher's label
  // of each rollout state (0: plain PPO, no teacher asked).
  double bc_coef = 0.0;
  bool bc_linear_schedule = false;  // bc_coef falls linearly to bc_coef_final over the run; false: constant
  double bc_coef_final = 0.0;       // the linear schedule's end
  // Rows whose teacher label is bc_label weigh bc_label_coef instead of
  // bc_coef (e.g. the teacher's braking, DiscreteMetaAction's SLOWER = 4,
  // kept strong while the rest is loosened); unset: every row bc_coef. The
  // schedule scales both by the same factor.
  std::optional<int64_t> bc_label;
  double bc_label_coef = 0.0;
};

// The options' [algorithm] keys (stable-baselines3's names).
inline const KeyTable<PpoOptions>& ppo_keys() {
  using P = PpoOptions;
  static const KeyTable<P> keys = {
      whole_key<P>("n_steps", [](auto& p) -> auto& { return p.n_steps; }, 1, kKeyMaxInt, "128", "PPO: rounds per rollout (env steps per env between updates)"),
      whole_key<P>("batch_size", [](auto& p) -> auto& { return p.batch_size; }, 1, kKeyMaxInt, "32", "PPO: minibatch rows; must divide n_steps * n_envs"),
      whole_key<P>("n_epochs", [](auto& p) -> auto& { return p.n_epochs; }, 1, 1024, "4", "PPO: passes over each rollout"),
      real_key<P>("gamma", [](auto& p) -> auto& { return p.gamma; }, Range::kUnit, "0.9", "PPO: discount"),
      real_key<P>("gae_lambda", [](auto& p) -> auto& { return p.gae_lambda; }, Range::kUnit, "0.9", "PPO: GAE's lambda"),
      real_key<P>("clip_range", [](auto& p) -> auto& { return p.clip_range; }, Range::kPositive, "0.1", "PPO: the probability ratio is clipped to 1 +- this"),
      real_key<P>("clip_range_vf", [](auto& p) -> auto& { return p.clip_range_vf; }, Range::kPositive, "0.2",
                  "PPO: the value prediction stays within this of the rollout's [reward units]; unset: no value clipping"),
      real_key<P>("ent_coef", [](auto& p) -> auto& { return p.ent_coef; }, Range::kAny, "0.01", "PPO: weight of the entropy bonus"),
      real_key<P>("vf_coef", [](auto& p) -> auto& { return p.vf_coef; }, Range::kAny, "1.0", "PPO: weight of the value loss"),
      real_key<P>("max_grad_norm", [](auto& p) -> auto& { return p.max_grad_norm; }, Range::kPositive, "1.0", "PPO: gradient-norm clip"),
      real_key<P>("learning_rate", [](auto& p) -> auto& { return p.learning_rate; }, Range::kPositive, "5e-4", "PPO: Adam's learning rate (at the start with the linear schedule)"),
      named_key<P>("learning_rate_schedule", [](auto& p) -> auto& { return p.linear_schedule; }, Names<bool>{{"constant", false}, {"linear", true}}, "'linear'",
                   "PPO: \"constant\", or \"linear\": falls to 0 over run.total_timesteps (SB3's progress_remaining)"),
      flag_key<P>("normalize_advantage", [](auto& p) -> auto& { return p.normalize_advantage; }, "PPO: advantages normalized per minibatch"),
      widths_key<P>("net_arch", [](auto& p) -> auto& { return p.net_arch; }, "[256, 256]", "PPO: hidden layer widths (tanh) of the policy and of the value network"),
      flag_key<P>("shared_network", [](auto& p) -> auto& { return p.shared_network; }, "PPO: one net_arch trunk under the policy and value heads (false: two networks)"),
      real_key<P>("bc_coef", [](auto& p) -> auto& { return p.bc_coef; }, Range::kNonNegative, "1.0",
                  "PPO: weight of the cross-entropy between the policy and the teacher's label of each rollout state (needs [expert] kind = \"rule\" or \"planner\"; 0: no teacher)"),
      named_key<P>("bc_coef_schedule", [](auto& p) -> auto& { return p.bc_linear_schedule; }, Names<bool>{{"constant", false}, {"linear", true}}, "'linear'",
                   "PPO: \"constant\", or \"linear\": bc_coef falls to bc_coef_final over run.total_timesteps"),
      real_key<P>("bc_coef_final", [](auto& p) -> auto& { return p.bc_coef_final; }, Range::kNonNegative, "0.5",
                  "PPO: where the linear schedule leaves bc_coef at the run's end"),
      whole_key<P>("bc_label", [](auto& p) -> auto& { return p.bc_label; }, 0, kKeyMaxInt, "4",
                   "PPO: rows whose teacher label is this action weigh bc_label_coef instead of bc_coef (4: DiscreteMetaAction's SLOWER); unset: none"),
      real_key<P>("bc_label_coef", [](auto& p) -> auto& { return p.bc_label_coef; }, Range::kNonNegative, "1.0",
                  "PPO: the cross-entropy weight of the rows labelled bc_label"),
  };
  return keys;
}

// Means over the minibatches of the last update (SB3's train/ log keys).
struct PpoStats {
  int64_t updates = 0;          // rollouts trained on so far
  double learning_rate = 0;     // of the last update
  double policy_loss = 0;       // -mean min(r A, clip(r) A)
  double value_loss = 0;        // mean (return - V)^2, V clipped when clip_range_vf is set
  double entropy_loss = 0;      // -mean entropy
  double clip_fraction = 0;     // share of rows whose ratio left 1 +- clip_range
  double approx_kl = 0;         // mean (r - 1) - log r
  double explained_variance = 0;  // of the rollout's returns by its values
  // With a teacher (bc_coef > 0):
  double bc_coef = 0;            // of the last update (after its schedule)
  double bc_loss = 0;            // mean cross-entropy to the teacher's labels
  // share of the last rollout's states whose greedy action (the policy's
  // argmax when it acted) was the teacher's label
  double teacher_agreement = 0;
};

// One minibatch's terms of the loss, on plain vectors (for tests; training
// computes the same on tensors): per row the new and old log-probability
// of the action, its advantage (normalized here when the options say so),
// the new and old value, the return and the policy's entropy.
struct PpoMinibatch {
  std::vector<float> log_prob, old_log_prob, advantage, value, old_value, returns, entropy;
};
struct PpoLoss {
  double total = 0;  // policy + ent_coef * entropy + vf_coef * value
  double policy = 0, value = 0, entropy = 0, clip_fraction = 0;
};
PpoLoss ppo_loss(const PpoMinibatch& batch, const PpoOptions& options);

class PpoLearner : public Algorithm {
 public:
  // The networks from `torch_seed`, action sampling and minibatch order
  // from `sample_seed`; `total_timesteps` sets the linear schedule's end.
  // Throws std::invalid_argument when batch_size does not divide
  // n_steps * n_envs.
  PpoLearner(const PpoOptions& options, int obs_dim, int num_actions, int n_envs, int64_t total_timesteps,
             uint64_t torch_seed, uint64_t sample_seed);
  ~PpoLearner() override;

  // REQUIRES: n = n_envs (PPO rounds step every env).
  void act(const float* obs, int n, int64_t first_step, Choice* out) override;
  void observe(const Transition& t) override;
  // Trains once the rollout is full; returns the minibatch steps taken.
  int update(int64_t step) override;
  // argmax of the policy's logits (lowest index on ties).
  int greedy_action(const float* obs) const override;
  void save(Sections* sections) const override;
  void load(const Sections& sections) override;
  std::string summary_json() const override;

  const PpoStats& stats() const { return stats_; }

 private:
  void train(int64_t step);

  struct Impl;
  std::unique_ptr<Impl> impl_;
  const PpoOptions options_;
  const int obs_dim_, num_actions_, n_envs_;
  const int64_t total_timesteps_;
  RolloutBuffer rollout_;
  std::mt19937_64 rng_;
  PpoStats stats_;
  std::vector<int> actions_;  // this round's
  std::vector<float> log_probs_, values_;
  std::vector<int> greedy_;              // this round's argmax per env (the teacher's agreement)
  std::vector<int64_t> teacher_labels_;  // per rollout row (bc_coef > 0), -1 until observed
  int64_t teacher_agreed_ = 0;           // rows of this rollout whose greedy action was the label
};

}  // namespace sarad::rl
