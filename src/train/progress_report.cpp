#include "train/progress_report.h"

#include <algorithm>
#include <cstdio>

#include "train/expert_stage.h"

namespace sarad::train {

void ProgressReport::after_step(Round* round, size_t env) {
  const TrainerCounts& counts = run_.counts;
  const int64_t step = counts.step, total = run_.config.run.total_timesteps;
  const bool log_due = step % run_.config.run.log_interval == 0;
  if (!log_due && !(run_.dir.has_files() && line_.terminal())) return;
  const double rate = (step - run_.session_first_step) / std::max(run_.clock() - run_.session_start, 1e-9);
  char line[320];
  std::snprintf(line, sizeof line,
                "step %lld/%lld  eps %.3f  episodes %lld  reward %.2f  collisions %.2f  expert calls %lld  %.0f steps/s  %s",
                static_cast<long long>(step), static_cast<long long>(total), round->turns[env].epsilon,
                static_cast<long long>(counts.episodes), counts.recent_reward, counts.recent_collision,
                static_cast<long long>(expert_ ? expert_->decisions() : 0), rate,
                eta_text(static_cast<double>(total - step), rate).c_str());
  if (log_due) {
    run_.dir.log(line);
  } else {
    line_.show(line);
  }
}

}  // namespace sarad::train
