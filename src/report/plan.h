// The experiment's plan (module report): the variant x seed runs an
// ExperimentOptions asks for, saved as OUT/plan.json. Every stage reads the
// same plan: the local process pool, a Slurm array task (its index is the
// run's), the predictor and report jobs, and `sarad experiment --status`.
// A directory keeps the plan it was started with: a different one there is
// refused (bad input), so a resumed experiment never mixes two plans.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "safety/dataset.h"
#include "safety/fit.h"
#include "sim/config.h"
#include "train/config.h"

namespace sarad::report {

struct ExperimentOptions {
  std::string variants = "dqn,sarad-g,sarad-dg,sarad-dgh,sarad-dlh";  // configs of `configs`, comma-separated
  int seeds = 3;            // per variant: 0 .. seeds-1
  int64_t steps = 160000;   // env steps per run
  int jobs = 2;             // local backend: runs at a time
  std::string llm;          // an LLM config: the sarad-* experts become the LLM
  std::string out;          // the experiment directory
  std::string configs = "configs";
  int per_class = 20000;    // collision dataset: pairs per class
  int eval_episodes = 100;  // greedy evaluation episodes per run
  std::vector<std::string> sets;  // "table.key=value" for every variant's config (sarad train --set), e.g. the fair expert's expert.lookahead_steps=0
  std::string sarad_binary;  // the `sarad` executable the runs are started with
  std::string command_line;  // quoted in report.md
};

struct Run {
  std::string variant;  // the config's name
  std::string name;     // as reported (sarad-dlh runs offline as sarad-dnh)
  uint64_t seed = 0;
  std::string dir;
  train::TrainRequest request;    // its `sarad train` flags (the config it trains: train::resolve_train_request)
  std::vector<std::string> args;  // of `sarad train`: the request's flags and --out dir
  std::string predictor;          // the shield's file, "" without a shield
};

struct Plan {
  ExperimentOptions options;
  std::vector<Run> runs;               // index = the Slurm array task id
  std::vector<std::string> predictors;  // the shields' files (cached under OUT/cache)
};

// The runs of `o`; with fit_missing, collects the dataset and fits each
// predictor that is not cached yet. Throws InputError on a bad variant.
Plan make_plan(const ExperimentOptions& o, bool fit_missing);
// Writes OUT/plan.json; throws InputError, leaving OUT as it was, when OUT
// already holds another plan (other variants, seeds, steps, configs, LLM,
// dataset size or evaluation episodes).
void save_plan(const Plan& plan);
// The plan of an experiment directory, made again from its plan.json.
// Throws InputError when `out` holds none.
Plan load_plan(const std::string& out, bool fit_missing);
bool predictors_ready(const Plan& plan);

bool finished(const Run& r, int64_t steps);
// The env steps a run has done: all when finished, else its last progress
// line in train.log ("step N/M ..."), else 0.
int64_t steps_done(const Run& r, int64_t steps);
// OUT/logs/NAME-seedS.log: the run's `sarad train` output.
std::string run_log(const Plan& plan, const Run& r);
// Replaces this process by the run's `sarad train` (or `--resume` from its
// checkpoint), output appended to its log. Returns only on failure.
void exec_run(const Plan& plan, const Run& r);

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
