#include "rl/rollout.h"

#include <algorithm>
#include <stdexcept>

#include "base/binary_io.h"

namespace sarad::rl {

RolloutBuffer::RolloutBuffer(int n_steps, int n_envs, int obs_dim)
    : n_steps_(n_steps), n_envs_(n_envs), obs_dim_(obs_dim) {
  if (n_steps < 1 || n_envs < 1 || obs_dim < 1) throw std::invalid_argument("RolloutBuffer: sizes must be >= 1");
  const size_t rows = static_cast<size_t>(size());
  obs_.resize(rows * obs_dim);
  final_obs_.resize(rows * obs_dim);
  last_obs_.resize(static_cast<size_t>(n_envs) * obs_dim);
  log_probs_.resize(rows);
  values_.resize(rows);
  rewards_.resize(rows);
  advantages_.resize(rows);
  returns_.resize(rows);
  actions_.resize(rows);
  done_.resize(rows);
  truncated_.resize(rows);
}

void RolloutBuffer::add_round(const float* obs, const int* actions, const float* log_probs, const float* values) {
  if (rounds_ >= n_steps_ || (rounds_ > 0 && outcomes_ < n_envs_))
    throw std::logic_error("RolloutBuffer::add_round: the rollout is full or the last round incomplete");
  const size_t first = static_cast<size_t>(rounds_) * n_envs_;
  std::copy(obs, obs + static_cast<size_t>(n_envs_) * obs_dim_, obs_.begin() + first * obs_dim_);
  for (int e = 0; e < n_envs_; ++e) actions_[first + e] = actions[e];
  std::copy(log_probs, log_probs + n_envs_, log_probs_.begin() + first);
  std::copy(values, values + n_envs_, values_.begin() + first);
  ++rounds_;
  outcomes_ = 0;
}

void RolloutBuffer::add_outcome(int env, float reward, bool terminated, bool truncated, const float* next_obs) {
  if (rounds_ == 0 || outcomes_ >= n_envs_) throw std::logic_error("RolloutBuffer::add_outcome: no round awaits it");
  const size_t row = static_cast<size_t>(rounds_ - 1) * n_envs_ + env;
  rewards_[row] = reward;
  done_[row] = terminated || truncated;
  truncated_[row] = truncated && !terminated;
  if (truncated_[row]) std::copy(next_obs, next_obs + obs_dim_, final_obs_.begin() + row * obs_dim_);
  std::copy(next_obs, next_obs + obs_dim_, last_obs_.begin() + static_cast<size_t>(env) * obs_dim_);
  ++outcomes_;
}

std::vector<float> RolloutBuffer::bootstrap_observations() const {
  std::vector<float> out;
  for (size_t row = 0; row < truncated_.size(); ++row) {
    if (truncated_[row]) out.insert(out.end(), final_obs_.begin() + row * obs_dim_, final_obs_.begin() + (row + 1) * obs_dim_);
  }
  out.insert(out.end(), last_obs_.begin(), last_obs_.end());
  return out;
}

void RolloutBuffer::finish(const std::vector<float>& bootstrap_values, double gamma, double gae_lambda) {
  if (!full()) throw std::logic_error("RolloutBuffer::finish: the rollout is not full");
  // the truncated steps' bootstrap: r += gamma * V(final observation)
  size_t next = 0;
  for (size_t row = 0; row < truncated_.size(); ++row) {
    if (truncated_[row]) rewards_[row] += static_cast<float>(gamma * bootstrap_values.at(next++));
  }
  if (bootstrap_values.size() != next + static_cast<size_t>(n_envs_))
    throw std::logic_error("RolloutBuffer::finish: one value per bootstrap observation expected");
  const float* last_values = bootstrap_values.data() + next;
  // GAE backwards per env: delta_t = r_t + gamma V(s_{t+1}) (1 - done_t) - V(s_t),
  // A_t = delta_t + gamma lambda (1 - done_t) A_{t+1}
  for (int e = 0; e < n_envs_; ++e) {
    double gae = 0;
    for (int t = n_steps_ - 1; t >= 0; --t) {
      const size_t row = static_cast<size_t>(t) * n_envs_ + e;
      const double next_value = t == n_steps_ - 1 ? last_values[e] : values_[row + n_envs_];
      const double not_done = done_[row] ? 0.0 : 1.0;
      const double delta = rewards_[row] + gamma * next_value * not_done - values_[row];
      gae = delta + gamma * gae_lambda * not_done * gae;
      advantages_[row] = static_cast<float>(gae);
      returns_[row] = static_cast<float>(gae + values_[row]);
    }
  }
}

void RolloutBuffer::clear() {
  rounds_ = 0;
  outcomes_ = 0;
}

// Only the filled rounds are written (a rollout in progress at a checkpoint).
void RolloutBuffer::save(std::ostream& out) const {
  write_pod<int32_t>(out, n_steps_);
  write_pod<int32_t>(out, n_envs_);
  write_pod<int32_t>(out, obs_dim_);
  write_pod<int32_t>(out, rounds_);
  write_pod<int32_t>(out, outcomes_);
  const size_t rows = static_cast<size_t>(rounds_) * n_envs_;
  const auto head = [rows](const auto& v, size_t width) {
    using T = typename std::decay_t<decltype(v)>::value_type;
    return std::vector<T>(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(rows * width));
  };
  write_vector(out, head(obs_, obs_dim_));
  write_vector(out, head(final_obs_, obs_dim_));
  write_vector(out, head(actions_, 1));
  write_vector(out, head(log_probs_, 1));
  write_vector(out, head(values_, 1));
  write_vector(out, head(rewards_, 1));
  write_vector(out, head(done_, 1));
  write_vector(out, head(truncated_, 1));
  write_vector(out, last_obs_);
}

void RolloutBuffer::load(std::istream& in) {
  if (read_pod<int32_t>(in) != n_steps_ || read_pod<int32_t>(in) != n_envs_ || read_pod<int32_t>(in) != obs_dim_)
    throw CorruptData("a rollout of another shape (n_steps, n_envs, observation size)");
  const int rounds = read_pod<int32_t>(in), outcomes = read_pod<int32_t>(in);
  if (rounds < 0 || rounds > n_steps_ || outcomes < 0 || outcomes > n_envs_) throw CorruptData("implausible rollout position");
  const size_t rows = static_cast<size_t>(rounds) * n_envs_;
  const auto into = [rows, &in](auto* v, size_t width) {
    using T = typename std::decay_t<decltype(*v)>::value_type;
    const std::vector<T> head = read_vector<T>(in, rows * width);
    if (head.size() != rows * width) throw CorruptData("truncated rollout");
    std::copy(head.begin(), head.end(), v->begin());
  };
  into(&obs_, obs_dim_);
  into(&final_obs_, obs_dim_);
  into(&actions_, 1);
  into(&log_probs_, 1);
  into(&values_, 1);
  into(&rewards_, 1);
  into(&done_, 1);
  into(&truncated_, 1);
  const std::vector<float> last = read_vector<float>(in, last_obs_.size());
  if (last.size() != last_obs_.size()) throw CorruptData("truncated rollout");
  last_obs_ = last;
  rounds_ = rounds;
  outcomes_ = outcomes;
}

}  // namespace sarad::rl
