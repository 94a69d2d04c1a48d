// The parts of a training run (module train) and the one interface the loop
// drives them through (train/trainer.cpp). A part is one concern of the run:
// the env driver, the learner, the expert, the shield, risk shaping, crash
// reflection, the memory writer, the LLM client, progress, the run record.
// Adding a training option means adding one part.
//
// The loop trains in lockstep rounds over the first n <= n_envs envs:
//   the env driver copies their observations; the learner chooses for each
//   every part's before_step(round), in part order (they may amend the choices)
//   the env driver steps the envs
//   per env, in env order: the loop counts its step, then every part's after_step
//   the learner's update
// and, between rounds, a checkpoint: every part's save, in part order (load
// likewise on resume, the run record first). At the end: every part's
// finish, the final checkpoint, summary.json from every part's summary,
// then every part's log_totals. The part order is the loop's
// (train/trainer.cpp says why); a part that needs another (the env driver's
// envs, the shield's risk) gets it at construction.
//
// Checkpoints: a part keeps its state in sections of its own (named
// "<what>.v<version>[.<detail>]", the version bumped when the layout
// changes); no two parts write the same name. load gets the whole
// checkpoint and throws CorruptData naming a missing or malformed section
// of its own; the loop turns that into an InputError naming the file.
#pragma once

#include <cstdint>
#include <functional>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <vector>

#include "base/action_source.h"
#include "base/blob_file.h"
#include "expert/expert.h"
#include "train/config.h"
#include "train/counts.h"
#include "train/run_directory.h"

namespace sarad::sim {
struct VecStep;
}

namespace sarad::train {

// Floats of one observation.
inline int obs_dim_of(const TrainConfig& c) {
  return c.env.observation.vehicles_count * static_cast<int>(c.env.observation.features.size());
}

// Actions the learner chooses among (check_env: a discrete action type).
inline int action_count_of(const TrainConfig& c) { return sim::discrete_action_count(c.env.action); }

// What the loop shares with its parts; they hold it by reference.
struct Run {
  const TrainConfig& config;
  const RunDirectory& dir;  // has_files() false: no files (benchmarks, tests)
  TrainerCounts counts;     // step and grad_steps: the loop's; episodes and their averages: the env driver's
  std::function<double()> clock;  // [s] a steady clock (a fixed one in tests)
  double session_start = 0;       // clock() when this session started
  int64_t session_first_step = 0; // counts.step then
  bool interrupted = false;       // this session stopped before the budget (request_stop, a refusing LLM server)
};

// One env's step of a round.
struct Turn {
  const float* obs = nullptr;  // obs_dim floats: the observation it is chosen on (valid for the round)
  int action = 0;              // the action to execute
  ActionSource source = ActionSource::kAgent;
  double epsilon = 0;          // the exploration rate it was chosen with
  bool label = false;          // the learner wants the expert's label of obs (DAgger), whoever drives
  int teacher_action = -1;     // that label, once the expert stage has asked
  std::vector<double> teacher_values;  // the expert's action values with the label (empty when it has none)
  // The proposal the shield replaced, which the learner learns as a penalty.
  std::optional<int> penalized_proposal;
  double reward = 0;           // after the step: the reward the learner learns (the env's, then shaped)
};

// An expert decision of the round.
struct ExpertCall {
  size_t env = 0;
  expert::DecisionContext context;
  expert::Decision decision;
};

struct Round {
  int64_t first_step = 0;                // env steps done before it
  std::vector<Turn> turns;               // its envs 0..n-1
  const float* observations = nullptr;   // n x obs_dim floats: the turns' obs in one block
  std::vector<ExpertCall> expert_calls;  // in env order
  const sim::VecStep* result = nullptr;  // after the step: the envs' (the env driver's)
};

class Part {
 public:
  virtual ~Part() = default;

  // Before the envs step; may amend round->turns.
  virtual void before_step(Round* /*round*/) {}
  // After the step of env `env` (run.counts.step counts it already).
  virtual void after_step(Round* /*round*/, size_t /*env*/) {}
  // The session's last round is done: settles what waits (before the final checkpoint).
  virtual void finish() {}

  // Its sections of a checkpoint (it may first write out what it buffers).
  virtual void save(Sections* /*sections*/) {}
  // REQUIRES: a fresh part. Throws CorruptData.
  virtual void load(const Sections& /*sections*/) {}
  // Its entries of summary.json (an object).
  virtual void summary(nlohmann::json* /*out*/) const {}
  // Its closing lines for train.log (runs with files), after summary.json.
  virtual void log_totals() const {}
};

}  // namespace sarad::train
