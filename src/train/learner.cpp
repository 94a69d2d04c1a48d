#include "train/learner.h"

#include <nlohmann/json.hpp>

#include "base/rng.h"
#include "rl/dagger.h"
#include "rl/dqn_learner.h"
#include "rl/ppo.h"
#include "sim/vec_env.h"

namespace sarad::train {

namespace {

// What the run sets around its DQN learner.
rl::DqnRun dqn_run(const TrainConfig& c) {
  rl::DqnRun r;
  r.n_envs = c.run.n_envs;
  r.total_steps = c.run.total_timesteps;
  r.penalty_share = c.shield.penalty_share;
  r.learner_threads = c.run.learner_threads;
  return r;
}

}  // namespace

std::unique_ptr<rl::Algorithm> make_learner(const TrainConfig& c, rl::BatchCompanion* companion) {
  const uint64_t seed = c.run.seed;
  if (c.algorithm.name == AlgorithmName::kDagger)
    return std::make_unique<rl::DaggerLearner>(c.algorithm.dagger, obs_dim_of(c), action_count_of(c), c.run.total_timesteps,
                                               stream_seed(seed, kStreamTorch), stream_seed(seed, kStreamExploration));
  if (c.algorithm.name == AlgorithmName::kPpo)
    return std::make_unique<rl::PpoLearner>(c.algorithm.ppo, obs_dim_of(c), action_count_of(c), c.run.n_envs,
                                            c.run.total_timesteps, stream_seed(seed, kStreamTorch),
                                            stream_seed(seed, kStreamExploration));
  return std::make_unique<rl::DqnLearner>(c.agent, dqn_run(c), obs_dim_of(c), action_count_of(c),
                                          stream_seed(seed, kStreamTorch), stream_seed(seed, kStreamExploration),
                                          stream_seed(seed, kStreamReplay), companion);
}

Learner::Learner(const Run& run, rl::BatchCompanion* companion)
    : run_(run), algorithm_(make_learner(run.config, companion)) {}

// The slots the learner leaves to the expert keep source kExpert (the
// expert stage answers them).
void Learner::act(Round* round) {
  const size_t n = round->turns.size();
  choices_.resize(n);
  algorithm_->act(round->observations, static_cast<int>(n), round->first_step, choices_.data());
  for (size_t i = 0; i < n; ++i) {
    Turn& turn = round->turns[i];
    const rl::Choice& c = choices_[i];
    turn.epsilon = c.epsilon;
    turn.source = c.source;
    turn.label = c.label;
    turn.teacher_action = -1;
    turn.teacher_values.clear();
    if (c.source != rl::ActionSource::kExpert) turn.action = c.action;
  }
}

int Learner::update() { return algorithm_->update(run_.counts.step); }

void Learner::after_step(Round* round, size_t env) {
  const Turn& turn = round->turns[env];
  const sim::VecStep& r = *round->result;
  const int i = static_cast<int>(env);
  if (turn.penalized_proposal) {
    // the proposal the shield replaced, as a terminal transition with the penalty reward
    rl::Transition penalty;
    penalty.env = i;
    penalty.obs = penalty.next_obs = turn.obs;
    penalty.action = *turn.penalized_proposal;
    penalty.source = rl::ActionSource::kShield;
    penalty.reward = static_cast<float>(run_.config.shield.penalty_reward);
    penalty.terminated = penalty.penalty = true;
    algorithm_->observe(penalty);
  }
  rl::Transition t;
  t.env = i;
  t.obs = turn.obs;
  t.action = turn.action;
  t.source = turn.source;
  t.reward = static_cast<float>(turn.reward);
  t.next_obs = r.next_observation(i, obs_dim_of(run_.config));
  t.terminated = r.terminated[i];
  t.truncated = r.truncated[i];
  t.teacher_action = turn.teacher_action;
  t.teacher_values = turn.teacher_values.empty() ? nullptr : turn.teacher_values.data();
  algorithm_->observe(t);
}

void Learner::summary(nlohmann::json* out) const {
  const TrainConfig& c = run_.config;
  (*out)["algorithm"] = algorithm_name(c.algorithm.name);
  (*out)["exploration"] = c.algorithm.name == AlgorithmName::kPpo      ? "policy"
                          : c.algorithm.name == AlgorithmName::kDagger ? "teacher"
                          : c.agent.exploration.expert                 ? "expert"
                                                                       : "random";
  const nlohmann::json own = nlohmann::json::parse(algorithm_->summary_json());
  if (c.algorithm.name == AlgorithmName::kPpo) {
    (*out)["ppo"] = own;
  } else if (c.algorithm.name == AlgorithmName::kDagger) {
    out->update(own);  // "dagger"
  } else {
    out->update(own);  // replay_size (and penalty_replay_size) at the top, as before
  }
}

}  // namespace sarad::train
