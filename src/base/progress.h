// Progress of long work on stderr: on a terminal one line redrawn in place
// (at most every 0.5 s); otherwise plain lines at most every
// `plain_every_s` seconds (0: none), so CI logs stay readable.
#pragma once

#include <string>

namespace sarad {

class ProgressLine {
 public:
  explicit ProgressLine(double plain_every_s);
  bool terminal() const { return terminal_; }
  // Shows `text` when its interval has passed (`force`: now).
  void show(const std::string& text, bool force = false);
  // Moves past the line drawn in place, so the next output starts a line.
  void end();

 private:
  bool terminal_;
  double plain_every_s_;
  double last_ = 0;
  bool drawn_ = false;
};

// "ETA 42 s", "ETA 12 min", "ETA 1 h 05 min": `left` units at `per_second`
// ("ETA ?" before a rate is known).
std::string eta_text(double left, double per_second);

}  // namespace sarad
