// The progress of a training run (module train, a part: train/part.h): one
// line after each env step, redrawn in place on a terminal (runs with
// files), and a train.log line every log_interval steps. No sections.
#pragma once

#include "base/progress.h"
#include "train/part.h"

namespace sarad::train {

class ExpertStage;

class ProgressReport : public Part {
 public:
  // `expert` (may be null; it must outlive this part) gives the expert calls.
  ProgressReport(const Run& run, const ExpertStage* expert) : run_(run), expert_(expert) {}

  void after_step(Round* round, size_t env) override;

 private:
  const Run& run_;
  const ExpertStage* expert_;
  ProgressLine line_{0};  // in place on a terminal; the log lines serve other outputs
};

}  // namespace sarad::train
