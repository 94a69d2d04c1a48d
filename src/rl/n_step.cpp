#include "rl/n_step.h"

#include <stdexcept>

#include "base/binary_io.h"

namespace sarad::rl {

NStepWindow::NStepWindow(int n, double gamma) : n_(n), gamma_(gamma) {
  if (n < 1 || n > 255 || !(gamma >= 0 && gamma <= 1))
    throw std::invalid_argument("NStepWindow: n must be in [1, 255] and gamma in [0, 1]");
}

NStepTransition NStepWindow::complete(size_t first, const float* next_obs, int obs_dim, bool terminated) const {
  NStepTransition t;
  const Step& start = window_[first];
  t.obs = start.obs;
  t.action = start.action;
  t.source = start.source;
  double sum = 0, discount = 1;
  for (size_t k = first; k < window_.size(); ++k) {
    sum += discount * window_[k].reward;
    discount *= gamma_;
  }
  t.reward = static_cast<float>(sum);
  t.next_obs.assign(next_obs, next_obs + obs_dim);
  t.terminated = terminated;
  t.steps = static_cast<int>(window_.size() - first);
  return t;
}

std::vector<NStepTransition> NStepWindow::push(const float* obs, int obs_dim, int action, ActionSource source, float reward,
                                               const float* next_obs, bool terminated, bool episode_end) {
  window_.push_back({std::vector<float>(obs, obs + obs_dim), action, source, reward});
  std::vector<NStepTransition> ready;
  if (episode_end) {
    for (size_t first = 0; first < window_.size(); ++first) ready.push_back(complete(first, next_obs, obs_dim, terminated));
    window_.clear();
  } else if (static_cast<int>(window_.size()) == n_) {
    ready.push_back(complete(0, next_obs, obs_dim, false));
    window_.pop_front();
  }
  return ready;
}

void NStepWindow::save(std::ostream& out) const {
  write_pod<uint64_t>(out, window_.size());
  for (const Step& s : window_) {
    write_vector(out, s.obs);
    write_pod<int32_t>(out, s.action);
    write_pod(out, s.source);
    write_pod(out, s.reward);
  }
}

void NStepWindow::load(std::istream& in) {
  const auto size = read_pod<uint64_t>(in);
  if (size >= static_cast<uint64_t>(n_)) throw CorruptData("n-step window longer than n");
  window_.clear();
  for (uint64_t k = 0; k < size; ++k) {
    Step s;
    s.obs = read_vector<float>(in, 1 << 20);
    s.action = read_pod<int32_t>(in);
    s.source = read_pod<ActionSource>(in);
    s.reward = read_pod<float>(in);
    window_.push_back(std::move(s));
  }
}

}  // namespace sarad::rl
