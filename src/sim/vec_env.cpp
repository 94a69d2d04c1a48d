#include "sim/vec_env.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "base/thread_pool.h"

namespace sarad::sim {

VecEnv::VecEnv(const EnvConfig& config, int num_envs, uint64_t seed, int threads) : seed_(seed) {
  if (num_envs < 1) throw std::invalid_argument("VecEnv needs at least one env");
  for (int i = 0; i < num_envs; ++i) envs_.push_back(std::make_unique<HighwayEnv>(config));
  pool_ = std::make_unique<ThreadPool>(std::clamp(threads, 1, num_envs));
  obs_size_ = envs_[0]->observation_rows() * envs_[0]->observation_columns();
  const size_t n = static_cast<size_t>(num_envs);
  result_.observation.assign(n * obs_size_, 0.0f);
  result_.final_observation.assign(n * obs_size_, 0.0f);
  result_.reward.assign(n, 0.0);
  result_.terminated.assign(n, 0);
  result_.truncated.assign(n, 0);
  result_.crashed.assign(n, 0);
  result_.forward_speed.assign(n, 0.0);
  result_.lane.assign(n, 0);
}

VecEnv::~VecEnv() = default;

const std::vector<float>& VecEnv::reset() {
  pool_->run(size(), [&](int i) {
    const Observation& obs = envs_[i]->reset(seed_ + static_cast<uint64_t>(i));
    std::copy(obs.begin(), obs.end(), result_.observation.begin() + static_cast<size_t>(i) * obs_size_);
  });
  return result_.observation;
}

const VecStep& VecEnv::step(const std::vector<int>& actions) {
  if (actions.empty() || actions.size() > envs_.size()) throw std::invalid_argument("VecEnv::step: 1 to size() actions");
  pool_->run(static_cast<int>(actions.size()), [&](int i) {
    HighwayEnv& env = *envs_[i];
    const StepResult& r = env.step(actions[i]);
    const size_t at = static_cast<size_t>(i) * obs_size_;
    const Vehicle& ego = env.state().vehicles.front();
    result_.reward[i] = r.reward;
    result_.terminated[i] = r.terminated;
    result_.truncated[i] = r.truncated;
    result_.crashed[i] = r.crashed;
    result_.forward_speed[i] = ego.speed * std::cos(ego.heading);
    result_.lane[i] = ego.lane;
    const Observation* obs = r.observation;
    if (r.terminated || r.truncated) {
      std::copy(obs->begin(), obs->end(), result_.final_observation.begin() + at);
      obs = &env.reset();
    }
    std::copy(obs->begin(), obs->end(), result_.observation.begin() + at);
  });
  return result_;
}

}  // namespace sarad::sim
