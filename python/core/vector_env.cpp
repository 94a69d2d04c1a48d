#include <pybind11/stl.h>

#include <algorithm>

#include "base/error.h"
#include "python/core/bindings.h"
#include "sim/config.h"
#include "sim/observation.h"
#include "sim/vec_env.h"

namespace sarad::python {
namespace {

// N envs on the thread pool, Gymnasium's vector conventions: batched
// arrays, infos as a dict of arrays each with its "_key" mask.
class VectorEnv {
 public:
  VectorEnv(const std::string& preset, const std::string& config_json, int num_envs, int threads, bool same_step)
      : vec_(config_of(preset, config_json), checked_count(num_envs), 0, threads,
             same_step ? sim::Autoreset::kSameStep : sim::Autoreset::kNextStep),
        same_step_(same_step),
        shape_(vec_.env(0).observation_shape()),
        size_(static_cast<size_t>(vec_.observation_size())),
        as_uint8_(sim::observation_is_uint8(vec_.env(0).config().observation)) {
    const sim::EnvConfig& config = vec_.env(0).config();
    if (config.multi_agent_action || config.multi_agent_observation)
      throw InputError("HighwayVectorEnv batches one observation array and one action id per env, not a multi-agent "
                       "env's tuples: gymnasium.make_vec(\"sarad/intersection-multi-agent-v0\") gives Gymnasium's "
                       "SyncVectorEnv of them");
  }

  int num_envs() const { return vec_.size(); }

  py::tuple reset(std::optional<int64_t> seed) {
    if (seed) {
      const uint64_t s = checked_seed(*seed);
      py::gil_scoped_release release;
      vec_.reset(s);
    } else {
      py::gil_scoped_release release;
      vec_.reset_unseeded();
    }
    const sim::VecStep& r = last();
    py::dict info = infos();
    add_is_success([&](int i) { return r.is_success[i]; }, &info);  // where the reset info has it (parking)
    return py::make_tuple(batch(r, false), info);
  }

  py::tuple step(py::array_t<int64_t, py::array::c_style | py::array::forcecast> actions) {
    if (actions.ndim() != 1 || actions.shape(0) != num_envs())
      throw InputError("actions: expected shape (" + std::to_string(num_envs()) + ",), got " + shape_text(actions));
    actions_.resize(static_cast<size_t>(num_envs()));
    const int64_t* a = actions.data();
    for (int i = 0; i < num_envs(); ++i) actions_[i] = checked_action(a[i], vec_.env(i));
    const sim::VecStep* r = nullptr;
    {
      py::gil_scoped_release release;
      r = &vec_.step(actions_);
    }
    return results(*r);
  }

  // ContinuousAction envs: one row of values per env.
  py::tuple step_continuous(py::array_t<double, py::array::c_style | py::array::forcecast> actions) {
    const int size = sim::continuous_size(vec_.env(0).config().action);
    if (actions.ndim() != 2 || actions.shape(0) != num_envs() || actions.shape(1) != size)
      throw InputError("actions: expected shape (" + std::to_string(num_envs()) + ", " + std::to_string(size) +
                       "), got " + shape_text(actions));
    values_.resize(static_cast<size_t>(num_envs()));
    const double* a = actions.data();
    for (int i = 0; i < num_envs(); ++i) {
      values_[i].size = size;
      for (int k = 0; k < size; ++k) values_[i].values[k] = a[static_cast<size_t>(i) * size + k];
    }
    const sim::VecStep* r = nullptr;
    {
      py::gil_scoped_release release;
      r = &vec_.step(values_);
    }
    return results(*r);
  }


 private:
  // A step's batch: observations, rewards, flags, infos.
  py::tuple results(const sim::VecStep& r) {
    py::dict info = infos();
    // is_success of the step's info, or where same-step autoreset began a new
    // episode of its reset's (Gymnasium 1.1's info there is the reset's)
    add_is_success([&](int i) { return same_step_ && r.done(i) ? r.reset_is_success[i] : r.is_success[i]; }, &info);
    if (same_step_) add_final(r, &info);
    return py::make_tuple(batch(r, false), py::array_t<double>(r.reward.size(), r.reward.data()),
                          flags(r.terminated), flags(r.truncated), info);
  }

