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

// Mean of `value` over the episodes ending in (t - window, t]; NaN for none.
double rolling(const std::vector<train::EpisodeRecord>& episodes, const Panel& p, double t, double window) {
  double sum = 0;
  int n = 0;
  for (const train::EpisodeRecord& e : episodes) {
    if (e.last_step > t - window && e.last_step <= t) {
      sum += p.value(e);
      ++n;
    }
  }
  return n ? sum / n : std::numeric_limits<double>::quiet_NaN();
}

// Columns: step, then per panel mean, lowest and highest seed.
std::string variant_data(const std::vector<const RunMetrics*>& runs, int64_t max_steps) {
  std::ostringstream out;
  out << "# step";
  for (const Panel& p : kPanels) out << " | " << p.label << ": mean low high";
  out << "\n";
  const double grid = static_cast<double>(max_steps) / kPoints, window = std::max(grid * 5, 1.0);
  for (int j = 1; j <= kPoints; ++j) {
    const double t = grid * j;
    out << t;
    for (const Panel& p : kPanels) {
      double sum = 0, low = std::numeric_limits<double>::infinity(), high = -low;
      int n = 0;
      for (const RunMetrics* r : runs) {
        const double v = rolling(r->episodes, p, t, window);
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

std::string plot_commands(const std::vector<std::string>& variants) {
  const auto colour = [](size_t v) { return std::string(" lc rgb '") + series_style(v).colour + "'"; };
  std::ostringstream s;
  s << "set multiplot layout 3,1 title 'sarad: learning curves (mean over seeds, band: lowest to highest seed)'\n";
  for (size_t p = 0; p < std::size(kPanels); ++p) {
    s << "set ylabel '" << kPanels[p].label << "'\n";
    s << (p + 1 == std::size(kPanels) ? "set xlabel 'env steps (thousands)'\n" : "unset xlabel\n");
    s << "plot ";
    for (size_t v = 0; v < variants.size(); ++v) {
      const int mean = 2 + 3 * static_cast<int>(p);
      const std::string file = "'fig4/" + variants[v] + ".dat'";
      s << (v ? ", " : "") << file << " using ($1/1000):" << mean + 1 << ":" << mean + 2
        << " with filledcurves fs transparent solid 0.15 noborder" << colour(v) << " notitle, " << file
        << " using ($1/1000):" << mean << " with lines lw 2" << colour(v) << " dt " << series_style(v).dash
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

void write_fig4(const std::vector<RunMetrics>& runs, const std::string& dir) {
  namespace fs = std::filesystem;
  fs::create_directories(dir + "/fig4");
  std::vector<std::string> variants;
  int64_t max_steps = 1;
  for (const RunMetrics& r : runs) {
    if (std::find(variants.begin(), variants.end(), r.variant) == variants.end()) variants.push_back(r.variant);
    max_steps = std::max(max_steps, r.steps);
  }
  for (const std::string& v : variants) {
    std::vector<const RunMetrics*> of_variant;
    for (const RunMetrics& r : runs) {
      if (r.variant == v) of_variant.push_back(&r);
    }
    write_file_atomic(dir + "/fig4/" + v + ".dat", variant_data(of_variant, max_steps));
  }
  const std::string body = plot_commands(variants);
  const std::string script =
      "# Figure 4, drawn by: cd " + dir + " && gnuplot fig4/fig4.gp\n"
      "set datafile missing 'NaN'\nset grid\nset key outside right top\n"
      "set terminal pngcairo size 1200,1300 font ',11'\nset output 'fig4.png'\n" + body +
      "set terminal svg size 1200,1300 font ',11' dynamic\nset output 'fig4.svg'\n" + body + "unset output\n";
  write_file_atomic(dir + "/fig4/fig4.gp", script);
  const std::string command = "cd '" + dir + "' && gnuplot fig4/fig4.gp > fig4/gnuplot.log 2>&1";
  if (std::system(command.c_str()) != 0)
    throw InputError("gnuplot failed on " + dir + "/fig4/fig4.gp (see fig4/gnuplot.log; tools/install-deps.sh installs gnuplot-nox)");
}

}  // namespace sarad::report
