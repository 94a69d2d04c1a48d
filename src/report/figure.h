// The paper's Figure 4: steps per episode, reward per step and total reward
// per episode against env steps, one panel each; per variant the mean over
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

// Writes DIR/fig4.png, DIR/fig4.svg and their data and script
// (DIR/fig4/*). Throws InputError when gnuplot fails or is missing.
void write_fig4(const std::vector<RunMetrics>& runs, const std::string& dir);

}  // namespace sarad::report
