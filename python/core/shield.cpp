#include <pybind11/stl.h>

#include <filesystem>

#include "python/core/bindings.h"
#include "safety/neural.h"
#include "safety/predictor.h"
#include "safety/shield.h"
#include "train/config.h"

namespace sarad::python {
namespace {

// The shield of `sarad eval --shield all`, built for the config of the env
// it screens (a predictor is made for one feature layout; another env's
// config rebuilds it, the counts carried over).
class Shield {
 public:
  static Shield load(const std::string& path, std::optional<double> threshold,
                     std::optional<double> high_risk_threshold) {
    Shield s;
    const double t = threshold.value_or(-1);
    if (std::filesystem::is_directory(path)) {
      const train::TrainConfig run = train::load_run_config(path);
      s.options_ = train::offline_shield_options(&run, "", t);
      s.build(run.env);
    } else {
      s.options_ = train::offline_shield_options(nullptr, path, t);
      if (s.options_.predictor_kind == safety::PredictorKind::kNeural) safety::require_neural_predictor();
    }
    if (high_risk_threshold) s.options_.high_risk_threshold = *high_risk_threshold;
    if (s.shield_) s.build(s.config_);
    return s;
  }

  double risk(const Env& env, int64_t action) {
    const int a = checked_action(action, env.sim());
    safety::Shield& shield = for_env(env);
    py::gil_scoped_release release;
    return shield.risk(safety::situation_of(env.sim()), a);
  }

  py::tuple screen(const Env& env, int64_t action) {
    const int a = checked_action(action, env.sim());
    safety::Shield& shield = for_env(env);
    safety::ShieldVerdict v;
    {
      py::gil_scoped_release release;
      v = shield.screen(safety::situation_of(env.sim()), a);
    }
    return py::make_tuple(v.action, v.risk, safety::shield_reason_name(v.reason));
  }

  py::dict stats() const {
    py::dict d;
    const safety::ShieldCounts c = shield_ ? static_cast<const safety::ShieldCounts&>(shield_->stats()) : safety::ShieldCounts{};
    d["screened"] = c.screened;
    d["interventions"] = c.interventions;
    d["emergency_braking"] = c.emergency_braking;
    d["lane_keeping"] = c.lane_keeping;
    d["lowest_risk"] = c.lowest_risk;
    return d;
  }

  // The options in force (a validated threshold resolved once built).
  const safety::ShieldOptions& options() const { return shield_ ? shield_->options() : options_; }

 private:
  void build(const sim::EnvConfig& config) {
    std::unique_ptr<safety::Shield> shield = safety::make_shield(options_, config, nullptr);
    if (shield_) static_cast<safety::ShieldCounts&>(shield->mutable_stats()) = shield_->stats();
    shield_ = std::move(shield);
    config_ = config;
  }
  safety::Shield& for_env(const Env& env) {
    if (!shield_ || !(config_ == env.sim().config())) build(env.sim().config());
    return *shield_;
  }

  safety::ShieldOptions options_;
  sim::EnvConfig config_;
  std::shared_ptr<safety::Shield> shield_;
};

}  // namespace

void bind_shield(py::module_& m) {
  py::class_<Shield>(m, "Shield", "The collision shield of `sarad eval --shield all` (safety/shield.h).")
      .def_static("load", &Shield::load, py::arg("path"), py::arg("threshold") = py::none(),
                  py::arg("high_risk_threshold") = py::none())
      .def("risk", &Shield::risk, py::arg("env"), py::arg("action"))
      .def("screen", &Shield::screen, py::arg("env"), py::arg("action"), "(executed_action, risk, reason)")
      .def_property_readonly("stats", &Shield::stats)
      .def_property_readonly("predictor", [](const Shield& s) { return s.options().predictor; })
      .def_property_readonly("threshold", [](const Shield& s) { return s.options().threshold; })
      .def_property_readonly("high_risk_threshold", [](const Shield& s) { return s.options().high_risk_threshold; });
}

}  // namespace sarad::python
