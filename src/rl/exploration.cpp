#include "rl/exploration.h"

#include <algorithm>
#include <sstream>

#include "base/binary_io.h"

namespace sarad::rl {

Exploration::Exploration(ExplorationOptions options, int64_t learning_starts, int64_t total_steps, uint64_t seed,
                         int num_actions)
    : options_(options), learning_starts_(learning_starts), total_steps_(total_steps), num_actions_(num_actions), rng_(seed) {}

double Exploration::decayed(double final_eps, int64_t step) const {
  const double span = options_.fraction * static_cast<double>(total_steps_);
  const double progress = span > 0 ? std::min(1.0, static_cast<double>(step) / span) : 1.0;
  return options_.initial_eps + progress * (final_eps - options_.initial_eps);
}

double Exploration::epsilon_at(int64_t step) const { return decayed(options_.final_eps, step); }

ExplorationChoice Exploration::choose(int64_t step) {
  ExplorationChoice c;
  c.epsilon = epsilon_at(step);
  const bool warmup = step < learning_starts_;
  const double u = std::uniform_real_distribution<double>(0, 1)(rng_);
  const double expert_share =
      options_.expert ? (options_.expert_final_eps ? decayed(*options_.expert_final_eps, step) : c.epsilon) : 0;
  if (options_.expert && (warmup || u < expert_share)) {
    c.source = ActionSource::kExpert;
  } else if (warmup || u < c.epsilon) {
    c.source = ActionSource::kRandom;
    c.action = std::uniform_int_distribution<int>(0, num_actions_ - 1)(rng_);
  }
  return c;
}

std::string Exploration::save() const {
  std::ostringstream out;
  out << rng_;
  return out.str();
}

void Exploration::load(const std::string& text) {
  std::istringstream in(text);
  in >> rng_;
  if (!in) throw CorruptData("exploration: random generator state");
}

}  // namespace sarad::rl
