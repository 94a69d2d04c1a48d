// Why the trained agents crash: per variant, the collisions of Table 3's
// window and the expert's reflection on each (reflections.jsonl). The
// reflection names the decisive action: where the shortest change of the
// last executed actions that avoids the crash in the simulator begins (the
// rule expert searches up to reflect_depth policy steps back). A collision
// without a reflection is one no such change avoided (or a run without an
// expert).
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "report/tables.h"
#include "sim/highway_env.h"

namespace sarad::report {

struct CrashCauses {
  std::string variant;
  int64_t collisions = 0;  // episodes of the window ending in a collision, over seeds
  int64_t reflected = 0;   // of them, with a reflection
  std::array<int64_t, sim::kNumActions> decisive_action{};  // reflected collisions by the action that caused them
  std::map<int, int64_t> steps_before;                      // ... by policy steps from that action to the crash
};

// One row per variant of `runs` (in their order), each run's reflections
// read from its directory. Throws InputError naming a corrupt
// reflections.jsonl line.
std::vector<CrashCauses> crash_causes(const std::vector<RunMetrics>& runs);

// Markdown: collisions, reflected share, the decisive actions' shares and
// how far back they were.
std::string crash_causes_markdown(const std::vector<CrashCauses>& rows, int64_t window_steps);

}  // namespace sarad::report
