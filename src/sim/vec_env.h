// VecEnv: N independent HighwayEnvs stepped together on a thread pool.
//
// Env i is seeded with seed + i. An env whose episode ended (terminated or
// truncated) is reset continuing its own generator, so results are the same
// for any thread count. When depends on the autoreset mode (Gymnasium's
// names):
//   kSameStep  at once: the step returns the new episode's first
//              observation, the ended episode's last one is kept in
//              final_observation (the trainer's lockstep rounds);
//   kNextStep  at the env's next step, which ignores its action and
//              returns the first observation with reward 0 and no flags
//              (Gymnasium 1.0's vector envs).
// The info vectors describe the state the step ended in (before a
// same-step reset). VecEnv is the one way to step N envs.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "sim/highway_env.h"

namespace sarad {
class ThreadPool;
}

namespace sarad::sim {

enum class Autoreset { kSameStep, kNextStep };

struct VecStep {
  std::vector<float> observation;        // num_envs x obs_size, after any reset
  std::vector<float> final_observation;  // num_envs x obs_size, valid where done
  // The same in double for the float64 types (HighwayEnv::float64_observation:
  // KinematicsGoal, AttributesObservation); empty for the other types.
  std::vector<double> float64_observation, final_float64_observation;
  std::vector<double> reward;
  std::vector<uint8_t> terminated;
  std::vector<uint8_t> truncated;
  // info of the state the step ended in (before any reset)
  std::vector<uint8_t> crashed;
  std::vector<double> speed;          // [m/s] the ego's speed (info["speed"])
  std::vector<double> forward_speed;  // [m/s] the ego's v cos(heading)
  std::vector<int> lane;              // the ego's lane index
  std::vector<RewardTerms> rewards;   // info["rewards"]
  // info["is_success"] (exit, parking): 1 or 0; -1 where the info has none (exit's reset, another scenario)
  std::vector<int8_t> is_success;
  // Where same-step autoreset began env i's next episode: is_success of that
  // reset's info (parking's has one; -1: none); not kept elsewhere.
  std::vector<int8_t> reset_is_success;
  bool done(int i) const { return terminated[i] || truncated[i]; }
  // The observation the step of env i ended in: final_observation where done.
  const float* next_observation(int i, int obs_size) const {
    return (done(i) ? final_observation.data() : observation.data()) + static_cast<size_t>(i) * obs_size;
  }
};

class VecEnv {
 public:
  // A multi-agent config (intersection-multi-agent-*) steps too: an env's
  // observation is its every agent's (HighwayEnv::observation), its action
  // one id per agent, its reward and terminated the env's own (the mean
  // and any crash or all arrived; agents_rewards have no place here).
  VecEnv(const EnvConfig& config, int num_envs, uint64_t seed, int threads,
         Autoreset autoreset = Autoreset::kSameStep);
  ~VecEnv();

  int size() const { return static_cast<int>(envs_.size()); }
  // Floats of one env's observation: agents x rows x columns.
  int observation_size() const { return obs_size_; }
  // Ids of one env's action: HighwayEnv::action_agents() (1 but with MultiAgentAction).
  int action_agents() const { return agents_; }
  HighwayEnv& env(int i) { return *envs_[i]; }
  const HighwayEnv& env(int i) const { return *envs_[i]; }

  // Resets env i with seed + i (the constructor's seed when none is given);
  // returns num_envs x obs_size observations.
  const std::vector<float>& reset();
  const std::vector<float>& reset(uint64_t seed);
  // Resets every env continuing its own generator (Gymnasium's
  // reset(seed=None)).
  const std::vector<float>& reset_unseeded();
  // Steps envs 0 .. actions.size()-1 with their actions (the others, and
  // their entries in the result, stay as they are).
  // REQUIRES: 1 <= actions.size() <= size(). Ids for a discrete action
  // type (REQUIRES: valid ids), values for ContinuousAction (InputError,
  // nothing stepped, when one is not in the space, or ids are given).
  // MultiAgentAction: action_agents() consecutive ids per env, envs 0 ..
  // actions.size() / action_agents() - 1 stepped (std::invalid_argument
  // unless a whole number of envs' ids, 1 to size()).
  const VecStep& step(const std::vector<int>& actions);
  const VecStep& step(const std::vector<ContinuousValues>& actions);
  // Runs work(i, env(i)) for every env on the pool, for drivers whose envs
  // run whole episodes independently (sarad collect: each episode seeded by
  // its index, each env's behaviour policy on its own thread).
  void run(const std::function<void(int, HighwayEnv&)>& work);
  // The result of the last step or reset (a reset fills observation and
  // the info vectors, and zeroes rewards and flags).
  const VecStep& last() const { return result_; }

 private:
  std::vector<std::unique_ptr<HighwayEnv>> envs_;
  std::unique_ptr<ThreadPool> pool_;
  void record_info(int i, const RewardTerms& rewards, std::optional<bool> is_success);
  void reset_all(const std::function<void(int)>& reset_env);
  // Copies env i's current observation (and its float64 values) into row i of
  // the result's observation, or of its final observation.
  void store_observation(int i, bool final);
  template <typename Action>
  const VecStep& step_each(const std::vector<Action>& actions);

  uint64_t seed_;
  Autoreset autoreset_;
  int obs_size_;
  int agents_;
  bool multi_agent_action_;
  std::vector<std::vector<int>> agent_actions_;  // [env]: its agents' ids of the step (MultiAgentAction)
  std::vector<uint8_t> needs_reset_;  // kNextStep: env i's episode ended
  VecStep result_;
};

}  // namespace sarad::sim
