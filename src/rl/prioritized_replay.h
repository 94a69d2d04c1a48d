// Proportional prioritized replay (Schaul et al. 2016) over the indices of a
// ReplayBuffer.
//
// Transition i is drawn with probability P(i) = q_i / sum_k q_k, where
// q_i = (|td error| + epsilon)^alpha from its last update; a new transition
// gets the largest priority seen so far, so each is replayed at least once
// soon. A draw takes one index from each of batch_size equal strata of the
// priority mass, and weighs it by w_i = (N P(i))^-beta / max_k (N P(k))^-beta
// (N: the buffer's size), which undoes the bias of the non-uniform draw as
// beta reaches 1. Sums live in a sum tree (and minima in a min tree) whose
// every node is recomputed from its children, so a tree rebuilt from its
// leaves (a checkpoint) equals the original bit for bit.
#pragma once

#include <cstdint>
#include <istream>
#include <ostream>
#include <random>
#include <vector>

#include "base/key_table.h"

namespace sarad::rl {

struct PrioritizedReplayOptions {
  double alpha = 0.6;     // how much the priorities count (0: uniform)
  double beta0 = 0.4;     // importance-weight exponent at the run's start, annealed to 1 at its end
  double epsilon = 1e-6;  // keeps a transition with zero error drawable
};

// The options' [agent] keys (epsilon is fixed).
inline const KeyTable<PrioritizedReplayOptions>& prioritized_replay_keys() {
  using P = PrioritizedReplayOptions;
  static const KeyTable<P> keys = {
      real_key<P>("priority_alpha", [](auto& p) -> auto& { return p.alpha; }, Range::kUnit, "0.7", "prioritized replay: how much priorities count (0: uniform)"),
      real_key<P>("priority_beta0", [](auto& p) -> auto& { return p.beta0; }, Range::kUnit, "0.5", "prioritized replay: importance-weight exponent at the start, annealed to 1"),
  };
  return keys;
}

class PrioritizedReplay {
 public:
  // Throws std::invalid_argument when capacity < 1 or an option is out of range.
  PrioritizedReplay(int capacity, PrioritizedReplayOptions options);

  // The buffer (re)wrote `index`: it gets the largest priority seen so far.
  void added(int index);
  // `batch_size` indices among the first `size` (> 0) and their importance
  // weights at exponent `beta`.
  void sample(int batch_size, int size, double beta, std::mt19937_64* rng, std::vector<int>* indices,
              std::vector<float>* weights) const;
  // New priorities from the rows' |td error| (a repeated index: the last wins).
  void update(const std::vector<int>& indices, const std::vector<float>& td_errors);

  // P(index): its share of the priority mass.
  double probability(int index) const;
  // beta at env step `step` of `total_steps`: linear from beta0 to 1.
  double beta_at(int64_t step, int64_t total_steps) const;

  void save(std::ostream& out) const;
  // Throws CorruptData on a malformed stream or another capacity.
  void load(std::istream& in);

 private:
  void set(int index, double priority);  // priority: q_i, already raised to alpha
  void rebuild();

  PrioritizedReplayOptions options_;
  int capacity_, leaves_;
  std::vector<double> sum_, min_;  // heap layout: node k's children are 2k and 2k + 1; leaves from leaves_
  double max_error_ = 1.0;         // the largest |td error| + epsilon seen
};

}  // namespace sarad::rl
