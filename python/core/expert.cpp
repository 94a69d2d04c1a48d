#include "base/error.h"
#include "expert/rule_expert.h"
#include "python/core/bindings.h"

namespace sarad::python {

void bind_expert(py::module_& m) {
  m.attr("RULE_EXPERT_LOOKAHEAD") = expert::RuleExpertOptions{}.lookahead_steps;  // the default, declared once
  py::class_<expert::RuleExpert>(m, "RuleExpert", "The embedded rule expert (expert/rule_expert.h).")
      .def(py::init([](int lookahead) {
             if (lookahead < 0) throw InputError("lookahead must be >= 0 policy steps, got " + std::to_string(lookahead));
             expert::RuleExpertOptions options;
             options.lookahead_steps = lookahead;
             return std::make_unique<expert::RuleExpert>(options);
           }),
           py::arg("lookahead") = expert::RuleExpertOptions{}.lookahead_steps)
      .def(
          "act",
          [](expert::RuleExpert& rule, const Env& env) {
            py::gil_scoped_release release;
            return rule.decide(expert::context_of(env.sim(), 0)).action;
          },
          py::arg("env"), "The expert's action for the env's current state.");
}

}  // namespace sarad::python