  static int checked_count(int num_envs) {
    if (num_envs < 1) throw InputError("num_envs must be >= 1, got " + std::to_string(num_envs));
    return num_envs;
  }
  static std::string shape_text(const py::array& a) {
    std::string s = "(";
    for (py::ssize_t d = 0; d < a.ndim(); ++d) s += std::to_string(a.shape(d)) + (a.ndim() == 1 ? "," : d + 1 < a.ndim() ? ", " : "");
    return s + ")";
  }

  // The reset results live in the same buffers as a step's.
  const sim::VecStep& last() const { return vec_.last(); }

  // The step's (or its final) observations: all envs' (env < 0), or env's alone.
  py::array batch(const sim::VecStep& r, bool final, int env = -1) const {
    const size_t at = env < 0 ? 0 : static_cast<size_t>(env) * size_;
    const int count = env < 0 ? num_envs() : 0;
    if (!r.float64_observation.empty())
      return observation_array((final ? r.final_float64_observation : r.float64_observation).data() + at, shape_, count);
    return observation_array((final ? r.final_observation : r.observation).data() + at, shape_, as_uint8_, count);
  }
  static py::array_t<bool> flags(const std::vector<uint8_t>& v) {
    py::array_t<bool> out(static_cast<py::ssize_t>(v.size()));
    bool* p = out.mutable_data();
    for (size_t i = 0; i < v.size(); ++i) p[i] = v[i] != 0;
    return out;
  }
  py::array_t<bool> all_true() const {
    py::array_t<bool> out(num_envs());
    std::fill(out.mutable_data(), out.mutable_data() + num_envs(), true);
    return out;
  }
  template <typename T, typename F>
  py::array_t<T> column(F value) const {
    py::array_t<T> out(num_envs());
    T* p = out.mutable_data();
    for (int i = 0; i < num_envs(); ++i) p[i] = value(i);
    return out;
  }

  // info of every env's current state: where a step ended, or where a
  // reset began (each env has every key, so every mask is all true)
  py::dict infos() {
    py::dict d;
    d["speed"] = column<double>([&](int i) { return ego(i).speed; });
    d["_speed"] = all_true();
    d["crashed"] = column<bool>([&](int i) { return ego(i).crashed; });
    d["_crashed"] = all_true();
    terms_.resize(static_cast<size_t>(num_envs()));
    for (int i = 0; i < num_envs(); ++i) terms_[i] = vec_.env(i).reward_terms();
    if (!vec_.env(0).reward_term_names().empty()) {  // the envs with _rewards
      d["rewards"] = rewards_of(terms_, all_true(), [](int) { return true; });
      d["_rewards"] = all_true();
    }
    if (!vec_.env(0).outcome().agents_rewards.empty()) add_agents(&d);
    return d;
  }
  const sim::Vehicle& ego(int i) { return vec_.env(i).state().ego(); }

  // info["agents_rewards"] and info["agents_terminated"] (intersection): object arrays of one tuple per env
  void add_agents(py::dict* d) {
    const std::vector<py::ssize_t> shape = {num_envs()};
    py::array rewards(py::dtype("O"), shape), terminated(py::dtype("O"), shape);
    for (int i = 0; i < num_envs(); ++i) {
      const sim::StepOutcome o = vec_.env(i).outcome();
      py::tuple r(o.agents_rewards.size()), t(o.agents_terminated.size());
      for (size_t k = 0; k < o.agents_rewards.size(); ++k) r[k] = o.agents_rewards[k];
      for (size_t k = 0; k < o.agents_terminated.size(); ++k) t[k] = static_cast<bool>(o.agents_terminated[k]);
      rewards.attr("__setitem__")(i, r);
      terminated.attr("__setitem__")(i, t);
    }
    (*d)["agents_rewards"] = rewards;
    (*d)["_agents_rewards"] = all_true();
    (*d)["agents_terminated"] = terminated;
    (*d)["_agents_terminated"] = all_true();
  }

