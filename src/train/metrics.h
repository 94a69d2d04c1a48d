// Per-episode records, their CSV file, and the summaries of the paper's
// tables (whole run, last N steps).
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "rl/replay_buffer.h"

namespace sarad::train {

// An episode's action counts as episodes.csv has them: agent, expert (its
// own answers, memory and fallback decisions), random, shield.
inline constexpr int kSourceColumns = 4;
constexpr int source_column(ActionSource s) {
  return is_expert(s) ? 1 : s == ActionSource::kRandom ? 2 : s == ActionSource::kShield ? 3 : 0;
}

struct EpisodeRecord {
  int64_t episode = 0;     // 0-based
  int64_t first_step = 0;  // env step of its first action (1-based)
  int64_t last_step = 0;   // env step of its last action
  int steps = 0;
  double total_reward = 0;
  double avg_reward = 0;   // total_reward / steps
  bool collision = false;
  double mean_speed = 0;   // mean forward speed v cos(heading) over its steps [m/s]
  int lane_changes = 0;    // changes of the ego's lane index
  double epsilon = 0;      // exploration rate at its end
  std::array<int, kSourceColumns> actions_by_source{};  // by source_column()
  double wall_seconds = 0;  // its own wall time [s]
  // the run's wall time at its end, earlier sessions included [s]; NaN in
  // runs written before the column existed
  double run_seconds = std::numeric_limits<double>::quiet_NaN();
};

// Accumulates one episode step by step.
class EpisodeTracker {
 public:
  void start(int64_t episode, int64_t first_step, int lane, double now_seconds);
  void add_step(double reward, double forward_speed, int lane, rl::ActionSource source);
  EpisodeRecord finish(bool collision, double epsilon, int64_t last_step, double now_seconds) const;
  // For checkpoints: a copy whose clock value c becomes now - c. Applied
  // before saving it turns the start time into the time already spent;
  // applied after loading it turns that back into a start time.
  EpisodeTracker with_flipped_clock(double now_seconds) const {
    EpisodeTracker t = *this;
    t.start_seconds_ = now_seconds - start_seconds_;
    return t;
  }

 private:
  int64_t episode_ = 0, first_step_ = 0;
  int steps_ = 0, lane_ = 0, lane_changes_ = 0;
  double total_reward_ = 0, speed_sum_ = 0, start_seconds_ = 0;
  std::array<int, kSourceColumns> sources_{};
};

const std::string& episodes_csv_header();
std::string episodes_csv_row(const EpisodeRecord& r);
// Reads an episodes.csv; throws InputError naming the file on a bad row.
std::vector<EpisodeRecord> read_episodes_csv(const std::string& path);

struct Summary {
  int64_t episodes = 0;
  int64_t from_step = 1;             // episodes that started at or after this step
  double mean_steps = 0;             // the paper's "length" / "runtime"
  double mean_reward_per_step = 0;   // mean over episodes of total / steps
  double mean_total_reward = 0;
  double collision_rate = 0;
  double mean_speed = 0;             // mean over episodes of their mean forward speed
};
Summary summarize(const std::vector<EpisodeRecord>& episodes, int64_t from_step);

// Mean and 95 % confidence half-width (Student t) of a sample.
struct MeanCi {
  double mean = 0;
  double half_width = 0;  // 0 for fewer than 2 values
  int n = 0;
};
MeanCi mean_ci(const std::vector<double>& values);

}  // namespace sarad::train
