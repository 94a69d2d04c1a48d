#include "report/crashes.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "base/error.h"

namespace sarad::report {
namespace {

std::string percent(int64_t part, int64_t whole) {
  if (whole == 0) return "-";
  char text[32];
  std::snprintf(text, sizeof text, "%.0f %%", 100.0 * static_cast<double>(part) / static_cast<double>(whole));
  return text;
}

// Adds the run's reflections on crashes at or after `from_step`.
void add_reflections(const std::string& path, int64_t from_step, CrashCauses* row) {
  if (!std::filesystem::exists(path)) return;
  std::ifstream in(path);
  int number = 0;
  for (std::string line; std::getline(in, line);) {
    ++number;
    try {
      const nlohmann::json r = nlohmann::json::parse(line);
      if (r.at("step").get<int64_t>() < from_step) continue;
      const int action = r.at("crash_action").get<int>();
      const int steps_before = r.at("frames").get<int>() - r.at("frame").get<int>();
      if (action < 0 || action >= sim::kNumActions || steps_before < 1) throw InputError("crash_action or frame out of range");
      ++row->reflected;
      ++row->decisive_action[static_cast<size_t>(action)];
      ++row->steps_before[steps_before];
    } catch (const std::exception& e) {
      throw InputError(path + ":" + std::to_string(number) + ": not a reflection (" + e.what() + ")");
    }
  }
}

}  // namespace

std::vector<CrashCauses> crash_causes(const std::vector<RunMetrics>& runs) {
  std::vector<CrashCauses> rows;
  for (const RunMetrics& run : runs) {
    if (rows.empty() || rows.back().variant != run.variant) {
      rows.emplace_back();
      rows.back().variant = run.variant;
    }
    CrashCauses& row = rows.back();
    for (const train::EpisodeRecord& e : run.episodes) row.collisions += e.collision && e.last_step >= run.window_first_step;
    add_reflections(run.dir + "/reflections.jsonl", run.window_first_step, &row);
  }
  return rows;
}

std::string crash_causes_markdown(const std::vector<CrashCauses>& rows, int64_t window_steps) {
  std::string md =
      "# Crash causes: the last " + std::to_string(window_steps) +
      " steps\n\n"
      "Every collision of Table 3's window, summed over seeds, and the expert's reflection on it: the decisive action "
      "(where the shortest change of the last executed actions that avoids the crash in the simulator begins) as a "
      "share of the reflected collisions, and how many policy steps before the crash it was taken. Unreflected "
      "collisions are those no change within the reflection's depth avoided.\n\n"
      "| variant | collisions | reflected |";
  const auto add_cell = [&md](const std::string& text) { md.append(" ").append(text).append(" |"); };
  for (int a = 0; a < sim::kNumActions; ++a) add_cell(sim::action_name(a));
  md += " 1 step before | 2 steps | 3+ steps |\n|---|---|---|";
  for (int a = 0; a < sim::kNumActions + 3; ++a) md += "---|";
  md += "\n";
  for (const CrashCauses& r : rows) {
    md.append("| ").append(r.variant).append(" |");
    add_cell(std::to_string(r.collisions));
    add_cell(percent(r.reflected, r.collisions));
    for (int64_t n : r.decisive_action) add_cell(percent(n, r.reflected));
    int64_t three_or_more = 0;
    for (const auto& [steps, n] : r.steps_before) three_or_more += steps >= 3 ? n : 0;
    const auto count = [&r](int steps) { return r.steps_before.count(steps) ? r.steps_before.at(steps) : 0; };
    add_cell(percent(count(1), r.reflected));
    add_cell(percent(count(2), r.reflected));
    add_cell(percent(three_or_more, r.reflected));
    md += "\n";
  }
  return md;
}

}  // namespace sarad::report
