#include <cmath>

#include "base/error.h"
#include "expert/expert_policy.h"
#include "expert/rule_expert.h"
#include "python/core/bindings.h"

namespace sarad::python {

void bind_expert(py::module_& m) {
  m.attr("RULE_EXPERT_LOOKAHEAD") = expert::RuleExpertOptions{}.lookahead_steps;  // the default, declared once
  // The rule expert as the library's one policy concept (policy/policy.h).
  py::class_<expert::ExpertPolicy>(m, "RuleExpert", "The embedded rule expert (expert/rule_expert.h) as a policy.")
      .def(py::init([](int lookahead) {
             if (lookahead < 0) throw InputError("lookahead must be >= 0 policy steps, got " + std::to_string(lookahead));
             expert::RuleExpertOptions options;
             options.lookahead_steps = lookahead;
             return std::make_unique<expert::ExpertPolicy>(std::make_shared<expert::RuleExpert>(options));
           }),
           py::arg("lookahead") = expert::RuleExpertOptions{}.lookahead_steps)
      .def(
          "act",
          [](expert::ExpertPolicy& rule, const Env& env) {
            py::gil_scoped_release release;
            return rule.decide(env.sim()).action;
          },
          py::arg("env"), "The expert's action for the env's current state.")
      .def(
          "decide",
          [](expert::ExpertPolicy& rule, const Env& env) {
            policy::Decision d;
            {
              py::gil_scoped_release release;
              d = rule.decide(env.sim());
            }
            py::dict out;
            out["action"] = d.action;
            out["source"] = d.source;
            out["risk"] = std::isnan(d.risk) ? py::object(py::none()) : py::object(py::float_(d.risk));
            out["note"] = d.note;
            return out;
          },
          py::arg("env"), "The decision for the env's current state: action, source, risk (None), note (the rationale).");
}

}  // namespace sarad::python
