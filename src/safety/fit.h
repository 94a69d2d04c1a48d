// sarad fit-predictor: fit a predictor on a dataset's train split, choose
// its threshold on the validation split (5 % false-positive rate), and
// report it on the test split beside two baselines computed on the same
// rows: a time-to-collision rule and the label oracle (the action replayed
// in the simulator from the stored state, then the behaviour policy for the
// rest of the horizon, a few times).
#pragma once

#include <string>

#include "llm/settings.h"
#include "safety/dataset.h"
#include "safety/gbdt_lr.h"
#include "safety/neural.h"

namespace sarad::safety {

struct FitOptions {
  PredictorKind kind = PredictorKind::kGbdtLr;  // kLlm evaluates a served model
  GbdtLrOptions gbdt;
  NeuralOptions neural;
  int oracle_rollouts = 32;  // 4 leave the oracle coarse (ROC-AUC 0.835 vs 0.942 with 32)
  const llm::Settings* llm = nullptr;  // kind "llm"
  std::string fallback;                // kind "llm": the feature model answering on failures
};

// The layout of a predictor file; bumped whenever it changes.
inline constexpr int kPredictorFormat = 1;

// Everything that decides a fitted predictor besides its dataset, as one
// JSON object: the kind, every fit option, the predictor format and the
// feature version. Caches of predictors key on it.
std::string fit_identity_json(const FitOptions& options);

// The env config a dataset was collected on (from its manifest).
sim::EnvConfig dataset_env(const Dataset& d);

// Fits, writes the predictor to `out` (not for "llm") and returns report.json's
// text. `oracle_policy` may be empty (the oracle is then left out).
std::string fit_predictor(const Dataset& d, const FitOptions& options, const std::string& out,
                          const policy::Factory& oracle_policy);

}  // namespace sarad::safety
