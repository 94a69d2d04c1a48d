#include "train/env_driver.h"

#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "base/binary_io.h"
#include "sim/state_io.h"

namespace sarad::train {

EnvDriver::EnvDriver(Run& run, size_t history)
    : run_(run),
      history_(history),
      envs_(run.config.env, run.config.run.n_envs, run.config.run.seed, run.config.run.env_threads),
      slots_(static_cast<size_t>(run.config.run.n_envs)) {}

void EnvDriver::start_fresh() {
  envs_.reset();
  for (size_t i = 0; i < slots_.size(); ++i)
    slots_[i].tracker.start(static_cast<int64_t>(i), 1, env(i).state().vehicles.front().lane, run_.clock());
}

void EnvDriver::begin_round(size_t n, Round* round) {
  const size_t width = static_cast<size_t>(obs_dim_of(run_.config));
  observations_.resize(n * width);
  for (size_t i = 0; i < n; ++i)
    std::copy(env(i).observation().begin(), env(i).observation().end(), observations_.begin() + i * width);
  round->first_step = run_.counts.step;
  round->turns.assign(n, Turn{});
  round->expert_calls.clear();
  round->result = nullptr;
  round->observations = observations_.data();
  for (size_t i = 0; i < n; ++i) round->turns[i].obs = observations_.data() + i * width;
}

void EnvDriver::before_step(Round* round) {
  if (history_ == 0) return;
  for (size_t i = 0; i < round->turns.size(); ++i) {
    std::deque<std::pair<sim::EnvState, int>>& h = slots_[i].history;
    h.emplace_back(env(i).state(), round->turns[i].action);
    if (h.size() > history_) h.pop_front();
  }
}

void EnvDriver::step(Round* round) {
  actions_.resize(round->turns.size());
  for (size_t i = 0; i < actions_.size(); ++i) actions_[i] = round->turns[i].action;
  const sim::VecStep& r = envs_.step(actions_);
  round->result = &r;
  for (size_t i = 0; i < actions_.size(); ++i) round->turns[i].reward = r.reward[i];
}

void EnvDriver::after_step(Round* round, size_t index) {
  const sim::VecStep& r = *round->result;
  const Turn& turn = round->turns[index];
  const int i = static_cast<int>(index);
  Slot& slot = slots_[index];
  TrainerCounts& counts = run_.counts;
  slot.tracker.add_step(r.reward[i], r.forward_speed[i], r.lane[i], turn.source);
  if (!r.done(i)) return;
  // the VecEnv has reset the env already
  const double now = run_.clock();
  EpisodeRecord record = slot.tracker.finish(r.crashed[i], turn.epsilon, counts.step, now);
  record.run_seconds = counts.prior_seconds + (now - run_.session_start);
  run_.dir.append("episodes.csv", episodes_csv_row(record) + "\n");
  slot.history.clear();
  counts.recent_reward = counts.episodes == 0 ? record.total_reward : 0.95 * counts.recent_reward + 0.05 * record.total_reward;
  counts.recent_collision = counts.episodes == 0 ? record.collision : 0.95 * counts.recent_collision + 0.05 * record.collision;
  ++counts.episodes;
  // episodes are numbered as they start: n_envs of them always run
  slot.tracker.start(counts.episodes + static_cast<int64_t>(slots_.size()) - 1, counts.step + 1,
                     env(index).state().vehicles.front().lane, run_.clock());
}

void EnvDriver::save(Sections* s) {
  const double now = run_.clock();
  for (size_t i = 0; i < slots_.size(); ++i) {
    const Slot& slot = slots_[i];
    std::ostringstream e;
    sim::write_state(e, envs_.env(static_cast<int>(i)).state());
    write_pod(e, slot.tracker.with_flipped_clock(now));
    write_pod(e, static_cast<uint64_t>(slot.history.size()));
    for (const auto& [state, action] : slot.history) {
      sim::write_state(e, state);
      write_pod(e, action);
    }
    (*s)["env.v1." + std::to_string(i)] = e.str();
  }
}

void EnvDriver::load(const Sections& s) {
  const double now = run_.clock();
  for (size_t i = 0; i < slots_.size(); ++i) {
    Slot& slot = slots_[i];
    const std::string name = "env.v1." + std::to_string(i);
    if (!s.count(name)) throw CorruptData("no " + name + " section (a run of another n_envs?)");
    std::istringstream e(s.at(name));
    envs_.env(static_cast<int>(i)).restore(sim::read_state(e));
    slot.tracker = read_pod<EpisodeTracker>(e).with_flipped_clock(now);
    const auto n = read_pod<uint64_t>(e);
    if (n > history_) throw CorruptData(name + ": implausible frame count");
    slot.history.clear();
    for (uint64_t k = 0; k < n; ++k) {
      sim::EnvState state = sim::read_state(e);
      slot.history.emplace_back(std::move(state), read_pod<int>(e));
    }
  }
}

void EnvDriver::summary(nlohmann::json* out) const { (*out)["n_envs"] = slots_.size(); }

}  // namespace sarad::train
