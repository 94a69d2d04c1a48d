// Planner: the oracle ceiling of what a policy can reach in this env.
//
// Deterministic optimistic planning (Hren & Munos 2008) over the env's
// meta-actions (5, or intersection's 3) with the true simulator as its
// model: a best-first search that expands the leaf with the highest upper
// bound, its discounted reward so far plus the most the rest could add
// (gamma^d / (1 - gamma): the model's rewards are normalised to [0, 1],
// whatever the env's normalize_reward), for `budget` expansions of at most `horizon`
// policy steps, then takes the first action of the path whose discounted
// reward is highest. It maximises highway-env's own reward and reads the
// future: a reference, not a fair expert. With a margin it plans as if
// coming closer than that to another vehicle were a crash: a teacher whose
// plans keep room for a student's imperfect copy of them. With samples > 1
// it plans in that many copies of the state whose other drivers' hidden
// parameters (IDM exponent, lane-change timer) are drawn afresh, and takes
// the action best on average: its choices depend on what an observation
// shows, not on what only the simulator knows.
#pragma once

#include <cstdint>
#include <memory>

#include "base/key_table.h"
#include "expert/expert.h"

namespace sarad::expert {

struct PlannerOptions {
  int horizon = 8;     // [policy steps] deepest path searched
  int budget = 200;    // leaf expansions per decision (each simulates every available action once)
  double gamma = 0.9;  // discount of later rewards
  // [m] a simulated step ending with another vehicle's bumper nearer than
  // this to the ego's, in its lane band (sim::too_close), ends the path as a
  // crash does (0: only crashes)
  double margin = 0;
  // copies of the state with the other drivers' delta ~ U(DELTA_RANGE) and
  // timer ~ U(0, LANE_CHANGE_DELAY) redrawn, each searched with `budget`,
  // their root action values averaged (1: the true state alone)
  int samples = 1;
};

// The options' [expert] keys (a teacher of DAgger: kind = "planner").
inline const KeyTable<PlannerOptions>& planner_keys() {
  using P = PlannerOptions;
  static const KeyTable<P> keys = {
      whole_key<P>("planner_horizon", [](auto& p) -> auto& { return p.horizon; }, 1, 64, "4", "planner: deepest path searched [policy steps]"),
      whole_key<P>("planner_budget", [](auto& p) -> auto& { return p.budget; }, 1, 1 << 20, "50", "planner: leaf expansions per decision"),
      real_key<P>("planner_gamma", [](auto& p) -> auto& { return p.gamma; }, Range::kUnit, "0.8", "planner: discount of later rewards"),
      whole_key<P>("planner_samples", [](auto& p) -> auto& { return p.samples; }, 1, 1024, "4", "planner: copies of the state with the other drivers' hidden parameters redrawn, their action values averaged (1: the true state)"),
      real_key<P>("planner_margin", [](auto& p) -> auto& { return p.margin; }, Range::kNonNegative, "5.0", "planner: a step ending nearer than this to another vehicle ends its path as a crash [m] (0: crashes only)"),
  };
  return keys;
}

class Planner : public Expert {
 public:
  // Throws InputError on options out of range.
  explicit Planner(PlannerOptions options = {});
  ~Planner() override;

  std::string name() const override { return "planner"; }
  // Throws InputError for an env whose rewards are not normalised.
  Decision decide(const DecisionContext& context) override;
  std::optional<Reflection> reflect(const CollisionContext&) override { return std::nullopt; }

  int64_t steps_simulated() const { return steps_simulated_; }  // policy steps, all decisions so far

 private:
  PlannerOptions options_;
  std::unique_ptr<sim::HighwayEnv> scratch_;  // the model: a copy of the env
  int64_t steps_simulated_ = 0;
  // The best discounted reward found after each first action from `root`
  // (an unavailable action: IDLE's), the first action of the first path of
  // the highest, and the deepest path searched.
  struct Search {
    std::vector<double> values;
    int best_action = sim::kIdle;
    int depth = 0;
  };
  Search search(const sim::EnvState& root);
};

}  // namespace sarad::expert
