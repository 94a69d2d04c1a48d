#include "train/metrics.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "base/error.h"

namespace sarad::train {

void EpisodeTracker::start(int64_t episode, int64_t first_step, int lane, double now_seconds) {
  *this = EpisodeTracker{};
  episode_ = episode;
  first_step_ = first_step;
  lane_ = lane;
  start_seconds_ = now_seconds;
}

void EpisodeTracker::add_step(double reward, double forward_speed, int lane, rl::ActionSource source) {
  ++steps_;
  total_reward_ += reward;
  speed_sum_ += forward_speed;
  if (lane != lane_) ++lane_changes_;
  lane_ = lane;
  ++sources_[source_column(source)];
}

EpisodeRecord EpisodeTracker::finish(bool collision, double epsilon, int64_t last_step, double now_seconds) const {
  EpisodeRecord r;
  r.episode = episode_;
  r.first_step = first_step_;
  r.last_step = last_step;
  r.steps = steps_;
  r.total_reward = total_reward_;
  r.avg_reward = steps_ ? total_reward_ / steps_ : 0;
  r.collision = collision;
  r.mean_speed = steps_ ? speed_sum_ / steps_ : 0;
  r.lane_changes = lane_changes_;
  r.epsilon = epsilon;
  r.actions_by_source = sources_;
  r.wall_seconds = now_seconds - start_seconds_;
  return r;
}

const std::string& episodes_csv_header() {
  static const std::string header =
      "episode,first_step,last_step,steps,total_reward,avg_reward,collision,mean_speed,lane_changes,epsilon,"
      "agent_actions,expert_actions,random_actions,shield_actions,wall_seconds,run_seconds";
  return header;
}

namespace {
// The header of runs written before run_seconds.
const std::string& episodes_csv_header_v1() {
  static const std::string header = episodes_csv_header().substr(0, episodes_csv_header().rfind(','));
  return header;
}
}  // namespace

std::string episodes_csv_row(const EpisodeRecord& r) {
  char buf[512];
  std::snprintf(buf, sizeof buf, "%lld,%lld,%lld,%d,%.17g,%.17g,%d,%.17g,%d,%.17g,%d,%d,%d,%d,%.6f,%.3f",
                static_cast<long long>(r.episode), static_cast<long long>(r.first_step),
                static_cast<long long>(r.last_step), r.steps, r.total_reward, r.avg_reward, r.collision ? 1 : 0,
                r.mean_speed, r.lane_changes, r.epsilon, r.actions_by_source[0], r.actions_by_source[1],
                r.actions_by_source[2], r.actions_by_source[3], r.wall_seconds, r.run_seconds);
  return buf;
}

std::vector<EpisodeRecord> read_episodes_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open");
  std::string line;
  if (!std::getline(in, line) || (line != episodes_csv_header() && line != episodes_csv_header_v1()))
    throw InputError(path + ": not an episodes.csv (header)");
  const bool has_run_seconds = line == episodes_csv_header();
  std::vector<EpisodeRecord> rows;
  for (int number = 2; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    EpisodeRecord r;
    long long episode, first, last;
    int collision;
    double wall, run = std::numeric_limits<double>::quiet_NaN();
    const int fields = std::sscanf(line.c_str(), "%lld,%lld,%lld,%d,%lf,%lf,%d,%lf,%d,%lf,%d,%d,%d,%d,%lf,%lf", &episode,
                                   &first, &last, &r.steps, &r.total_reward, &r.avg_reward, &collision, &r.mean_speed,
                                   &r.lane_changes, &r.epsilon, &r.actions_by_source[0], &r.actions_by_source[1],
                                   &r.actions_by_source[2], &r.actions_by_source[3], &wall, &run);
    if (fields != (has_run_seconds ? 16 : 15)) throw InputError(path + ":" + std::to_string(number) + ": malformed row");
    r.episode = episode;
    r.first_step = first;
    r.last_step = last;
    r.collision = collision != 0;
    r.wall_seconds = wall;
    r.run_seconds = run;
    rows.push_back(r);
  }
  return rows;
}

Summary summarize(const std::vector<EpisodeRecord>& episodes, int64_t from_step) {
  Summary s;
  s.from_step = from_step;
  for (const EpisodeRecord& e : episodes) {
    if (e.first_step < from_step) continue;
    ++s.episodes;
    s.mean_steps += e.steps;
    s.mean_reward_per_step += e.avg_reward;
    s.mean_total_reward += e.total_reward;
    s.collision_rate += e.collision;
    s.mean_speed += e.mean_speed;
  }
  if (s.episodes > 0) {
    const double n = static_cast<double>(s.episodes);
    s.mean_steps /= n;
    s.mean_reward_per_step /= n;
    s.mean_total_reward /= n;
    s.collision_rate /= n;
    s.mean_speed /= n;
  }
  return s;
}

namespace {
// Two-sided 95 % Student t quantiles for 1..30 degrees of freedom.
constexpr double kT95[30] = {12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
                             2.201,  2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
                             2.080,  2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
}  // namespace

MeanCi mean_ci(const std::vector<double>& values) {
  MeanCi out;
  out.n = static_cast<int>(values.size());
  if (out.n == 0) return out;
  for (double v : values) out.mean += v;
  out.mean /= out.n;
  if (out.n < 2) return out;
  double ss = 0;
  for (double v : values) ss += (v - out.mean) * (v - out.mean);
  const double sd = std::sqrt(ss / (out.n - 1));
  const double t = out.n - 1 <= 30 ? kT95[out.n - 2] : 1.96;
  out.half_width = t * sd / std::sqrt(static_cast<double>(out.n));
  return out;
}

}  // namespace sarad::train
