// The experiment: the paper's ablation end to end (module report).
//
// Collects the collision dataset and fits the predictors once (cached under
// OUT/cache by everything that changes them), trains every variant x seed as
// `sarad train` child processes (up to `jobs` at a time, each
// single-threaded), evaluates every final policy with and without its
// shield, and writes Tables 2 and 3, eval.md, Figure 4, one rendered
// evaluation episode per variant and report.md into OUT. Running it again
// on the same OUT resumes unfinished runs and skips finished ones.
#pragma once

#include <cstdint>
#include <string>

#include "safety/dataset.h"
#include "safety/fit.h"
#include "sim/config.h"

namespace sarad::report {

struct ExperimentOptions {
  std::string variants = "dqn,sarad-g,sarad-dg,sarad-dgh,sarad-dlh";  // configs of `configs`, comma-separated
  int seeds = 3;            // per variant: 0 .. seeds-1
  int64_t steps = 160000;   // env steps per run
  int jobs = 2;             // runs at a time
  std::string llm;          // an LLM config: the sarad-* experts become the LLM
  std::string out;          // the experiment directory
  std::string configs = "configs";
  int per_class = 20000;    // collision dataset: pairs per class
  int eval_episodes = 100;  // greedy evaluation episodes per run
  std::string sarad_binary;  // the `sarad` executable the runs are started with
  std::string command_line;  // quoted in report.md
};

// Runs the whole plan. Throws InputError on bad options or configs, and
// when runs failed (naming them; re-running resumes).
void run_experiment(const ExperimentOptions& options);

// Where a predictor fitted with `fit` on the dataset collected with
// `collect` on `env` is cached: both paths are keyed on the identity JSON of
// the collection and the fit (safety::collect_identity_json,
// safety::fit_identity_json), so a changed option or format never reuses an
// old file.
struct PredictorCacheEntry {
  std::string dataset_dir;  // holds dataset.bin
  std::string predictor;    // the .bin file (its report beside it)
};
PredictorCacheEntry predictor_cache_entry(const std::string& cache_dir, const sim::EnvConfig& env,
                                          const safety::CollectOptions& collect, const safety::FitOptions& fit);

}  // namespace sarad::report
