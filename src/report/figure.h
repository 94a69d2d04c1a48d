// The paper's Figure 4: steps per episode, reward per step and total reward
// per episode against env steps (and against wall-clock time), one panel each; per variant the mean over
// seeds of a rolling mean (episodes ending in the last 5 % of the run), with
// a band from the lowest to the highest seed. Drawn by gnuplot.
#pragma once

#include <string>
#include <vector>

#include "report/tables.h"

namespace sarad::report {

// How the v-th variant's curve is drawn: one of 10 colours (Tableau 10) and,
// past every 10 variants, the next dash type, so no two variants look alike.
struct SeriesStyle {
  const char* colour;  // "#rrggbb"
  int dash;            // gnuplot dash type, 1 = solid
};
SeriesStyle series_style(size_t variant);

// Whether every episode of the runs recorded the run's wall time at its end
// (runs written before the run_seconds column did not).
bool has_wall_clock(const std::vector<RunMetrics>& runs);

// Writes DIR/fig4.png, DIR/fig4.svg and their data and script (DIR/fig4/*),
// the curves against env steps; with has_wall_clock, the same against the
// runs' wall-clock time in DIR/fig4-wall.{png,svg} (DIR/fig4-wall/*).
// Throws InputError when gnuplot fails or is missing.
void write_fig4(const std::vector<RunMetrics>& runs, const std::string& dir);

}  // namespace sarad::report
