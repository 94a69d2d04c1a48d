// The record of a training run (module train, a part: train/part.h): what
// the run is and how far it got, as its run directory shows it. Its
// sections: "config" (to_toml's text, which a resume compares against),
// "variant.v1" (the variant's name and note, when known) and
// "trainer.v1.counts" (TrainerCounts: the loop's steps, the env driver's
// episodes, the wall time of the sessions before). Its summary: the run's
// totals and the paper's metrics over episodes.csv.
#pragma once

#include "train/part.h"

namespace sarad::train {

class RunRecord : public Part {
 public:
  RunRecord(Run& run, VariantName variant) : run_(run), variant_(std::move(variant)) {}

  // REQUIRES: loaded before the other parts (they read run.counts).
  void save(Sections* sections) override;
  void load(const Sections& sections) override;
  void summary(nlohmann::json* out) const override;

 private:
  Run& run_;
  VariantName variant_;  // as summary.json names the run ("" when not known: a checkpoint of before)
};

}  // namespace sarad::train