  // {"collision_reward": array, "_collision_reward": mask, ...}; 0 where not `present`.
  template <typename Present>
  py::dict rewards_of(const std::vector<sim::RewardTerms>& terms, const py::array_t<bool>& mask, Present present) const {
    py::dict rewards;
    const auto term = [&](const char* name, double sim::RewardTerms::*field) {
      rewards[name] = column<double>([&](int i) { return present(i) ? terms[i].*field : 0.0; });
      rewards[(std::string("_") + name).c_str()] = mask;
    };
    for (const sim::RewardTermName& t : vec_.env(0).reward_term_names()) term(t.name, t.term);
    return rewards;
  }

  // info["is_success"] and its mask from each env's code(i) (1, 0, or -1
  // where its info has none); no key when none has
  template <typename Code>
  void add_is_success(Code code, py::dict* info) const {
    py::array_t<bool> mask = column<bool>([&](int i) { return code(i) >= 0; });
    const bool* m = mask.data();
    if (std::none_of(m, m + num_envs(), [](bool b) { return b; })) return;
    (*info)["is_success"] = column<bool>([&](int i) { return code(i) == 1; });
    (*info)["_is_success"] = mask;
  }

  // Gymnasium 1.1's same-step autoreset: the ended episodes' last
  // observations and infos under "final_obs" / "final_info".
  void add_final(const sim::VecStep& r, py::dict* info) const {
    py::array_t<bool> mask = flags(r.terminated);
    bool* m = mask.mutable_data();
    bool any = false;
    for (int i = 0; i < num_envs(); ++i) any |= (m[i] = r.done(i));
    if (!any) return;
    py::array final_obs(py::dtype("O"), std::vector<py::ssize_t>{num_envs()});
    py::list per_env;
    py::dict final_info;
    py::array_t<double> speed = column<double>([&](int i) { return m[i] ? r.speed[i] : 0.0; });
    py::array_t<bool> crashed = column<bool>([&](int i) { return m[i] && r.crashed[i]; });
    for (int i = 0; i < num_envs(); ++i) {
      py::object value = py::none();
      if (m[i]) value = batch(r, true, i);
      final_obs.attr("__setitem__")(i, value);
    }
    final_info["speed"] = speed;
    final_info["_speed"] = mask;
    final_info["crashed"] = crashed;
    final_info["_crashed"] = mask;
    if (!vec_.env(0).reward_term_names().empty()) {
      final_info["rewards"] = rewards_of(r.rewards, mask, [&](int i) { return m[i]; });
      final_info["_rewards"] = mask;
    }
    add_is_success([&](int i) { return m[i] ? r.is_success[i] : int8_t{-1}; }, &final_info);
    (*info)["final_obs"] = final_obs;
    (*info)["_final_obs"] = mask;
    (*info)["final_info"] = final_info;
    (*info)["_final_info"] = mask;
  }

  sim::VecEnv vec_;
  bool same_step_;
  std::vector<int> shape_;  // one env's observation
  size_t size_;             // its floats
  bool as_uint8_;           // uint8 observations (sim::observation_is_uint8)
  std::vector<int> actions_;
  std::vector<sim::ContinuousValues> values_;
  std::vector<sim::RewardTerms> terms_;  // scratch of infos()
};

}  // namespace

void bind_vector_env(py::module_& m) {
  py::class_<VectorEnv>(m, "VectorEnv", "N envs stepped together on a C++ thread pool, the GIL released.")
      .def(py::init<const std::string&, const std::string&, int, int, bool>(), py::arg("preset"),
           py::arg("config_json"), py::arg("num_envs"), py::arg("threads"), py::arg("same_step"))
      .def_property_readonly("num_envs", &VectorEnv::num_envs)
      .def("reset", &VectorEnv::reset, py::arg("seed") = py::none(),
           "(observations, infos); env i is seeded seed + i, or continues its own generator")
      .def("step_continuous", &VectorEnv::step_continuous, py::arg("actions"),
           "ContinuousAction values, shape (num_envs, size): (observations, rewards, terminated, truncated, infos)")
      .def("step", &VectorEnv::step, py::arg("actions"),
           "(observations, rewards, terminations, truncations, infos)");
}

}  // namespace sarad::python
