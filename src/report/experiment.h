// The experiment: the paper's ablation end to end (module report).
//
// Collects the collision dataset and fits the predictors once (cached under
// OUT/cache by everything that changes them), trains every variant x seed as
// `sarad train` processes, evaluates every final policy with and without its
// shield, and writes Tables 2 and 3, eval.md, Figure 4, one rendered
// evaluation episode per variant and report.md into OUT. Two backends run
// the same plan (report/plan.h) into the same files:
//   local  a pool of `jobs` single-threaded child processes on this machine;
//   slurm  sbatch scripts (report/slurm.h) whose jobs run the stages below.
// Running it again on the same OUT resumes unfinished runs and skips
// finished ones.
#pragma once

#include <string>

#include "base/key_table.h"
#include "report/plan.h"
#include "report/slurm.h"

namespace sarad::report {

// Runs (local) or submits (slurm) the whole plan. Throws InputError on bad
// options or configs, another plan in OUT, and (local) when runs failed,
// naming them (re-running resumes); EnvironmentError when Slurm fails.
enum class Backend { kLocal, kSlurm };
inline const Names<Backend>& backend_names() {
  static const Names<Backend> names = {{"local", Backend::kLocal}, {"slurm", Backend::kSlurm}};
  return names;
}
void run_experiment(const ExperimentOptions& options, Backend backend = Backend::kLocal, const SlurmOptions& slurm = {});

// The stages of an experiment directory, as its Slurm jobs run them
// (--stage NAME): kPredictors collects and fits what the plan's shields
// need; kReport evaluates and writes every table and the report (InputError
// naming the runs not finished).
enum class Stage { kPredictors, kReport };
inline const Names<Stage>& stage_names() {
  static const Names<Stage> names = {{"predictors", Stage::kPredictors}, {"report", Stage::kReport}};
  return names;
}
void run_stage(const std::string& out, Stage stage);
// Replaces this process by `sarad train` for run `task` of the plan (its
// index in plan.json, the array task id), resuming from its checkpoint;
// returns at once when the run is finished.
void run_task(const std::string& out, int task);

// One line per run: done, running (step), pending or a Slurm state, or
// failed with the last line of its log; then the count of runs done.
std::string experiment_status(const std::string& out);

}  // namespace sarad::report
