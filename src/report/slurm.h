// The Slurm backend of the experiment (module report). The project writes
// plain sbatch scripts into OUT/slurm and submits them; Slurm does the
// rest (job arrays, dependencies, requeue, throttling, accounting):
//   predictors.sbatch  collects the dataset and fits the missing predictors
//   runs.sbatch        one array task per run not done; the task id is the
//                      run's index in OUT/plan.json
//   report.sbatch      tables, figure, eval.md and report.md, after the array
//   submit.sh          the sbatch commands with their dependencies
// OUT must be an absolute path on a filesystem every node sees.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "report/plan.h"

namespace sarad::report {

struct SlurmOptions {
  std::string partition, time, mem, account, qos;  // "": Slurm's default
  int cpus_per_task = 1;
  std::vector<std::string> sbatch_args;  // passed through, one #SBATCH line each
  int max_concurrent = 0;                // the array's %N throttle; 0: none
  std::string signal = "B:TERM@120";     // --signal: SIGTERM to the task 120 s before its time limit
  bool dry_run = false;                  // write the scripts, submit nothing
};

// Throws InputError before anything is written: no sbatch on PATH, an
// unknown partition, a relative or node-local (/tmp, /dev/shm, /var/tmp) OUT.
void check_slurm_submission(const std::string& out, const SlurmOptions& options);

// Writes the scripts for the runs neither finished nor still queued by an
// earlier submission and submits them (unless dry_run), recording the job
// ids in OUT/slurm/jobs.json. Throws EnvironmentError when sbatch fails.
void submit_to_slurm(const Plan& plan, const SlurmOptions& options);

// Slurm's state ("PENDING", "RUNNING", ...) of each run the last submission
// queued that Slurm still knows, by plan index.
std::map<int, std::string> slurm_states(const std::string& out);

}  // namespace sarad::report
