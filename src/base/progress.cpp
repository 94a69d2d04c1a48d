#include "base/progress.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>

namespace sarad {
namespace {

double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

}  // namespace

ProgressLine::ProgressLine(double plain_every_s) : terminal_(::isatty(2) != 0), plain_every_s_(plain_every_s) {}

void ProgressLine::show(const std::string& text, bool force) {
  const double now = now_s();
  if (terminal_) {
    if (!force && now - last_ < 0.5) return;
    std::fprintf(stderr, "\r%s\033[K", text.c_str());
    drawn_ = true;
  } else {
    if (plain_every_s_ <= 0 || (!force && now - last_ < plain_every_s_)) return;
    std::fprintf(stderr, "%s\n", text.c_str());
  }
  std::fflush(stderr);
  last_ = now;
}

void ProgressLine::end() {
  if (drawn_) std::fprintf(stderr, "\n");
  drawn_ = false;
}

std::string eta_text(double left, double per_second) {
  if (!(per_second > 0) || !std::isfinite(left / per_second)) return "ETA ?";
  const double s = left / per_second;
  char text[48];
  if (s < 90) {
    std::snprintf(text, sizeof text, "ETA %.0f s", s);
  } else if (s < 5400) {
    std::snprintf(text, sizeof text, "ETA %.0f min", s / 60);
  } else {
    std::snprintf(text, sizeof text, "ETA %d h %02d min", static_cast<int>(s / 3600), static_cast<int>(std::fmod(s, 3600) / 60));
  }
  return text;
}

}  // namespace sarad
