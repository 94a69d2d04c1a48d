#include "rl/dqn_learner.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

namespace sarad::rl {

DqnLearner::DqnLearner(const DqnLearnerOptions& options, const DqnRun& run, int obs_dim, int num_actions,
                       uint64_t torch_seed, uint64_t exploration_seed, uint64_t replay_seed, BatchCompanion* companion)
    : options_(options),
      run_(run),
      obs_dim_(obs_dim),
      agent_(options.dqn, obs_dim, num_actions, torch_seed),
      exploration_(options.exploration, options.learning_starts, run.total_steps, exploration_seed, num_actions),
      replay_(options.buffer_size, obs_dim),
      windows_(static_cast<size_t>(run.n_envs), NStepWindow(options.n_step, options.dqn.gamma)),
      companion_(companion),
      threads_(companion ? run.learner_threads : 1),
      replay_rng_(replay_seed) {
  if (options.prioritized_replay) prioritized_ = std::make_unique<PrioritizedReplay>(options.buffer_size, options.priority);
  if (run.penalty_share > 0) {
    const int capacity = std::max(1, static_cast<int>(std::lround(run.penalty_share * options.buffer_size)));
    penalty_replay_ = std::make_unique<ReplayBuffer>(capacity, obs_dim);
  }
}

// Each env's source from the schedule, in env order; the agent's greedy
// actions, where it decides, in one batched forward pass.
void DqnLearner::act(const float* obs, int n, int64_t first_step, Choice* out) {
  agent_rows_.clear();
  agent_obs_.clear();
  for (int i = 0; i < n; ++i) {
    const ExplorationChoice c = exploration_.choose(first_step + i);
    out[i] = {c.action, c.source, c.epsilon};
    if (c.source != ActionSource::kAgent) continue;
    agent_rows_.push_back(i);
    const float* row = obs + static_cast<size_t>(i) * obs_dim_;
    agent_obs_.insert(agent_obs_.end(), row, row + obs_dim_);
  }
  if (agent_rows_.empty()) return;
  agent_actions_.resize(agent_rows_.size());
  agent_.greedy_actions(agent_obs_.data(), static_cast<int>(agent_rows_.size()), agent_actions_.data());
  for (size_t k = 0; k < agent_rows_.size(); ++k) out[agent_rows_[k]].action = agent_actions_[k];
}

// Adds a transition to the replay buffer (and its priority).
void DqnLearner::store(const float* obs, int action, float reward, const float* next_obs, bool terminated,
                       ActionSource source, int steps) {
  const int index = replay_.add(obs, action, reward, next_obs, terminated, source, steps);
  if (prioritized_) prioritized_->added(index);
}

void DqnLearner::observe(const Transition& t) {
  if (t.penalty) {
    if (penalty_replay_) {
      penalty_replay_->add(t.obs, t.action, t.reward, t.next_obs, true, t.source);
    } else {
      store(t.obs, t.action, t.reward, t.next_obs, true, t.source, 1);
    }
    return;
  }
  // (n-step runs store a step's transition only once it is complete)
  for (const NStepTransition& n : windows_[static_cast<size_t>(t.env)].push(
           t.obs, obs_dim_, t.action, t.source, t.reward, t.next_obs, t.terminated, t.terminated || t.truncated))
    store(n.obs.data(), n.action, n.reward, n.next_obs.data(), n.terminated, n.source, n.steps);
}

// One gradient step on a batch of the replay buffer (its last
// `penalty_rows` rows from the penalty buffer), the companion's beside it.
void DqnLearner::gradient_step(int64_t step, int penalty_rows) {
  const DqnLearnerOptions& o = options_;
  if (prioritized_) {
    std::vector<float> weights;
    prioritized_->sample(o.batch_size - penalty_rows, replay_.size(), prioritized_->beta_at(step, run_.total_steps),
                         &replay_rng_, &sampled_, &weights);
    replay_.gather(sampled_, &batch_);
    batch_.weight = std::move(weights);
  } else {
    replay_.sample(o.batch_size - penalty_rows, &replay_rng_, &batch_);
  }
  if (penalty_rows > 0) {
    penalty_replay_->sample(penalty_rows, &replay_rng_, &penalty_batch_);
    append_rows(penalty_batch_, &batch_);
  }
  bool companion_step = false;
  const std::vector<float> bonus =
      companion_ ? companion_->bonus(batch_, replay_, &replay_rng_, &companion_step) : std::vector<float>{};
  // the two share nothing: the Q-network and the companion train at once
  // on the learner threads (the results do not depend on it)
  threads_.run(companion_step ? 2 : 1, [&](int learner) {
    if (learner == 0) {
      const UpdateStats stats = agent_.update(batch_, bonus);
      if (prioritized_) prioritized_->update(sampled_, stats.td_error);  // the replay buffer's rows come first
    } else {
      companion_->train_step();
    }
  });
}

DqnDue dqn_due(const DqnLearnerOptions& o, int n_envs, int64_t step) {
  const int64_t rounds = (step + n_envs - 1) / n_envs;
  DqnDue due;
  if (step > o.learning_starts && rounds % o.train_freq == 0)
    due.gradient_steps = o.gradient_steps >= 0 ? o.gradient_steps : o.train_freq * n_envs;
  due.sync_target = rounds % std::max(o.target_update_interval / n_envs, 1) == 0;
  return due;
}

int DqnLearner::update(int64_t step) {
  const DqnLearnerOptions& o = options_;
  const DqnDue due = dqn_due(o, run_.n_envs, step);
  int steps_taken = 0;
  if (due.gradient_steps > 0 && replay_.size() > 0) {
    // penalty_share runs: the batch's last rows are penalty transitions (none until the first)
    const int penalty_rows = penalty_replay_ && penalty_replay_->size() > 0
                                 ? static_cast<int>(std::lround(run_.penalty_share * o.batch_size))
                                 : 0;
    for (; steps_taken < due.gradient_steps; ++steps_taken) gradient_step(step, penalty_rows);
  }
  if (due.sync_target) agent_.sync_target();
  return steps_taken;
}

// The section names are those of the trainer that owned these parts before
// (format 3), so its checkpoints load.
void DqnLearner::save(Sections* s) const {
  (*s)["exploration.v1.rng"] = exploration_.save();
  std::ostringstream rng, a, r;
  rng << replay_rng_;
  (*s)["trainer.v1.replay_rng"] = rng.str();
  agent_.save(a);
  replay_.save(r);
  (*s)["agent.v1"] = a.str();
  (*s)["replay.v2"] = r.str();
  for (size_t i = 0; i < windows_.size(); ++i) {
    std::ostringstream w;
    windows_[i].save(w);
    (*s)["nstep.v1." + std::to_string(i)] = w.str();
  }
  if (prioritized_) {
    std::ostringstream p;
    prioritized_->save(p);
    (*s)["prioritized.v1"] = p.str();
  }
  if (penalty_replay_) {
    std::ostringstream p;
    penalty_replay_->save(p);
    (*s)["penalty_replay.v1"] = p.str();
  }
}

void DqnLearner::load(const Sections& s) {
  exploration_.load(section_of(s, "exploration.v1.rng"));
  {
    std::istringstream r(section_of(s, "trainer.v1.replay_rng"));
    r >> replay_rng_;
    if (!r) throw CorruptData("replay random generator state");
  }
  std::istringstream a(section_of(s, "agent.v1")), r(section_of(s, "replay.v2"));
  agent_.load(a);
  replay_.load(r);
  for (size_t i = 0; i < windows_.size(); ++i) {
    std::istringstream w(section_of(s, "nstep.v1." + std::to_string(i)));
    windows_[i].load(w);
  }
  if (prioritized_) {
    std::istringstream p(section_of(s, "prioritized.v1"));
    prioritized_->load(p);
  }
  if (penalty_replay_) {
    std::istringstream p(section_of(s, "penalty_replay.v1"));
    penalty_replay_->load(p);
  }
}

std::string DqnLearner::summary_json() const {
  nlohmann::json out = {{"replay_size", replay_.size()}};
  if (penalty_replay_) out["penalty_replay_size"] = penalty_replay_->size();
  return out.dump();
}

}  // namespace sarad::rl
