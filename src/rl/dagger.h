// DAgger (Ross, Gordon and Bagnell 2011) as a learner (rl/algorithm.h): a
// student network imitates a teacher that labels every state the run
// visits, also those the student drove into.
//
// Each round, env by env, the teacher drives with probability beta (the
// choice kExpert; beta falls linearly from beta_start to beta_end over the
// first beta_fraction of the run, the imitation library's
// LinearBetaSchedule), else the student's argmax does (kAgent); either way
// the choice asks the caller for the teacher's label of the observation
// (Choice::label), which comes back as Transition::teacher_action. The
// labelled states aggregate in a buffer of buffer_size (the oldest
// overwritten). Once learning_starts labels are in, every train_freq env
// steps gradient_steps minibatches of batch_size rows lower the
// cross-entropy between the student's policy and the labels (Adam), plus,
// with regret_weight > 0, that weight times the student's expected regret
// under the teacher's action values, sum_a pi(a) (max_b Q(b) - Q(a)):
// cost-sensitive imitation after AggreVaTe (Ross and Bagnell 2014), which
// learns from the teacher's cost-to-go how much each wrong action costs, so
// that the rare fatal ones weigh more than the many harmless ones. It needs
// a teacher with values (Transition::teacher_values: the planner).
// LibTorch stays behind this header.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "base/key_table.h"
#include "rl/algorithm.h"

namespace sarad::rl {

struct DaggerOptions {
  double beta_start = 1.0;     // share of steps the teacher drives at the start
  double beta_end = 0.0;       // ... from the end of the schedule on
  double beta_fraction = 0.2;  // of the run's env steps over which beta falls linearly
  int buffer_size = 1000000;   // labelled states kept
  int learning_starts = 1000;  // labels before the first update
  int train_freq = 1000;       // env steps between updates
  int gradient_steps = 100;    // minibatches per update
  int batch_size = 256;        // rows per minibatch
  double learning_rate = 1e-3; // Adam
  std::vector<int> net_arch = {256, 256};  // hidden widths (ReLU)
  double regret_weight = 0;    // of the expected-regret term (0: plain DAgger)
};

// The options' [dagger] keys (the imitation library's names where it has them).
inline const KeyTable<DaggerOptions>& dagger_keys() {
  using D = DaggerOptions;
  static const KeyTable<D> keys = {
      real_key<D>("beta_start", [](auto& d) -> auto& { return d.beta_start; }, Range::kUnit, "0.5", "DAgger: share of steps the teacher drives at the start"),
      real_key<D>("beta_end", [](auto& d) -> auto& { return d.beta_end; }, Range::kUnit, "0.1", "DAgger: ... from the end of its schedule on"),
      real_key<D>("beta_fraction", [](auto& d) -> auto& { return d.beta_fraction; }, Range::kUnit, "0.5", "DAgger: share of the run over which beta falls linearly"),
      whole_key<D>("buffer_size", [](auto& d) -> auto& { return d.buffer_size; }, 1, kKeyMaxInt, "200000", "DAgger: labelled states kept (the oldest overwritten)"),
      whole_key<D>("learning_starts", [](auto& d) -> auto& { return d.learning_starts; }, 0, kKeyMaxInt, "5000", "DAgger: labels before the first update"),
      whole_key<D>("train_freq", [](auto& d) -> auto& { return d.train_freq; }, 1, kKeyMaxInt, "500", "DAgger: env steps between updates"),
      whole_key<D>("gradient_steps", [](auto& d) -> auto& { return d.gradient_steps; }, 1, kKeyMaxInt, "50", "DAgger: minibatches per update"),
      whole_key<D>("batch_size", [](auto& d) -> auto& { return d.batch_size; }, 1, kKeyMaxInt, "128", "DAgger: rows per minibatch"),
      real_key<D>("learning_rate", [](auto& d) -> auto& { return d.learning_rate; }, Range::kPositive, "3e-4", "DAgger: Adam's learning rate"),
      widths_key<D>("net_arch", [](auto& d) -> auto& { return d.net_arch; }, "[64, 64]", "DAgger: hidden layer widths (ReLU) of the student"),
      real_key<D>("regret_weight", [](auto& d) -> auto& { return d.regret_weight; }, Range::kNonNegative, "1.0", "DAgger: weight of the student's expected regret under the teacher's action values, added to the cross-entropy (needs [expert] kind = \"planner\")"),
  };
  return keys;
}

// What the student learned, for summary.json and the evidence of the issue:
// how often it already agrees with its teacher.
struct DaggerStats {
  int64_t labels = 0;          // labelled states observed (all kept up to buffer_size)
  int64_t teacher_steps = 0;   // steps the teacher drove
  int64_t updates = 0;         // update phases
  double loss = 0;             // mean cross-entropy over the last phase's minibatches
  // share of the last phase's minibatch rows whose student argmax equals the label
  double agreement = 0;
  // share of the labels since the last phase the student would have chosen
  // itself (its argmax when acting), over the steps it drove
  double on_policy_agreement = 0;
};

// The beta of env step `step` (0-based) of a run of `total_steps`.
double dagger_beta(const DaggerOptions& options, int64_t step, int64_t total_steps);

class DaggerLearner : public Algorithm {
 public:
  // The network from `torch_seed`, the teacher draws and minibatches from
  // `sample_seed`. Throws std::invalid_argument on options out of range.
  DaggerLearner(const DaggerOptions& options, int obs_dim, int num_actions, int64_t total_steps, uint64_t torch_seed,
                uint64_t sample_seed);
  ~DaggerLearner() override;

  void act(const float* obs, int n, int64_t first_step, Choice* out) override;
  // Keeps (obs, teacher_action) when the transition carries a label, and the
  // regrets of its teacher_values with regret_weight > 0 (std::invalid_argument
  // when they are missing).
  void observe(const Transition& t) override;
  int update(int64_t step) override;
  // The student's argmax (lowest index on ties).
  int greedy_action(const float* obs) const override;
  void save(Sections* sections) const override;
  void load(const Sections& sections) override;
  std::string summary_json() const override;

  const DaggerStats& stats() const { return stats_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  const DaggerOptions options_;
  const int obs_dim_, num_actions_;
  const int64_t total_steps_;
  std::mt19937_64 rng_;
  DaggerStats stats_;
  std::vector<float> obs_;      // buffer_size x obs_dim, a ring
  std::vector<uint8_t> label_;  // per slot
  std::vector<float> regret_;   // buffer_size x num_actions: max value - value, per slot (regret_weight > 0 only)
  int64_t written_ = 0;         // labels written in all (the ring's next slot: written_ % buffer_size)
  int64_t next_update_ = 0;     // env step of the next update
  std::vector<int> student_action_;  // per env of the round: the student's argmax
  int64_t own_labels_ = 0, own_agreements_ = 0;  // student-driven labels since the last phase, and its agreements
};

}  // namespace sarad::rl
