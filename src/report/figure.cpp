#include "report/figure.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <sstream>

#include "base/error.h"
#include "base/files.h"

namespace sarad::report {
namespace {

constexpr int kPoints = 100;

struct Panel {
  const char* label;
  double (*value)(const train::EpisodeRecord&);
};
const Panel kPanels[] = {
    {"steps per episode", [](const train::EpisodeRecord& e) { return static_cast<double>(e.steps); }},
    {"reward per step", [](const train::EpisodeRecord& e) { return e.avg_reward; }},
    {"total reward per episode", [](const train::EpisodeRecord& e) { return e.total_reward; }},
};

// What the curves run against: the episode's end on it, and its label.
struct Axis {
  const char* stem;   // of the files: DIR/<stem>.png, DIR/<stem>/...
  const char* label;  // of the x axis
  double unit;        // one tick of the label in x's own unit
  double (*end)(const train::EpisodeRecord&);
};
const Axis kEnvSteps{"fig4", "env steps (thousands)", 1000,
                     [](const train::EpisodeRecord& e) { return static_cast<double>(e.last_step); }};
const Axis kWallClock{"fig4-wall", "wall-clock time of the run (minutes)", 60,
                      [](const train::EpisodeRecord& e) { return e.run_seconds; }};

// Mean of `value` over the episodes ending in (t - window, t] on `axis`; NaN for none.
double rolling(const std::vector<train::EpisodeRecord>& episodes, const Axis& axis, const Panel& p, double t,
               double window) {
  double sum = 0;
  int n = 0;
  for (const train::EpisodeRecord& e : episodes) {
    const double end = axis.end(e);
    if (end > t - window && end <= t) {
      sum += p.value(e);
      ++n;
    }
  }
  return n ? sum / n : std::numeric_limits<double>::quiet_NaN();
}

// Columns: x, then per panel mean, lowest and highest seed.
std::string variant_data(const std::vector<const RunMetrics*>& runs, const Axis& axis, double max_x) {
  std::ostringstream out;
  out << "# " << axis.label;
  for (const Panel& p : kPanels) out << " | " << p.label << ": mean low high";
  out << "\n";
  const double grid = max_x / kPoints, window = std::max(grid * 5, 1e-9);
  for (int j = 1; j <= kPoints; ++j) {
    const double t = grid * j;
    out << t;
    for (const Panel& p : kPanels) {
      double sum = 0, low = std::numeric_limits<double>::infinity(), high = -low;
      int n = 0;
      for (const RunMetrics* r : runs) {
        const double v = rolling(r->episodes, axis, p, t, window);
        if (std::isnan(v)) continue;
        sum += v;
        low = std::min(low, v);
        high = std::max(high, v);
        ++n;
      }
      if (n) {
        out << ' ' << sum / n << ' ' << low << ' ' << high;
      } else {
        out << " NaN NaN NaN";
      }
    }
    out << "\n";
  }
  return out.str();
}

std::string plot_commands(const std::vector<std::string>& variants, const Axis& axis) {
  const auto colour = [](size_t v) { return std::string(" lc rgb '") + series_style(v).colour + "'"; };
  std::ostringstream s;
  s << "set multiplot layout 3,1 title 'sarad: learning curves (mean over seeds, band: lowest to highest seed)'\n";
  for (size_t p = 0; p < std::size(kPanels); ++p) {
    s << "set ylabel '" << kPanels[p].label << "'\n";
    s << (p + 1 == std::size(kPanels) ? std::string("set xlabel '") + axis.label + "'\n" : "unset xlabel\n");
    s << "plot ";
    for (size_t v = 0; v < variants.size(); ++v) {
      const int mean = 2 + 3 * static_cast<int>(p);
      const std::string file = "'" + std::string(axis.stem) + "/" + variants[v] + ".dat'";
      const std::string x = "($1/" + std::to_string(axis.unit) + ")";
      s << (v ? ", " : "") << file << " using " << x << ":" << mean + 1 << ":" << mean + 2
        << " with filledcurves fs transparent solid 0.15 noborder" << colour(v) << " notitle, " << file
        << " using " << x << ":" << mean << " with lines lw 2" << colour(v) << " dt " << series_style(v).dash
        << " title '" << variants[v] << "'";
    }
    s << "\n";
  }
  s << "unset multiplot\n";
  return s.str();
}

}  // namespace

SeriesStyle series_style(size_t variant) {
  static constexpr const char* kColours[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
                                             "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
  constexpr size_t n = std::size(kColours);
  return {kColours[variant % n], 1 + static_cast<int>(variant / n)};
}

namespace {

void write_curves(const std::vector<RunMetrics>& runs, const std::string& dir, const Axis& axis) {
  namespace fs = std::filesystem;
  const std::string stem = axis.stem;
  fs::create_directories(dir + "/" + stem);
  std::vector<std::string> variants;
  double max_x = 1;
  for (const RunMetrics& r : runs) {
    if (std::find(variants.begin(), variants.end(), r.variant) == variants.end()) variants.push_back(r.variant);
    for (const train::EpisodeRecord& e : r.episodes) max_x = std::max(max_x, axis.end(e));
  }
  for (const std::string& v : variants) {
    std::vector<const RunMetrics*> of_variant;
    for (const RunMetrics& r : runs) {
      if (r.variant == v) of_variant.push_back(&r);
    }
    write_file_atomic(dir + "/" + stem + "/" + v + ".dat", variant_data(of_variant, axis, max_x));
  }
  const std::string body = plot_commands(variants, axis);
  const std::string script =
      "# Figure 4 against " + std::string(axis.label) + ", drawn by: cd " + dir + " && gnuplot " + stem + "/" + stem + ".gp\n"
      "set datafile missing 'NaN'\nset grid\nset key outside right top\n"
      "set terminal pngcairo size 1200,1300 font ',11'\nset output '" + stem + ".png'\n" + body +
      "set terminal svg size 1200,1300 font ',11' dynamic\nset output '" + stem + ".svg'\n" + body + "unset output\n";
  write_file_atomic(dir + "/" + stem + "/" + stem + ".gp", script);
  const std::string command = "cd '" + dir + "' && gnuplot " + stem + "/" + stem + ".gp > " + stem + "/gnuplot.log 2>&1";
  if (std::system(command.c_str()) != 0)
    throw InputError("gnuplot failed on " + dir + "/" + stem + "/" + stem + ".gp (see " + stem +
                     "/gnuplot.log; tools/install-deps.sh installs gnuplot-nox)");
}

}  // namespace

bool has_wall_clock(const std::vector<RunMetrics>& runs) {
  for (const RunMetrics& r : runs)
    for (const train::EpisodeRecord& e : r.episodes)
      if (std::isnan(e.run_seconds)) return false;
  return !runs.empty();
}

void write_fig4(const std::vector<RunMetrics>& runs, const std::string& dir) {
  write_curves(runs, dir, kEnvSteps);
  if (has_wall_clock(runs)) write_curves(runs, dir, kWallClock);
}

}  // namespace sarad::report
