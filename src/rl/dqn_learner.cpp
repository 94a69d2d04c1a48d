#include "rl/dqn_learner.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

namespace sarad::rl {

DqnLearner::DqnLearner(const DqnLearnerOptions& options, int obs_dim, int num_actions, uint64_t torch_seed,
                       uint64_t exploration_seed, uint64_t replay_seed, BatchCompanion* companion)
    : options_(options),
      obs_dim_(obs_dim),
      agent_(options.dqn, obs_dim, num_actions, torch_seed),
      exploration_(options.exploration, exploration_seed, num_actions),
      replay_(options.buffer_size, obs_dim),
      windows_(static_cast<size_t>(options.n_envs), NStepWindow(options.n_step, options.dqn.gamma)),
      companion_(companion),
      threads_(companion ? options.learner_threads : 1),
      replay_rng_(replay_seed) {
  if (options.prioritized_replay) prioritized_ = std::make_unique<PrioritizedReplay>(options.buffer_size, options.priority);
  if (options.penalty_share > 0) {
    const int capacity = std::max(1, static_cast<int>(std::lround(options.penalty_share * options.buffer_size)));
    penalty_replay_ = std::make_unique<ReplayBuffer>(capacity, obs_dim);
  }
}

// Each env's source from the schedule, in env order; the agent's greedy
// action where the agent decides.
void DqnLearner::act(const float* obs, int n, int64_t first_step, Choice* out) {
  for (int i = 0; i < n; ++i) {
    const ExplorationChoice c = exploration_.choose(first_step + i);
    out[i] = {c.action, c.source, c.epsilon};
    if (c.source == ActionSource::kAgent) out[i].action = agent_.greedy_action(obs + static_cast<size_t>(i) * obs_dim_);
  }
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

int DqnLearner::update(int64_t step) {
  const DqnLearnerOptions& o = options_;
  int steps_taken = 0;
  if (step > o.learning_starts && step % o.train_freq == 0 && replay_.size() > 0) {
    // penalty_share runs: the batch's last rows are penalty transitions (none until the first)
    const int penalty_rows = penalty_replay_ && penalty_replay_->size() > 0
                                 ? static_cast<int>(std::lround(o.penalty_share * o.batch_size))
                                 : 0;
    for (int g = 0; g < o.gradient_steps; ++g) {
      if (prioritized_) {
        std::vector<float> weights;
        prioritized_->sample(o.batch_size - penalty_rows, replay_.size(),
                             prioritized_->beta_at(step, o.exploration.total_steps), &replay_rng_, &sampled_, &weights);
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
      ++steps_taken;
    }
  }
  if (step % o.target_update_interval == 0) agent_.sync_target();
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
