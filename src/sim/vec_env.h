// VecEnv: N independent HighwayEnvs stepped together on a thread pool.
//
// Env i is seeded with seed + i. An env whose episode ended (terminated or
// truncated) is reset at once, continuing its own generator, so results are
// the same for any thread count. The last observation of the ended episode
// is kept in final_observation, and its last state's info (crash, the ego's
// forward speed and lane) in the per-env info vectors. VecEnv is the one
// way to step N envs: the trainer's lockstep rounds use it too.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "sim/highway_env.h"

namespace sarad {
class ThreadPool;
}

namespace sarad::sim {

struct VecStep {
  std::vector<float> observation;        // num_envs x obs_size, after any reset
  std::vector<float> final_observation;  // num_envs x obs_size, valid where done
  std::vector<double> reward;
  std::vector<uint8_t> terminated;
  std::vector<uint8_t> truncated;
  // info of the state the step ended in (before any reset)
  std::vector<uint8_t> crashed;
  std::vector<double> forward_speed;  // [m/s] the ego's v cos(heading)
  std::vector<int> lane;              // the ego's lane index
  bool done(int i) const { return terminated[i] || truncated[i]; }
  // The observation the step of env i ended in: final_observation where done.
  const float* next_observation(int i, int obs_size) const {
    return (done(i) ? final_observation.data() : observation.data()) + static_cast<size_t>(i) * obs_size;
  }
};

class VecEnv {
 public:
  VecEnv(const EnvConfig& config, int num_envs, uint64_t seed, int threads);
  ~VecEnv();

  int size() const { return static_cast<int>(envs_.size()); }
  int observation_size() const { return obs_size_; }
  HighwayEnv& env(int i) { return *envs_[i]; }

  // Resets env i with seed + i; returns num_envs x obs_size observations.
  const std::vector<float>& reset();
  // Steps envs 0 .. actions.size()-1 with their actions (the others, and
  // their entries in the result, stay as they are).
  // REQUIRES: 1 <= actions.size() <= size().
  const VecStep& step(const std::vector<int>& actions);

 private:
  std::vector<std::unique_ptr<HighwayEnv>> envs_;
  std::unique_ptr<ThreadPool> pool_;
  uint64_t seed_;
  int obs_size_;
  VecStep result_;
};

}  // namespace sarad::sim
