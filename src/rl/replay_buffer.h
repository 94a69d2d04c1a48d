// Replay buffer of transitions (s, a, r, s', terminated, source, steps).
//
// A ring of fixed capacity; sampling draws indices uniformly with
// replacement from the filled part (as stable-baselines3 does), or takes
// the indices a prioritized sampler drew (gather). The action stored is the
// one executed, whoever chose it. An n-step transition (rl/n_step.h) sums
// `steps` discounted rewards and s' is `steps` steps on.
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
  std::vector<int32_t> steps;     // env steps from s to s': the target discounts by gamma^steps
  std::vector<float> expert;      // 1 where the expert side chose the action (base/action_source.h)
  std::vector<float> weight;      // importance weights of prioritized replay; empty: all 1
};

// Appends `rows` to `to` (same obs_dim); when `to` carries importance
// weights, each appended row weighs 1.
void append_rows(const Batch& rows, Batch* to);

class ReplayBuffer {
 public:
  ReplayBuffer(int capacity, int obs_dim);

  // Stores a transition over `steps` env steps; returns its index.
  int add(const float* obs, int action, float reward, const float* next_obs, bool terminated, ActionSource source,
          int steps = 1);
  int size() const { return size_; }
  int capacity() const { return capacity_; }
  int obs_dim() const { return obs_dim_; }

  // `batch_size` transitions drawn uniformly; REQUIRES size() > 0.
  void sample(int batch_size, std::mt19937_64* rng, Batch* out) const;
  // Like sample(), but only among transitions whose action came from
  // `source`; returns false when there are none.
  bool sample_from(ActionSource source, int batch_size, std::mt19937_64* rng, Batch* out) const;
  // The transitions at `indices` (each < size()), in order; `weight` is left empty.
  void gather(const std::vector<int>& indices, Batch* out) const;

  // Raw access for the discriminator and tests.
  const float* obs_at(int i) const { return &obs_[static_cast<size_t>(i) * obs_dim_]; }
  int action_at(int i) const { return action_[i]; }
  float reward_at(int i) const { return reward_[i]; }
  bool terminated_at(int i) const { return terminated_[i] != 0; }
  int steps_at(int i) const { return steps_[i]; }
  ActionSource source_at(int i) const { return static_cast<ActionSource>(source_[i]); }

  void save(std::ostream& out) const;
  // Throws CorruptData on a malformed stream or another shape.
  void load(std::istream& in);

 private:
  int capacity_, obs_dim_;
  int size_ = 0, next_ = 0;
  std::vector<float> obs_, next_obs_, reward_;
  std::vector<int32_t> action_;
  std::vector<uint8_t> terminated_, source_, steps_;
};

}  // namespace sarad::rl
