#include "sim/vec_env.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>

#include "base/error.h"
#include "base/thread_pool.h"

namespace sarad::sim {
namespace {

// info["is_success"] of a reset: the envs whose reset info has it (parking).
std::optional<bool> reset_success(const HighwayEnv& env) {
  if (!env.rules().success_in_reset_info()) return std::nullopt;
  return env.outcome().is_success;
}

int8_t success_code(std::optional<bool> is_success) { return is_success ? static_cast<int8_t>(*is_success) : -1; }

}  // namespace

VecEnv::VecEnv(const EnvConfig& config, int num_envs, uint64_t seed, int threads, Autoreset autoreset)
    : seed_(seed), autoreset_(autoreset) {
  if (num_envs < 1) throw std::invalid_argument("VecEnv needs at least one env");
  for (int i = 0; i < num_envs; ++i) envs_.push_back(std::make_unique<HighwayEnv>(config));
  pool_ = std::make_unique<ThreadPool>(std::clamp(threads, 1, num_envs));
  obs_size_ = static_cast<int>(envs_[0]->observation().size());
  agents_ = envs_[0]->action_agents();
  multi_agent_action_ = config.multi_agent_action;
  const size_t n = static_cast<size_t>(num_envs);
  result_.observation.assign(n * obs_size_, 0.0f);
  result_.final_observation.assign(n * obs_size_, 0.0f);
  if (!envs_[0]->float64_observation().empty()) {
    result_.float64_observation.assign(n * obs_size_, 0.0);
    result_.final_float64_observation.assign(n * obs_size_, 0.0);
  }
  result_.reward.assign(n, 0.0);
  result_.terminated.assign(n, 0);
  result_.truncated.assign(n, 0);
  result_.crashed.assign(n, 0);
  result_.speed.assign(n, 0.0);
  result_.forward_speed.assign(n, 0.0);
  result_.lane.assign(n, 0);
  result_.rewards.assign(n, RewardTerms{});
  result_.is_success.assign(n, -1);
  result_.reset_is_success.assign(n, -1);
  needs_reset_.assign(n, 0);
}

VecEnv::~VecEnv() = default;

void VecEnv::record_info(int i, const RewardTerms& rewards, std::optional<bool> is_success) {
  const Vehicle& ego = envs_[i]->state().ego();
  result_.crashed[i] = ego.crashed;
  result_.speed[i] = ego.speed;
  result_.forward_speed[i] = ego.speed * std::cos(ego.heading);
  result_.lane[i] = ego.lane;
  result_.rewards[i] = rewards;
  result_.is_success[i] = success_code(is_success);
}

void VecEnv::store_observation(int i, bool final) {
  const size_t at = static_cast<size_t>(i) * obs_size_;
  const Observation& obs = envs_[i]->observation();
  std::copy(obs.begin(), obs.end(), (final ? result_.final_observation : result_.observation).begin() + at);
  const std::vector<double>& values = envs_[i]->float64_observation();
  std::copy(values.begin(), values.end(),
            (final ? result_.final_float64_observation : result_.float64_observation).begin() + at);
}

void VecEnv::reset_all(const std::function<void(int)>& reset_env) {
  pool_->run(size(), [&](int i) {
    reset_env(i);
    store_observation(i, false);
    result_.reward[i] = 0;
    result_.terminated[i] = result_.truncated[i] = 0;
    needs_reset_[i] = 0;
    record_info(i, envs_[i]->reward_terms(), reset_success(*envs_[i]));
  });
}

const std::vector<float>& VecEnv::reset() { return reset(seed_); }

const std::vector<float>& VecEnv::reset(uint64_t seed) {
  reset_all([&](int i) { envs_[i]->reset(seed + static_cast<uint64_t>(i)); });
  return result_.observation;
}

const std::vector<float>& VecEnv::reset_unseeded() {
  reset_all([&](int i) { envs_[i]->reset(); });
  return result_.observation;
}

void VecEnv::run(const std::function<void(int, HighwayEnv&)>& work) {
  pool_->run(size(), [&](int i) { work(i, *envs_[i]); });
}

const VecStep& VecEnv::step(const std::vector<int>& actions) {
  // refused before anything steps (an exception must not leave a worker thread)
  if (envs_[0]->config().action.type == ActionType::kContinuous)
    throw InputError("a ContinuousAction env takes its actions as values in [-1, 1], not ids");
  if (!multi_agent_action_) return step_each(actions);
  // MultiAgentAction: each env's action_agents() consecutive ids, one HighwayEnv::step of them
  const size_t agents = static_cast<size_t>(agents_);
  if (actions.empty() || actions.size() > envs_.size() * agents || actions.size() % agents != 0)
    throw std::invalid_argument("VecEnv::step: 1 to size() envs' actions of action_agents() ids each");
  agent_actions_.resize(actions.size() / agents);
  for (size_t i = 0; i < agent_actions_.size(); ++i)
    agent_actions_[i].assign(actions.begin() + static_cast<ptrdiff_t>(i * agents),
                             actions.begin() + static_cast<ptrdiff_t>((i + 1) * agents));
  return step_each(agent_actions_);
}

const VecStep& VecEnv::step(const std::vector<ContinuousValues>& actions) {
  // refused before anything steps (an exception must not leave a worker thread)
  for (size_t i = 0; i < actions.size() && i < envs_.size(); ++i) {
    const ActionConfig& action = envs_[i]->config().action;
    if (action.type != ActionType::kContinuous)
      throw InputError(std::string("a ") + action_type_name(action.type) + " env takes action ids, not continuous values");
    if (const std::string problem = continuous_action_problem(action, actions[i]); !problem.empty())
      throw InputError("env " + std::to_string(i) + ": " + problem);
  }
  return step_each(actions);
}

template <typename Action>
const VecStep& VecEnv::step_each(const std::vector<Action>& actions) {
  if (actions.empty() || actions.size() > envs_.size()) throw std::invalid_argument("VecEnv::step: 1 to size() actions");
  pool_->run(static_cast<int>(actions.size()), [&](int i) {
    HighwayEnv& env = *envs_[i];
    if (needs_reset_[i]) {
      needs_reset_[i] = 0;
      env.reset();
      result_.reward[i] = 0;
      result_.terminated[i] = result_.truncated[i] = 0;
      record_info(i, env.reward_terms(), reset_success(env));
    } else {
      const StepResult& r = env.step(actions[i]);
      result_.reward[i] = r.reward;
      result_.terminated[i] = r.terminated;
      result_.truncated[i] = r.truncated;
      record_info(i, r.rewards, r.is_success);
      if (r.terminated || r.truncated) {
        if (autoreset_ == Autoreset::kSameStep) {
          store_observation(i, true);
          env.reset();
          result_.reset_is_success[i] = success_code(reset_success(env));
        } else {
          needs_reset_[i] = 1;
        }
      }
    }
    store_observation(i, false);
  });
  return result_;
}

}  // namespace sarad::sim
