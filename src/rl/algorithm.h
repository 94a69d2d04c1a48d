// The learner of a training run (module rl): one interface for every
// algorithm, so that the trainer, the shield, the expert, checkpoints and
// evaluation serve each the same way (after pytorch-cpp-rl's Algorithm).
//
// The trainer drives it in lockstep rounds over its n_envs envs:
//   act(observations of the round)          one batched decision
//   (the envs step)
//   per env, in order: observe(its step)
//   update(env steps done)                  once per round
// and saves it between rounds. Implementations: rl/dqn_learner.h (the
// paper's DQN and its levers), rl/ppo.h (PPO over the same rounds),
// rl/dagger.h (a student imitating the expert on the states it visits).
// No LibTorch here: implementations keep it in their .cpp files.
#pragma once

#include <cstdint>
#include <string>

#include "base/action_source.h"
#include "base/blob_file.h"

namespace sarad::rl {

// Who picks an env's action this round, and the action when it is known.
struct Choice {
  int action = 0;
  // kAgent: the learner's own action; kRandom: exploration's uniform draw;
  // kExpert: the caller asks its expert (and overwrites action and source).
  ActionSource source = ActionSource::kAgent;
  double epsilon = 0;  // the exploration rate of this step (0 for learners without one)
  // The caller also asks its expert to label this observation, whoever
  // drives, and passes the label back as Transition::teacher_action (DAgger).
  bool label = false;
};

// One env step as the learner sees it.
struct Transition {
  int env = 0;                     // which of the n_envs envs
  const float* obs = nullptr;      // obs_dim floats: the observation acted on
  int action = 0;                  // the executed action (the shield's replacement, if any)
  ActionSource source = ActionSource::kAgent;
  float reward = 0;                // as the learner should learn it (risk shaping applied)
  const float* next_obs = nullptr; // obs_dim floats: the state the step ended in (the final one when the episode ended)
  bool terminated = false;         // no bootstrap from next_obs
  bool truncated = false;          // the time limit ended the episode: bootstrap from next_obs
  // The shield's replaced proposal, never executed: a terminal transition
  // with the penalty reward (next_obs = obs), observed before the executed step.
  bool penalty = false;
  int teacher_action = -1;  // the expert's label of obs when the choice asked for one, else -1
  // With the label, the expert's value of every action (num_actions entries),
  // when it has values (the planner); else null.
  const double* teacher_values = nullptr;
};

class Algorithm {
 public:
  virtual ~Algorithm() = default;

  // The choices for the `n` envs 0..n-1 of a round, whose observations are
  // `obs` (n x obs_dim floats), at env steps first_step .. first_step + n - 1
  // (0-based). `out` gets n entries.
  virtual void act(const float* obs, int n, int64_t first_step, Choice* out) = 0;
  // One env's transition of the round just stepped.
  virtual void observe(const Transition& t) = 0;
  // Trains when it is due after the round that ended at env step `step`
  // (the env steps done so far, over all envs), once every env's
  // transition of the round is observed; returns the gradient steps it
  // took (0 when none were due).
  virtual int update(int64_t step) = 0;

  // The greedy action on one observation (evaluation).
  virtual int greedy_action(const float* obs) const = 0;

  // Its checkpoint sections (names carry their version). load throws
  // CorruptData when a section is missing or malformed.
  virtual void save(Sections* sections) const = 0;
  virtual void load(const Sections& sections) = 0;
  // Its part of summary.json: a JSON object's text.
  virtual std::string summary_json() const = 0;
};

}  // namespace sarad::rl
