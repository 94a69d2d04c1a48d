// n-step transitions of one env (Sutton & Barto, ch. 7): the window holds
// the steps whose n-step return is not complete yet.
//
// Each push of an env step returns the transitions it completed:
//   (s_t, a_t, sum_{j<k} gamma^j r_{t+j}, s_{t+k}, terminated, k)
// with k = n once n steps followed s_t, and with k < n for every step still
// in the window when the episode ends (terminated or truncated: s_{t+k} is
// then the final observation, bootstrapped unless terminated). With n = 1
// each step comes back at once, unchanged.
#pragma once

#include <deque>
#include <istream>
#include <ostream>
#include <vector>

#include "base/action_source.h"

namespace sarad::rl {

struct NStepTransition {
  std::vector<float> obs;
  int action = 0;
  ActionSource source = ActionSource::kAgent;
  float reward = 0;  // the discounted sum of `steps` rewards
  std::vector<float> next_obs;
  bool terminated = false;
  int steps = 1;
};

class NStepWindow {
 public:
  // Throws std::invalid_argument unless 1 <= n <= 255 and gamma in [0, 1].
  NStepWindow(int n, double gamma);

  // One env step from `obs` (obs_dim floats) by `source`'s `action`.
  // `episode_end`: the step terminated or truncated the episode.
  std::vector<NStepTransition> push(const float* obs, int obs_dim, int action, ActionSource source, float reward,
                                    const float* next_obs, bool terminated, bool episode_end);

  int pending() const { return static_cast<int>(window_.size()); }

  void save(std::ostream& out) const;
  // Throws CorruptData on a malformed stream.
  void load(std::istream& in);

 private:
  struct Step {
    std::vector<float> obs;
    int action;
    ActionSource source;
    float reward;
  };
  // The transition from window_[first] to `next_obs` over the rest of the window.
  NStepTransition complete(size_t first, const float* next_obs, int obs_dim, bool terminated) const;

  int n_;
  double gamma_;
  std::deque<Step> window_;
};

}  // namespace sarad::rl
