// The exploration schedule of a run (module rl): who picks each env step's
// action, the agent, the expert or a uniform random draw.
//
// Epsilon decays linearly from `initial_eps` to `final_eps` over the first
// `fraction` of the run (stable-baselines3's schedule). Before
// `learning_starts` every action is random, or the expert's with expert
// exploration. After it, with expert exploration the expert decides with
// probability epsilon (or its own decayed share, `expert_final_eps`), the
// rest of epsilon stays random; otherwise epsilon-greedy. The schedule owns
// its random stream, so a checkpoint of it continues the same draws.
#pragma once

#include <cstdint>
#include <optional>
#include <random>
#include <string>

#include "base/key_table.h"
#include "rl/replay_buffer.h"

namespace sarad::rl {

struct ExplorationOptions {
  double fraction = 0.1;      // share of the run over which epsilon decays
  double initial_eps = 1.0;
  double final_eps = 0.05;
  bool expert = false;        // epsilon-expert instead of epsilon-greedy
  std::optional<double> expert_final_eps;  // the expert's share decays to this floor instead
};

// The options' [agent] keys: stable-baselines3's names, and exploration =
// "random" | "expert".
inline const KeyTable<ExplorationOptions>& exploration_keys() {
  using E = ExplorationOptions;
  static const KeyTable<E> keys = {
      real_key<E>("exploration_fraction", [](auto& e) -> auto& { return e.fraction; }, Range::kUnit, "0.2", "share of the run over which epsilon decays"),
      real_key<E>("exploration_initial_eps", [](auto& e) -> auto& { return e.initial_eps; }, Range::kUnit, "0.9", "epsilon at the start"),
      real_key<E>("exploration_final_eps", [](auto& e) -> auto& { return e.final_eps; }, Range::kUnit, "0.1", "epsilon after the decay"),
      named_key<E>("exploration", [](auto& e) -> auto& { return e.expert; }, Names<bool>{{"random", false}, {"expert", true}}, "'expert'",
                   "\"random\": epsilon-greedy; \"expert\": with probability epsilon the expert decides"),
      real_key<E>("expert_final_eps", [](auto& e) -> auto& { return e.expert_final_eps; }, Range::kUnit, "0.01",
                  "the expert's share decays to this floor instead (the rest of epsilon stays random); unset: all of epsilon"),
  };
  return keys;
}

struct ExplorationChoice {
  ActionSource source = ActionSource::kAgent;  // kAgent: the caller's greedy action
  int action = 0;                              // the drawn action when kRandom
  double epsilon = 0;                          // epsilon at this step
};

class Exploration {
 public:
  // Exploration only for the first `learning_starts` steps; epsilon decays
  // over `fraction` of `total_steps` (the run's env steps).
  Exploration(ExplorationOptions options, int64_t learning_starts, int64_t total_steps, uint64_t seed, int num_actions);

  double epsilon_at(int64_t step) const;
  // The source of step `step` (0-based), drawing from the schedule's stream.
  ExplorationChoice choose(int64_t step);

  // The stream's state as text (checkpoints); load throws CorruptData.
  std::string save() const;
  void load(const std::string& text);

 private:
  double decayed(double final_eps, int64_t step) const;

  ExplorationOptions options_;
  int64_t learning_starts_, total_steps_;
  int num_actions_;
  std::mt19937_64 rng_;
};

}  // namespace sarad::rl
