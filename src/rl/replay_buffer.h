// Replay buffer of transitions (s, a, r, s', terminated, source).
//
// A ring of fixed capacity; sampling draws indices uniformly with
// replacement from the filled part (as stable-baselines3 does). The action
// stored is the one executed, whoever chose it.
#pragma once

#include <cstdint>
#include <istream>
#include <ostream>
#include <random>
#include <vector>

#include "base/action_source.h"

namespace sarad::rl {

// Who chose an action.
using sarad::ActionSource;  // base/action_source.h: who chose a stored action

struct Batch {
  int size = 0;
  int obs_dim = 0;
  std::vector<float> obs;       // size x obs_dim
  std::vector<float> next_obs;  // size x obs_dim
  std::vector<int64_t> action;
  std::vector<float> reward;
  std::vector<float> terminated;  // 1 when s' is terminal (no bootstrap)
};

class ReplayBuffer {
 public:
  ReplayBuffer(int capacity, int obs_dim);

  void add(const float* obs, int action, float reward, const float* next_obs, bool terminated, ActionSource source);
  int size() const { return size_; }
  int capacity() const { return capacity_; }
  int obs_dim() const { return obs_dim_; }

  // `batch_size` transitions drawn uniformly; REQUIRES size() > 0.
  void sample(int batch_size, std::mt19937_64* rng, Batch* out) const;
  // Like sample(), but only among transitions whose action came from
  // `source`; returns false when there are none.
  bool sample_from(ActionSource source, int batch_size, std::mt19937_64* rng, Batch* out) const;

  // Raw access for the discriminator and tests.
  const float* obs_at(int i) const { return &obs_[static_cast<size_t>(i) * obs_dim_]; }
  int action_at(int i) const { return action_[i]; }
  float reward_at(int i) const { return reward_[i]; }
  bool terminated_at(int i) const { return terminated_[i] != 0; }
  ActionSource source_at(int i) const { return static_cast<ActionSource>(source_[i]); }

  void save(std::ostream& out) const;
  // Throws CorruptData on a malformed stream or another shape.
  void load(std::istream& in);

 private:
  void fill(const std::vector<int>& indices, Batch* out) const;

  int capacity_, obs_dim_;
  int size_ = 0, next_ = 0;
  std::vector<float> obs_, next_obs_, reward_;
  std::vector<int32_t> action_;
  std::vector<uint8_t> terminated_, source_;
};

}  // namespace sarad::rl
