#include <pybind11/stl.h>

#include <algorithm>
#include <limits>
#include <sstream>

#include "base/binary_io.h"
#include "base/error.h"
#include "python/core/bindings.h"
#include "sim/top_down.h"
#include "scene/scene_text.h"
#include "sim/config.h"
#include "sim/observation.h"
#include "sim/state_io.h"

namespace sarad::python {
namespace {

constexpr const char* kStateMagic = "sarad-env-state-v1";

}  // namespace

sim::EnvConfig config_of(const std::string& preset, const std::string& config_json) {
  sim::EnvConfig config = sim::make_preset(preset);
  sim::apply_config_json(&config, config_json, "config");
  sim::validate(config);
  return config;
}

std::string preset_config_json(const std::string& preset) { return sim::config_to_json(sim::make_preset(preset)); }

int checked_action(int64_t action, const sim::HighwayEnv& env) {
  const int count = sim::discrete_action_count(env.config().action);
  if (action < 0 || action >= count) {
    std::string names;
    if (env.config().action.type == sim::ActionType::kDiscreteMeta) {
      const sim::ActionSet& actions = env.action_set();
      for (int a = 0; a < actions.count; ++a) names += std::string(a ? ", " : " (") + sim::action_name(actions.meta[a]);
      names += ")";
    }
    throw InputError("action " + std::to_string(action) + " is not one of 0.." + std::to_string(count - 1) + names);
  }
  return static_cast<int>(action);
}

namespace {

// info["agents_rewards"] and info["agents_terminated"] as tuples, where the env has them (intersection).
void add_agents_info(const std::vector<double>& rewards, const std::vector<bool>& terminated, py::dict* info) {
  if (rewards.empty()) return;
  py::tuple r(rewards.size()), t(terminated.size());
  for (size_t k = 0; k < rewards.size(); ++k) r[k] = rewards[k];
  for (size_t k = 0; k < terminated.size(); ++k) t[k] = static_cast<bool>(terminated[k]);
  (*info)["agents_rewards"] = r;
  (*info)["agents_terminated"] = t;
}

}  // namespace

uint64_t checked_seed(int64_t seed) {
  if (seed < 0) throw InputError("seed " + std::to_string(seed) + " is negative (seeds are integers >= 0)");
  return static_cast<uint64_t>(seed);
}

py::array observation_array(const float* data, const std::vector<int>& shape, bool as_uint8, int batch) {
  std::vector<py::ssize_t> dims(shape.begin(), shape.end());
  if (batch > 0) dims.insert(dims.begin(), batch);
  if (as_uint8) {
    py::array_t<uint8_t> out(dims);
    std::transform(data, data + out.size(), out.mutable_data(), [](float v) { return static_cast<uint8_t>(v); });
    return out;
  }
  py::array_t<float> out(dims);
  std::copy(data, data + out.size(), out.mutable_data());
  return out;
}

py::array observation_array(const double* data, const std::vector<int>& shape, int batch) {
  std::vector<py::ssize_t> dims(shape.begin(), shape.end());
  if (batch > 0) dims.insert(dims.begin(), batch);
  py::array_t<double> out(dims);
  std::copy(data, data + out.size(), out.mutable_data());
  return out;
}

py::dict rewards_dict(const std::vector<sim::RewardTermName>& names, const sim::RewardTerms& terms) {
  py::dict d;
  for (const sim::RewardTermName& t : names) d[t.name] = terms.*t.term;
  return d;
}

Env::Env(const std::string& preset, const std::string& config_json)
    : preset_(preset), env_(std::make_unique<sim::HighwayEnv>(config_of(preset, config_json))) {}

py::object Env::reset(std::optional<int64_t> seed) {
  if (seed) {
    const uint64_t s = checked_seed(*seed);
    py::gil_scoped_release release;
    env_->reset(s);
  } else {
    py::gil_scoped_release release;
    env_->reset();
  }
  return observation();
}

namespace {

// The step's (observation, reward, terminated, truncated, info): the env's
// own (the MultiAgentWrapper of -v1/-v2 is a Python wrapper, as in highway-env).
py::tuple step_tuple(const sim::HighwayEnv& env, const sim::StepResult* r, py::object observation) {
  py::dict info;
  if (!env.rules().reports_step_info()) return py::make_tuple(observation, r->reward, r->terminated, r->truncated, info);
  info["speed"] = r->speed;
  info["crashed"] = r->crashed;
  info["action"] = r->action;
  if (!env.reward_term_names().empty()) info["rewards"] = rewards_dict(env.reward_term_names(), r->rewards);
  if (r->is_success) info["is_success"] = *r->is_success;
  add_agents_info(r->agents_rewards, r->agents_terminated, &info);
  return py::make_tuple(observation, r->reward, r->terminated, r->truncated, info);
}

// Reset info's terms of the reported action: "rewards" (the envs with
// _rewards; none for lane-keeping) and "is_success" (the envs whose _info
// adds it, parking).
void add_reset_terms(const sim::HighwayEnv& env, const sim::RewardTerms& terms, py::dict* info) {
  if (!env.reward_term_names().empty()) (*info)["rewards"] = rewards_dict(env.reward_term_names(), terms);
  if (env.rules().success_in_reset_info())
    (*info)["is_success"] = *env.rules().outcome(env.state(), env.config(), terms).is_success;
}

// `values` as an action of `config`'s space; InputError when it is not one.
sim::ContinuousValues continuous_values(const sim::ActionConfig& config, const std::vector<double>& values) {
  sim::ContinuousValues action;
  action.size = static_cast<int>(std::min(values.size(), action.values.size()));
  std::copy(values.begin(), values.begin() + action.size, action.values.begin());
  if (values.size() > action.values.size()) action.size = static_cast<int>(values.size());  // refused below
  if (const std::string problem = sim::continuous_action_problem(config, action); !problem.empty())
    throw InputError(problem);
  return action;
}

}  // namespace

py::tuple Env::step(int64_t action) {
  if (env_->config().multi_agent_action)
    throw InputError("a MultiAgentAction env takes a tuple of " + std::to_string(action_agents()) +
                     " actions, one per agent, not " + std::to_string(action));
  if (discrete_actions() == 0)
    throw InputError("a ContinuousAction env takes values in [-1, 1], not the id " + std::to_string(action));
  const int a = checked_action(action, *env_);
  const sim::StepResult* r = nullptr;
  {
    py::gil_scoped_release release;
    r = &env_->step(a);
  }
  return step_tuple(*env_, r, observation());
}

py::tuple Env::step_continuous(const std::vector<double>& values) {
  if (env_->config().multi_agent_action)
    throw InputError("a MultiAgentAction env takes a tuple of " + std::to_string(action_agents()) +
                     " actions, one per agent");
  if (discrete_actions() != 0)
    throw InputError(std::string("a ") + sim::action_type_name(env_->config().action.type) +
                     " env takes an action id, not continuous values");
  const sim::ContinuousValues action = continuous_values(env_->config().action, values);
  const sim::StepResult* r = nullptr;
  {
    py::gil_scoped_release release;
    r = &env_->step(action);  // InputError, nothing stepped, when not in the space
  }
  return step_tuple(*env_, r, observation());
}

py::tuple Env::step_agents(const std::vector<int64_t>& actions) {
  if (discrete_actions() == 0)
    throw InputError("a ContinuousAction env takes each agent's action as values in [-1, 1], not ids");
  std::vector<int> ids(actions.size());
  for (size_t k = 0; k < actions.size(); ++k) {
    if (actions[k] < 0 || actions[k] >= discrete_actions())
      throw InputError("action of agent " + std::to_string(k) + ": " + std::to_string(actions[k]) + " is not one of 0.." +
                       std::to_string(discrete_actions() - 1));
    ids[k] = static_cast<int>(actions[k]);
  }
  const sim::StepResult* r = nullptr;
  {
    py::gil_scoped_release release;
    r = &env_->step(ids);  // InputError, nothing stepped, for another count
  }
  return step_tuple(*env_, r, observation());
}

int Env::continuous_size() const {
  const sim::ActionConfig& a = env_->config().action;
  return a.type == sim::ActionType::kDiscreteMeta ? 0 : sim::continuous_size(a);
}

py::object Env::observation() const {
  // the float64 types (KinematicsGoal, AttributesObservation)
  if (const std::vector<double>& values = env_->float64_observation(); !values.empty())
    return observation_array(values.data(), env_->observation_shape());
  const bool as_uint8 = sim::observation_is_uint8(env_->config().observation);
  if (!env_->config().multi_agent_observation)
    return observation_array(env_->observation().data(), env_->observation_shape(), as_uint8);
  // MultiAgentObservation: a tuple of each agent's array
  const size_t block = static_cast<size_t>(env_->observation_rows()) * env_->observation_columns();
  py::tuple out(env_->observation_agents());
  for (int agent = 0; agent < env_->observation_agents(); ++agent)
    out[agent] = observation_array(env_->observation().data() + agent * block, env_->observation_shape(), as_uint8);
  return out;
}

py::tuple Env::observation_bounds() const {
  const sim::ObservationConfig& oc = env_->config().observation;
  const int rows = env_->observation_rows(), columns = env_->observation_columns();
  const std::vector<py::ssize_t> shape(env_->observation_shape().begin(), env_->observation_shape().end());
  if (sim::observation_is_uint8(oc)) {
    py::array_t<uint8_t> low(shape), high(shape);
    std::fill(low.mutable_data(), low.mutable_data() + low.size(), uint8_t{0});
    std::fill(high.mutable_data(), high.mutable_data() + high.size(), uint8_t{255});
    return py::make_tuple(low, high);
  }
  if (sim::observation_is_float64(oc)) {  // KinematicsGoal, AttributesObservation: highway-env declares +-infinity
    py::array_t<double> low(shape), high(shape);
    std::fill(low.mutable_data(), low.mutable_data() + low.size(), -std::numeric_limits<double>::infinity());
    std::fill(high.mutable_data(), high.mutable_data() + high.size(), std::numeric_limits<double>::infinity());
    return py::make_tuple(low, high);
  }
  py::array_t<float> low(shape), high(shape);
  if (oc.type == sim::ObservationType::kOccupancyGrid) {  // highway-env declares +-infinity
    std::fill(low.mutable_data(), low.mutable_data() + low.size(), -std::numeric_limits<float>::infinity());
    std::fill(high.mutable_data(), high.mutable_data() + high.size(), std::numeric_limits<float>::infinity());
    return py::make_tuple(low, high);
  }
  if (oc.type == sim::ObservationType::kLidar) {  // +-1, or +-maximum_range unnormalised
    const float bound = oc.normalize ? 1.0f : static_cast<float>(oc.maximum_range);
    std::fill(low.mutable_data(), low.mutable_data() + low.size(), -bound);
    std::fill(high.mutable_data(), high.mutable_data() + high.size(), bound);
    return py::make_tuple(low, high);
  }
  if (oc.type == sim::ObservationType::kTimeToCollision) {  // costs in {0, 0.5, 1}
    std::fill(low.mutable_data(), low.mutable_data() + low.size(), 0.0f);
    std::fill(high.mutable_data(), high.mutable_data() + high.size(), 1.0f);
    return py::make_tuple(low, high);
  }
  for (int row = 0; row < rows; ++row) {
    for (int col = 0; col < columns; ++col) {
      const sim::FeatureRange range = sim::feature_range(oc.features[col], oc);
      low.mutable_at(row, col) = range.low;
      high.mutable_at(row, col) = range.high;
    }
  }
  return py::make_tuple(low, high);
}

namespace {

// reset's info: AbstractEnv._info of the state after reset, `reported` its
// action, its reward terms for `action` (the same action as the env reads it).
template <typename Action>
py::dict reset_info_of(const sim::HighwayEnv& env, py::object reported, const Action& action) {
  const sim::Vehicle& ego = env.state().ego();
  py::dict info;
  info["speed"] = ego.speed;
  info["crashed"] = ego.crashed;
  info["action"] = std::move(reported);
  add_reset_terms(env, env.reward_terms(action), &info);
  const sim::StepOutcome outcome = env.outcome();
  add_agents_info(outcome.agents_rewards, outcome.agents_terminated, &info);
  return info;
}

}  // namespace

py::dict Env::reset_info(int64_t action) const {
  return reset_info_of(*env_, py::int_(action), checked_action(action, *env_));
}

py::dict Env::reset_info_continuous(const std::vector<double>& values, py::object reported) const {
  return reset_info_of(*env_, std::move(reported), continuous_values(env_->config().action, values));
}

py::array_t<uint8_t> Env::render() const {
  const sim::EnvConfig& c = env_->config();
  const sim::ViewOptions view = sim::view_of(c);
  sim::validate(view);
  sim::Image image;
  {
    py::gil_scoped_release release;
    sim::render_frame(env_->road(), sim::frame_of(env_->state()), view, &image);
  }
  const sim::RgbImage rgb = sim::to_rgb(image);
  py::array_t<uint8_t> out({rgb.height, rgb.width, 3});
  std::copy(rgb.rgb.begin(), rgb.rgb.end(), out.mutable_data());
  return out;
}

std::string Env::scene_text() const {
  return scene::scene_text(env_->config(), env_->state(), env_->available_actions());
}

py::list Env::available_actions() const {
  py::list out;
  for (int a : env_->available_actions()) out.append(a);
  return out;
}

py::list Env::agent_available_actions(int agent) const {
  if (agent < 0 || agent >= env_->action_agents())
    throw InputError("agent " + std::to_string(agent) + " is not one of 0.." + std::to_string(env_->action_agents() - 1));
  py::list out;
  for (int a : env_->available_actions(agent)) out.append(a);
  return out;
}

std::string Env::config_json() const { return sim::config_to_json(env_->config()); }

py::bytes Env::get_state() const {
  std::ostringstream out;
  write_string(out, kStateMagic);
  write_string(out, preset_);
  write_string(out, config_json());
  sim::write_state(out, env_->state());
  return py::bytes(out.str());
}

void Env::set_state(const std::string& bytes) {
  std::istringstream in(bytes);
  std::string preset;
  std::unique_ptr<sim::HighwayEnv> env;
  try {
    if (read_string(in, 64) != kStateMagic) throw CorruptData("not a sarad env state");
    preset = read_string(in, 64);
    const std::string config_json = read_string(in, 1 << 20);
    env = std::make_unique<sim::HighwayEnv>(config_of(preset, config_json));
    const sim::EnvState state = sim::read_state(in);
    sim::check_state(state, env->config(), env->road());
    env->restore(state);
  } catch (const CorruptData& e) {
    throw CorruptData(std::string("set_state: corrupt state bytes (") + e.what() + ")");
  } catch (const InputError& e) {
    throw CorruptData(std::string("set_state: corrupt state bytes (") + e.what() + ")");
  }
  // an env class has one observation and action form: a state restores into its own id's env only
  if (preset != preset_)
    throw InputError("set_state: the state is of preset " + preset + ", this env's is " + preset_ +
                     " (restore it into an env of " + preset + ")");
  env_ = std::move(env);
}

void bind_env(py::module_& m) {
  m.def("preset_names", &sim::preset_names, "The simulator's presets.");
  m.def("preset_config_json", &preset_config_json, py::arg("preset"),
        "The preset's full config as highway-env's JSON.");
  py::class_<Env>(m, "Env", "One highway environment (highway-env's HighwayEnv, step for step).")
      .def(py::init<const std::string&, const std::string&>(), py::arg("preset"), py::arg("config_json"))
      .def_property_readonly("preset", &Env::preset)
      .def("reset", &Env::reset, py::arg("seed") = py::none(),
           "A new episode: from a fresh generator of `seed`, or continuing the env's own generator.")
      .def("step", &Env::step, py::arg("action"), "(observation, reward, terminated, truncated, info)")
      .def("step_continuous", &Env::step_continuous, py::arg("values"),
           "A ContinuousAction step: (observation, reward, terminated, truncated, info without its action)")
      .def("step_agents", &Env::step_agents, py::arg("actions"), "A MultiAgentAction step: one id per agent")
      .def("action_agents", &Env::action_agents, "Agents of an action: 1 but with MultiAgentAction")
      .def("observation_agents", &Env::observation_agents, "Agents observed: 1 but with MultiAgentObservation")
      .def("agent_available_actions", &Env::agent_available_actions, py::arg("agent"))
      .def("discrete_actions", &Env::discrete_actions, "Ids of a discrete action type; 0 for ContinuousAction")
      .def("continuous_size", &Env::continuous_size, "Values of a ContinuousAction (and DiscreteAction's axes)")
      .def("observation", &Env::observation)
      .def("observation_bounds", &Env::observation_bounds, "(low, high) of every observation entry")
      .def("reset_info_continuous", &Env::reset_info_continuous, py::arg("values"), py::arg("reported"),
           "reset_info for a ContinuousAction's sampled values, `reported` as its action (the sampled array)")
      .def("reset_info", &Env::reset_info, py::arg("action"),
           "info of the state after reset, its reward terms for `action` (the one reported)")
      .def("render", &Env::render, "An (H, W, 3) uint8 frame of the current state.")
      .def("scene_text", &Env::scene_text, "The versioned scene text the LLM expert is shown.")
      .def("available_actions", &Env::available_actions)
      .def("config_json", &Env::config_json)
      .def("get_state", &Env::get_state)
      .def("set_state", &Env::set_state, py::arg("state"));
}

}  // namespace sarad::python
