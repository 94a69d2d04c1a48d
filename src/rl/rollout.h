// PPO's rollout storage (module rl): n_steps rounds of n_envs env steps,
// laid out row = step * n_envs + env, and their GAE(lambda) advantages
// (Schulman et al. 2016), as stable-baselines3's RolloutBuffer computes them.
//
// A round is added in two halves: the decisions of all envs at once
// (add_round), then each env's outcome (add_outcome). A step the time limit
// truncated (and did not terminate) is bootstrapped as SB3 does: its
// reward gains gamma * V(final observation), and the episode ends there
// like a terminated one. finish() takes those values, and V of each env's
// observation after the last round, in the order bootstrap_observations()
// lists their observations, so the caller evaluates them in one batch.
#pragma once

#include <cstdint>
#include <istream>
#include <ostream>
#include <vector>

namespace sarad::rl {

class RolloutBuffer {
 public:
  // Throws std::invalid_argument unless all are >= 1.
  RolloutBuffer(int n_steps, int n_envs, int obs_dim);

  // The decisions of the next round: n_envs rows each.
  // REQUIRES: rounds() < n_steps and the last round's outcomes all added.
  void add_round(const float* obs, const int* actions, const float* log_probs, const float* values);
  // Env `env`'s outcome in the current round; `next_obs` (obs_dim floats) is
  // the state the step ended in (the final observation when it ended).
  // REQUIRES: once per env and round, after add_round.
  void add_outcome(int env, float reward, bool terminated, bool truncated, const float* next_obs);

  int rounds() const { return rounds_; }
  int size() const { return n_steps_ * n_envs_; }  // rows of a full rollout
  int obs_dim() const { return obs_dim_; }
  // Every round decided and every outcome in: finish() may run.
  bool full() const { return rounds_ == n_steps_ && outcomes_ == n_envs_; }

  // The observations finish() needs the values of (k x obs_dim floats):
  // the final observation of each truncated step in row order, then each
  // env's observation after the last round. REQUIRES: full().
  std::vector<float> bootstrap_observations() const;
  // Adds the truncated steps' bootstrap to their rewards, then computes
  // advantages and returns = advantages + values. REQUIRES: full() and one
  // value per bootstrap observation.
  void finish(const std::vector<float>& bootstrap_values, double gamma, double gae_lambda);
  // Empties it for the next rollout.
  void clear();

  // Row-major [row] (obs: [row][obs_dim]); advantages and returns after finish().
  const std::vector<float>& obs() const { return obs_; }
  const std::vector<int64_t>& actions() const { return actions_; }
  const std::vector<float>& log_probs() const { return log_probs_; }
  const std::vector<float>& values() const { return values_; }
  const std::vector<float>& rewards() const { return rewards_; }
  const std::vector<float>& advantages() const { return advantages_; }
  const std::vector<float>& returns() const { return returns_; }

  void save(std::ostream& out) const;
  // Throws CorruptData on a malformed stream or another shape.
  void load(std::istream& in);

 private:
  int n_steps_, n_envs_, obs_dim_;
  int rounds_ = 0;    // rounds decided
  int outcomes_ = 0;  // outcomes added to the current round
  std::vector<float> obs_, log_probs_, values_, rewards_, advantages_, returns_;
  std::vector<int64_t> actions_;
  std::vector<uint8_t> done_, truncated_;  // done: terminated or truncated; truncated: and not terminated
  std::vector<float> final_obs_;           // [row][obs_dim], kept for truncated rows only
  std::vector<float> last_obs_;            // [env][obs_dim]: the current round's next observations
};

}  // namespace sarad::rl
