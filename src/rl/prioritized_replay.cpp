#include "rl/prioritized_replay.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "base/binary_io.h"

namespace sarad::rl {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

int leaves_for(int capacity) {
  int n = 1;
  while (n < capacity) n *= 2;
  return n;
}

}  // namespace

PrioritizedReplay::PrioritizedReplay(int capacity, PrioritizedReplayOptions options)
    : options_(options), capacity_(capacity), leaves_(leaves_for(std::max(capacity, 1))) {
  if (capacity < 1) throw std::invalid_argument("PrioritizedReplay: capacity must be >= 1");
  if (!(options.alpha >= 0) || !(options.beta0 >= 0 && options.beta0 <= 1) || !(options.epsilon > 0))
    throw std::invalid_argument("PrioritizedReplay: alpha >= 0, beta0 in [0, 1] and epsilon > 0 are required");
  sum_.assign(2 * static_cast<size_t>(leaves_), 0.0);
  min_.assign(2 * static_cast<size_t>(leaves_), kInfinity);
}

void PrioritizedReplay::set(int index, double priority) {
  size_t node = static_cast<size_t>(leaves_ + index);
  sum_[node] = priority;
  min_[node] = priority;
  for (node /= 2; node >= 1; node /= 2) {
    sum_[node] = sum_[2 * node] + sum_[2 * node + 1];
    min_[node] = std::min(min_[2 * node], min_[2 * node + 1]);
  }
}

void PrioritizedReplay::rebuild() {
  for (size_t node = static_cast<size_t>(leaves_) - 1; node >= 1; --node) {
    sum_[node] = sum_[2 * node] + sum_[2 * node + 1];
    min_[node] = std::min(min_[2 * node], min_[2 * node + 1]);
  }
}

void PrioritizedReplay::added(int index) { set(index, std::pow(max_error_, options_.alpha)); }

void PrioritizedReplay::update(const std::vector<int>& indices, const std::vector<float>& td_errors) {
  for (size_t k = 0; k < indices.size(); ++k) {
    const double error = std::abs(static_cast<double>(td_errors[k])) + options_.epsilon;
    max_error_ = std::max(max_error_, error);
    set(indices[k], std::pow(error, options_.alpha));
  }
}

double PrioritizedReplay::probability(int index) const {
  return sum_[static_cast<size_t>(leaves_ + index)] / sum_[1];
}

double PrioritizedReplay::beta_at(int64_t step, int64_t total_steps) const {
  const double progress = total_steps > 0 ? std::min(1.0, static_cast<double>(step) / static_cast<double>(total_steps)) : 1.0;
  return options_.beta0 + (1 - options_.beta0) * progress;
}

void PrioritizedReplay::sample(int batch_size, int size, double beta, std::mt19937_64* rng, std::vector<int>* indices,
                               std::vector<float>* weights) const {
  const double total = sum_[1];
  const double stratum = total / batch_size;
  // the largest weight belongs to the least likely transition
  const double max_weight = std::pow(size * (min_[1] / total), -beta);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  indices->resize(static_cast<size_t>(batch_size));
  weights->resize(static_cast<size_t>(batch_size));
  for (int k = 0; k < batch_size; ++k) {
    double mass = (k + uniform(*rng)) * stratum;
    size_t node = 1;
    while (node < static_cast<size_t>(leaves_)) {
      const size_t left = 2 * node;
      // rounding may leave `mass` past the total: never step into an empty subtree
      if (mass < sum_[left] || sum_[left + 1] <= 0) {
        node = left;
      } else {
        mass -= sum_[left];
        node = left + 1;
      }
    }
    const int index = static_cast<int>(node) - leaves_;
    (*indices)[k] = index;
    (*weights)[k] = static_cast<float>(std::pow(size * (sum_[node] / total), -beta) / max_weight);
  }
}

void PrioritizedReplay::save(std::ostream& out) const {
  write_pod<int32_t>(out, capacity_);
  write_pod(out, max_error_);
  write_vector(out, std::vector<double>(sum_.begin() + leaves_, sum_.begin() + leaves_ + capacity_));
}

void PrioritizedReplay::load(std::istream& in) {
  if (read_pod<int32_t>(in) != capacity_) throw CorruptData("prioritized replay of another capacity");
  max_error_ = read_pod<double>(in);
  const std::vector<double> priorities = read_vector<double>(in, static_cast<uint64_t>(capacity_));
  if (priorities.size() != static_cast<size_t>(capacity_) || !(max_error_ > 0)) throw CorruptData("prioritized replay priorities");
  std::fill(sum_.begin(), sum_.end(), 0.0);
  std::fill(min_.begin(), min_.end(), kInfinity);
  for (int i = 0; i < capacity_; ++i) {
    if (!(priorities[i] >= 0)) throw CorruptData("prioritized replay: a negative priority");
    sum_[static_cast<size_t>(leaves_ + i)] = priorities[i];
    // a leaf never written (priority 0) is not in the buffer: it must not set the minimum
    if (priorities[i] > 0) min_[static_cast<size_t>(leaves_ + i)] = priorities[i];
  }
  rebuild();
}

}  // namespace sarad::rl
