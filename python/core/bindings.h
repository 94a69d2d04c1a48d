// sarad._core: the C++ side of the sarad Python package.
//
// A thin binding over the libraries: every rule of the simulator, the
// expert and the shield lives there; this module converts types, releases
// the GIL around work and turns the libraries' errors into Python's
// exceptions (InputError and CorruptData: ValueError, MissingFile:
// FileNotFoundError, EnvironmentError: OSError). The Python modules in
// python/sarad give it Gymnasium's interfaces.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sim/highway_env.h"

namespace sarad::python {

namespace py = pybind11;

// One environment: the config it was built from and the simulator.
class Env {
 public:
  // The preset ("highway-v0", "highway-fast-v0", "sarad") overridden by
  // highway-env's JSON config. Throws InputError.
  Env(const std::string& preset, const std::string& config_json);

  const sim::HighwayEnv& sim() const { return *env_; }
  const std::string& preset() const { return preset_; }

  py::object reset(std::optional<int64_t> seed);
  // (observation, reward, terminated, truncated, info): a DiscreteMetaAction
  // or DiscreteAction id (InputError outside 0..discrete_actions()-1), or
  // ContinuousAction values (InputError when not in the space; info's
  // "action" is then their sim::reward_action, the caller puts the array there).
  py::tuple step(int64_t action);
  py::tuple step_continuous(const std::vector<double>& values);
  // MultiAgentAction: one id per agent (InputError, nothing stepped, for
  // another count or an id outside 0..discrete_actions()-1); reward and
  // terminated the env's own (sarad.env.MultiAgentWrapper makes the tuples).
  py::tuple step_agents(const std::vector<int64_t>& actions);
  // The agents of an action (1 but with MultiAgentAction) and of an
  // observation (1 but with MultiAgentObservation, whose observation() is
  // then a tuple of one array per agent).
  int action_agents() const { return env_->action_agents(); }
  int observation_agents() const { return env_->observation_agents(); }
  // The action space: the number of ids of a discrete type (0 for
  // ContinuousAction), and ContinuousAction's values per action (0 for the
  // discrete types).
  int discrete_actions() const { return sim::discrete_action_count(env_->config().action); }
  int continuous_size() const;
  py::object observation() const;
  // (low, high), each of one agent's observation's shape and dtype: Kinematics'
  // sim::feature_range per column, TimeToCollision's [0, 1], OccupancyGrid's
  // +-infinity (as_image: uint8 [0, 255]), Lidar's +-1 (+-maximum_range unnormalised)
  py::tuple observation_bounds() const;
  // info of the current state as highway-env's reset gives it, for the action
  // it samples at random there: `action`, an id of a discrete type, or
  // reset_info_continuous's ContinuousAction `values`, reported as `reported`.
  py::dict reset_info(int64_t action) const;
  py::dict reset_info_continuous(const std::vector<double>& values, py::object reported) const;
  py::array_t<uint8_t> render() const;
  std::string scene_text() const;
  py::list available_actions() const;
  // MultiAgentAction: agent `agent`'s (0-based)
  py::list agent_available_actions(int agent) const;
  std::string config_json() const;
  // The complete state: preset, config and simulator state.
  py::bytes get_state() const;
  void set_state(const std::string& bytes);

 private:
  std::string preset_;
  std::unique_ptr<sim::HighwayEnv> env_;
};

// The preset overridden by highway-env's JSON config, checked. Throws InputError.
sim::EnvConfig config_of(const std::string& preset, const std::string& config_json);
// The preset's config as highway-env's JSON.
std::string preset_config_json(const std::string& preset);
// Throws InputError unless `action` is an id of `env`'s discrete action type
// (DiscreteMetaAction: 0..4, or 0..2 without longitudinal or lateral
// actions; DiscreteAction: 0..actions_per_axis^size - 1).
int checked_action(int64_t action, const sim::HighwayEnv& env);
// Throws InputError on a negative seed (numpy's seeds are non-negative).
uint64_t checked_seed(int64_t seed);
// A copy of an observation of `shape` (sim::HighwayEnv::observation_shape),
// float32, or uint8 when `as_uint8` (sim::observation_is_uint8); a leading
// axis of `batch` observations when batch > 0.
py::array observation_array(const float* data, const std::vector<int>& shape, bool as_uint8, int batch = 0);
// The same of a float64 observation (sim::HighwayEnv::float64_observation).
py::array observation_array(const double* data, const std::vector<int>& shape, int batch = 0);
// info["rewards"] as highway-env names its terms.
py::dict rewards_dict(const std::vector<sim::RewardTermName>& names, const sim::RewardTerms& terms);

void bind_env(py::module_& m);
void bind_vector_env(py::module_& m);
void bind_expert(py::module_& m);
void bind_shield(py::module_& m);

}  // namespace sarad::python
