// The paper's Tables 2 and 3 from run directories: per variant, the mean and
// 95 % confidence interval over seeds of each run's metrics over the whole
// run (Table 2) and over its last window (Table 3: the last 80,000 steps,
// the last half of shorter runs).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "train/metrics.h"

namespace sarad::report {

struct RunMetrics {
  std::string variant;
  uint64_t seed = 0;
  std::string dir;  // the run directory
  int64_t steps = 0;
  int64_t window_first_step = 1;  // the first env step of the last window
  train::Summary whole, window;
  double shield_whole = 0, shield_window = 0;  // interventions (executed shield actions)
  double expert_whole = 0, expert_window = 0;  // expert actions executed
  std::vector<train::EpisodeRecord> episodes;
};

// Reads a finished run's episodes.csv and summary.json. Throws InputError.
RunMetrics read_run(const std::string& run_dir, const std::string& variant, uint64_t seed);

struct VariantRow {
  std::string variant;
  int seeds = 0;
  train::MeanCi steps, reward_per_step, total_reward, collision, speed, shield, expert;
};

// One row per variant, in the order they first appear.
std::vector<VariantRow> variant_rows(const std::vector<RunMetrics>& runs, bool window);

// Markdown: the rows (mean ± ci95), then the paper's table for comparison.
// `table` is 2 (whole run) or 3 (last window).
std::string table_markdown(const std::vector<VariantRow>& rows, int table);
std::string table_csv(const std::vector<VariantRow>& rows);

}  // namespace sarad::report
