// The attention discriminator D(s, a) and its imitation reward.
//
// State as 4 channels (x, y, vx, vy) over the vehicle rows ->
// Conv1d(4->32, k3) ReLU -> Conv1d(32->32, k3) ReLU -> squeeze-and-excitation
// (mean over rows, 32 -> 8 -> 32, ReLU then sigmoid, channel re-weighting)
// -> flatten, concat one-hot action -> FC 256 ReLU -> FC 1 -> sigmoid.
// Trained with binary cross-entropy: expert pairs 1, agent pairs 0.
// R_imit = -log(1 - D(s, a) + eta). LibTorch stays behind the pimpl.
// Not thread-safe; a Discriminator and a DqnAgent may train on two threads at once.
#pragma once

#include <cstdint>
#include <istream>
#include <memory>
#include <ostream>
#include <vector>

#include "base/key_table.h"

namespace sarad::imitation {

struct DiscriminatorOptions {
  double learning_rate = 1e-4;  // Adam
  double eta = 1e-8;            // keeps the log finite when D -> 1
};

// The options' [agent] keys.
inline const KeyTable<DiscriminatorOptions>& discriminator_keys() {
  using D = DiscriminatorOptions;
  static const KeyTable<D> keys = {
      real_key<D>("eta", [](auto& d) -> auto& { return d.eta; }, Range::kPositive, "1e-6", "keeps -log(1 - D + eta) finite"),
      real_key<D>("discriminator_lr", [](auto& d) -> auto& { return d.learning_rate; }, Range::kPositive, "3e-4", "Adam's learning rate of the discriminator"),
  };
  return keys;
}

// n state-action pairs: obs is n x rows x channels, row-major.
struct Pairs {
  const float* obs = nullptr;
  const int64_t* actions = nullptr;
  int n = 0;
};

struct DiscriminatorStats {
  double loss = 0;
  double accuracy = 0;  // share of the pairs classified right (D > 0.5 for expert)
};

class Discriminator {
 public:
  // `rows` vehicle rows of `channels` features (row-major observations).
  // REQUIRES: rows >= 5 (two width-3 convolutions).
  Discriminator(const DiscriminatorOptions& options, int rows, int channels, int num_actions, uint64_t seed);
  ~Discriminator();
  Discriminator(const Discriminator&) = delete;
  Discriminator& operator=(const Discriminator&) = delete;

  // D(s, a) for the pairs.
  std::vector<float> probability(const Pairs& pairs) const;
  // -log(1 - D(s, a) + eta) for the pairs, without gradient.
  std::vector<float> imitation_reward(const Pairs& pairs) const;
  // One Adam step of the BCE loss on expert pairs (label 1) and agent pairs (label 0).
  DiscriminatorStats train_step(const Pairs& expert, const Pairs& agent);
  // The SE block's channel weights (n x 32, each in (0, 1)) for n states.
  std::vector<float> attention_weights(const float* obs, int n) const;

  void save(std::ostream& out) const;
  // Throws CorruptData when the stream does not hold this shape.
  void load(std::istream& in);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int rows_, channels_, num_actions_;
};

// The imitation reward of one probability: -log(1 - d + eta).
double imitation_reward(double d, double eta);

}  // namespace sarad::imitation
