#include "report/tables.h"

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "base/error.h"
#include "base/files.h"

namespace sarad::report {
namespace {

struct PaperRow {
  const char* name;
  double length, reward, total;
};

// The paper's Tables 2 and 3 (Avg Length, Avg Reward, Total Reward).
constexpr PaperRow kPaperTable2[] = {{"Vanilla DQN", 21.5657, 0.9203, 20.6767}, {"SARAD-G", 22.0195, 0.9163, 20.8875},
                                     {"SARAD-DG", 22.5377, 0.9183, 21.3811},    {"SARAD-DGH", 22.5228, 0.9229, 21.5301},
                                     {"SARAD-DLH", 22.7478, 0.9132, 21.4075}};
constexpr PaperRow kPaperTable3[] = {{"Vanilla DQN", 23.2547, 0.9417, 22.5967}, {"SARAD-G", 24.3784, 0.9501, 23.8556},
                                     {"SARAD-DG", 24.4080, 0.9475, 23.8098},    {"SARAD-DGH", 24.3857, 0.9485, 23.8439},
                                     {"SARAD-DLH", 24.8768, 0.9479, 24.1935}};

std::string cell(const train::MeanCi& m, int decimals) {
  char text[64];
  if (m.n > 1) {
    std::snprintf(text, sizeof text, "%.*f ± %.*f", decimals, m.mean, decimals, m.half_width);
  } else {
    std::snprintf(text, sizeof text, "%.*f", decimals, m.mean);
  }
  return text;
}

}  // namespace

RunMetrics read_run(const std::string& run_dir, const std::string& variant, uint64_t seed) {
  const std::string summary_path = run_dir + "/summary.json";
  if (!std::filesystem::exists(summary_path)) throw InputError(run_dir + ": no summary.json (the run has not finished)");
  nlohmann::json summary;
  try {
    summary = nlohmann::json::parse(read_file(summary_path));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(summary_path + ": " + e.what());
  }
  RunMetrics r;
  r.variant = variant;
  r.seed = seed;
  r.dir = run_dir;
  r.steps = summary.value("steps", int64_t{0});
  const int64_t window = summary.value("window_steps", r.steps / 2);
  r.episodes = train::read_episodes_csv(run_dir + "/episodes.csv");
  const int64_t from = r.steps - window + 1;
  r.window_first_step = from;
  r.whole = train::summarize(r.episodes, 1);
  r.window = train::summarize(r.episodes, from);
  for (const train::EpisodeRecord& e : r.episodes) {
    const double shield = e.actions_by_source[train::source_column(ActionSource::kShield)];
    const double expert = e.actions_by_source[train::source_column(ActionSource::kExpert)];
    r.shield_whole += shield;
    r.expert_whole += expert;
    if (e.first_step >= from) {
      r.shield_window += shield;
      r.expert_window += expert;
    }
  }
  return r;
}

std::vector<VariantRow> variant_rows(const std::vector<RunMetrics>& runs, bool window) {
  std::vector<std::string> order;
  for (const RunMetrics& r : runs) {
    if (std::find(order.begin(), order.end(), r.variant) == order.end()) order.push_back(r.variant);
  }
  std::vector<VariantRow> rows;
  for (const std::string& v : order) {
    std::vector<double> steps, reward, total, collision, speed, shield, expert;
    for (const RunMetrics& r : runs) {
      if (r.variant != v) continue;
      const train::Summary& s = window ? r.window : r.whole;
      steps.push_back(s.mean_steps);
      reward.push_back(s.mean_reward_per_step);
      total.push_back(s.mean_total_reward);
      collision.push_back(s.collision_rate);
      speed.push_back(s.mean_speed);
      shield.push_back(window ? r.shield_window : r.shield_whole);
      expert.push_back(window ? r.expert_window : r.expert_whole);
    }
    rows.push_back({v, static_cast<int>(steps.size()), train::mean_ci(steps), train::mean_ci(reward), train::mean_ci(total),
                    train::mean_ci(collision), train::mean_ci(speed), train::mean_ci(shield), train::mean_ci(expert)});
  }
  return rows;
}

std::string table_markdown(const std::vector<VariantRow>& rows, int table) {
  std::string out =
      "| variant | seeds | steps / episode | reward / step | total reward / episode | collision rate | speed [m/s] | "
      "shield interventions | expert actions |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const VariantRow& r : rows) {
    out += "| " + r.variant + " | " + std::to_string(r.seeds) + " | " + cell(r.steps, 2) + " | " + cell(r.reward_per_step, 4) +
           " | " + cell(r.total_reward, 2) + " | " + cell(r.collision, 3) + " | " + cell(r.speed, 1) + " | " +
           cell(r.shield, 0) + " | " + cell(r.expert, 0) + " |\n";
  }
  out += "\nThe paper's Table " + std::to_string(table) + (table == 2 ? " (whole run)" : " (last 80,000 steps)") +
         ", for comparison:\n\n| model | Avg Length | Avg Reward | Total Reward |\n|---|---|---|---|\n";
  for (const PaperRow& p : table == 2 ? kPaperTable2 : kPaperTable3) {
    char line[160];
    std::snprintf(line, sizeof line, "| %s | %.4f | %.4f | %.4f |\n", p.name, p.length, p.reward, p.total);
    out += line;
  }
  return out;
}

std::string table_csv(const std::vector<VariantRow>& rows) {
  std::string out =
      "variant,seeds,steps_mean,steps_ci95,reward_per_step_mean,reward_per_step_ci95,total_reward_mean,total_reward_ci95,"
      "collision_rate_mean,collision_rate_ci95,speed_mean,speed_ci95,shield_interventions_mean,shield_interventions_ci95,"
      "expert_actions_mean,expert_actions_ci95\n";
  for (const VariantRow& r : rows) {
    char line[512];
    std::snprintf(line, sizeof line, "%s,%d,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.1f,%.1f,%.1f,%.1f\n",
                  r.variant.c_str(), r.seeds, r.steps.mean, r.steps.half_width, r.reward_per_step.mean,
                  r.reward_per_step.half_width, r.total_reward.mean, r.total_reward.half_width, r.collision.mean,
                  r.collision.half_width, r.speed.mean, r.speed.half_width, r.shield.mean, r.shield.half_width,
                  r.expert.mean, r.expert.half_width);
    out += line;
  }
  return out;
}

}  // namespace sarad::report
