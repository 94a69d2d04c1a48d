#include "train/run_record.h"

#include <algorithm>
#include <nlohmann/json.hpp>
#include <vector>

#include "train/metrics.h"

namespace sarad::train {

using nlohmann::json;

namespace {

json summary_json(const Summary& s) {
  return {{"episodes", s.episodes},           {"from_step", s.from_step},
          {"mean_steps", s.mean_steps},       {"mean_reward_per_step", s.mean_reward_per_step},
          {"mean_total_reward", s.mean_total_reward}, {"collision_rate", s.collision_rate},
          {"mean_speed", s.mean_speed}};
}

}  // namespace

void RunRecord::save(Sections* s) {
  (*s)["config"] = to_toml(run_.config);
  if (!variant_.name.empty()) (*s)["variant.v1"] = json{{"name", variant_.name}, {"note", variant_.note}}.dump();
  TrainerCounts counts = run_.counts;
  counts.prior_seconds += run_.clock() - run_.session_start;
  (*s)["trainer.v1.counts"] = pod_section(counts);
}

void RunRecord::load(const Sections& s) {
  run_.counts = read_pod_section<TrainerCounts>(s, "trainer.v1.counts");
  if (s.count("variant.v1")) {  // checkpoints of before it keep no name
    try {
      const json v = json::parse(s.at("variant.v1"));
      variant_ = {v.at("name").get<std::string>(), v.at("note").get<std::string>()};
    } catch (const json::exception&) {
      throw CorruptData("variant section");
    }
  }
}

void RunRecord::summary(json* out) const {
  const TrainerCounts& counts = run_.counts;
  const std::vector<EpisodeRecord> episodes = read_episodes_csv(run_.dir.file("episodes.csv"));
  const int64_t total = counts.step;
  const int64_t window = std::min(run_.config.run.summary_window, total / 2);
  const double all_seconds = counts.prior_seconds + (run_.clock() - run_.session_start);
  out->update(json{
      {"total_timesteps", run_.config.run.total_timesteps},
      {"steps", counts.step},
      {"grad_steps", counts.grad_steps},
      {"episodes", episodes.size()},
      {"interrupted", run_.interrupted},
      {"whole_run", summary_json(summarize(episodes, 1))},
      {"last_window", summary_json(summarize(episodes, total - window + 1))},
      {"window_steps", window},
      {"wall_seconds", all_seconds},
      {"env_steps_per_s", counts.step / std::max(all_seconds, 1e-9)},
      {"grad_steps_per_s", counts.grad_steps / std::max(all_seconds, 1e-9)},
  });
  if (!variant_.name.empty()) (*out)["variant"] = variant_.name;
  if (!variant_.note.empty()) (*out)["variant_note"] = variant_.note;
}

}  // namespace sarad::train
