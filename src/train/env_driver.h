// The env driver of a training run (module train, a part: train/part.h): the
// n_envs envs stepped in lockstep rounds (sim::VecEnv), each env's episode
// bookkeeping (episodes.csv, the run's episode counts) and its recent
// history (the frames crash reflection looks back on). Its sections:
// "env.v1.<i>" per env (its state, its episode so far, its history).
#pragma once

#include <cstddef>
#include <deque>
#include <utility>
#include <vector>

#include "sim/vec_env.h"
#include "train/metrics.h"
#include "train/part.h"

namespace sarad::train {

class EnvDriver : public Part {
 public:
  // `history`: the policy steps each env remembers (0: none).
  EnvDriver(Run& run, size_t history);

  size_t size() const { return slots_.size(); }
  sim::HighwayEnv& env(size_t i) { return envs_.env(static_cast<int>(i)); }
  // The start states and actions of env i's last policy steps in this
  // episode, oldest first.
  const std::deque<std::pair<sim::EnvState, int>>& history(size_t i) const { return slots_[i].history; }

  // Env i starts from seed + i (SB3's vector-env convention).
  void start_fresh();
  // A round over envs 0..n-1 after the run's steps so far: their turns and
  // observations (this driver's copy, valid for the round).
  void begin_round(size_t n, Round* round);
  // Steps the round's envs with their turns' actions; sets round->result
  // and each turn's reward.
  void step(Round* round);

  // Remembers each env's state and final action.
  void before_step(Round* round) override;
  // Env `env`'s episode: its step, and when it ended, its row of
  // episodes.csv and the next episode.
  void after_step(Round* round, size_t env) override;
  void save(Sections* sections) override;
  void load(const Sections& sections) override;
  void summary(nlohmann::json* out) const override;  // "n_envs"

 private:
  struct Slot {
    EpisodeTracker tracker;
    std::deque<std::pair<sim::EnvState, int>> history;
  };

  Run& run_;
  const size_t history_;
  sim::VecEnv envs_;
  std::vector<Slot> slots_;
  std::vector<float> observations_;  // this round's, n x obs_dim
  std::vector<int> actions_;         // this round's executed actions
};

}  // namespace sarad::train
