#include "rl/replay_buffer.h"

#include <algorithm>
#include <stdexcept>

#include "base/binary_io.h"

namespace sarad::rl {

ReplayBuffer::ReplayBuffer(int capacity, int obs_dim)
    : capacity_(capacity),
      obs_dim_(obs_dim),
      obs_(static_cast<size_t>(capacity) * obs_dim),
      next_obs_(static_cast<size_t>(capacity) * obs_dim),
      reward_(capacity),
      action_(capacity),
      terminated_(capacity),
      source_(capacity),
      steps_(capacity) {
  if (capacity < 1 || obs_dim < 1) throw std::invalid_argument("ReplayBuffer: capacity and obs_dim must be >= 1");
}

int ReplayBuffer::add(const float* obs, int action, float reward, const float* next_obs, bool terminated,
                      ActionSource source, int steps) {
  if (steps < 1 || steps > 255) throw std::invalid_argument("ReplayBuffer::add: steps must be in [1, 255]");
  const int index = next_;
  const size_t at = static_cast<size_t>(next_) * obs_dim_;
  std::copy(obs, obs + obs_dim_, obs_.begin() + at);
  std::copy(next_obs, next_obs + obs_dim_, next_obs_.begin() + at);
  action_[next_] = action;
  reward_[next_] = reward;
  terminated_[next_] = terminated;
  source_[next_] = static_cast<uint8_t>(source);
  steps_[next_] = static_cast<uint8_t>(steps);
  next_ = (next_ + 1) % capacity_;
  size_ = std::min(size_ + 1, capacity_);
  return index;
}

void ReplayBuffer::gather(const std::vector<int>& indices, Batch* out) const {
  const int n = static_cast<int>(indices.size());
  out->size = n;
  out->obs_dim = obs_dim_;
  out->obs.resize(static_cast<size_t>(n) * obs_dim_);
  out->next_obs.resize(static_cast<size_t>(n) * obs_dim_);
  out->action.resize(n);
  out->reward.resize(n);
  out->terminated.resize(n);
  out->steps.resize(n);
  out->expert.resize(n);
  out->weight.clear();
  for (int k = 0; k < n; ++k) {
    const int i = indices[k];
    const size_t from = static_cast<size_t>(i) * obs_dim_, to = static_cast<size_t>(k) * obs_dim_;
    std::copy(obs_.begin() + from, obs_.begin() + from + obs_dim_, out->obs.begin() + to);
    std::copy(next_obs_.begin() + from, next_obs_.begin() + from + obs_dim_, out->next_obs.begin() + to);
    out->action[k] = action_[i];
    out->reward[k] = reward_[i];
    out->terminated[k] = terminated_[i];
    out->steps[k] = steps_[i];
    out->expert[k] = is_expert(static_cast<ActionSource>(source_[i])) ? 1.0f : 0.0f;
  }
}

void append_rows(const Batch& rows, Batch* to) {
  const auto append = [](auto& into, const auto& from) { into.insert(into.end(), from.begin(), from.end()); };
  append(to->obs, rows.obs);
  append(to->next_obs, rows.next_obs);
  append(to->action, rows.action);
  append(to->reward, rows.reward);
  append(to->terminated, rows.terminated);
  append(to->steps, rows.steps);
  append(to->expert, rows.expert);
  if (!to->weight.empty()) to->weight.resize(to->weight.size() + static_cast<size_t>(rows.size), 1.0f);
  to->size += rows.size;
}

void ReplayBuffer::sample(int batch_size, std::mt19937_64* rng, Batch* out) const {
  std::uniform_int_distribution<int> pick(0, size_ - 1);
  std::vector<int> indices(batch_size);
  for (int& i : indices) i = pick(*rng);
  gather(indices, out);
}

bool ReplayBuffer::sample_from(ActionSource source, int batch_size, std::mt19937_64* rng, Batch* out) const {
  if (size_ == 0) return false;
  const uint8_t wanted = static_cast<uint8_t>(source);
  std::uniform_int_distribution<int> pick(0, size_ - 1);
  std::vector<int> indices;
  indices.reserve(batch_size);
  // rejection sampling while the source is common; a scan when it is rare
  for (int tries = 0; tries < 16 * batch_size && static_cast<int>(indices.size()) < batch_size; ++tries) {
    const int i = pick(*rng);
    if (source_[i] == wanted) indices.push_back(i);
  }
  if (static_cast<int>(indices.size()) < batch_size) {
    std::vector<int> pool;
    for (int i = 0; i < size_; ++i) {
      if (source_[i] == wanted) pool.push_back(i);
    }
    if (pool.empty()) return false;
    std::uniform_int_distribution<size_t> from_pool(0, pool.size() - 1);
    while (static_cast<int>(indices.size()) < batch_size) indices.push_back(pool[from_pool(*rng)]);
  }
  gather(indices, out);
  return true;
}

void ReplayBuffer::save(std::ostream& out) const {
  write_pod<int32_t>(out, capacity_);
  write_pod<int32_t>(out, obs_dim_);
  write_pod<int32_t>(out, size_);
  write_pod<int32_t>(out, next_);
  write_vector(out, obs_);
  write_vector(out, next_obs_);
  write_vector(out, reward_);
  write_vector(out, action_);
  write_vector(out, terminated_);
  write_vector(out, source_);
  write_vector(out, steps_);
}

void ReplayBuffer::load(std::istream& in) {
  const int capacity = read_pod<int32_t>(in), obs_dim = read_pod<int32_t>(in);
  if (capacity != capacity_ || obs_dim != obs_dim_) throw CorruptData("replay buffer of another shape");
  size_ = read_pod<int32_t>(in);
  next_ = read_pod<int32_t>(in);
  if (size_ < 0 || size_ > capacity_ || next_ < 0 || next_ >= capacity_) throw CorruptData("replay buffer counters");
  const uint64_t cells = static_cast<uint64_t>(capacity_) * obs_dim_;
  obs_ = read_vector<float>(in, cells);
  next_obs_ = read_vector<float>(in, cells);
  reward_ = read_vector<float>(in, capacity_);
  action_ = read_vector<int32_t>(in, capacity_);
  terminated_ = read_vector<uint8_t>(in, capacity_);
  source_ = read_vector<uint8_t>(in, capacity_);
  steps_ = read_vector<uint8_t>(in, capacity_);
  if (obs_.size() != cells || next_obs_.size() != cells || reward_.size() != static_cast<size_t>(capacity_) ||
      action_.size() != static_cast<size_t>(capacity_) || terminated_.size() != static_cast<size_t>(capacity_) ||
      source_.size() != static_cast<size_t>(capacity_) || steps_.size() != static_cast<size_t>(capacity_))
    throw CorruptData("replay buffer arrays");
}

}  // namespace sarad::rl
