// sarad experiment: flags over the experiment library (src/report/experiment.h).
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>

#include "apps/sarad/commands.h"
#include "base/error.h"
#include "report/experiment.h"

namespace sarad::cli {
namespace {

std::string g_command_line;  // for report.md

struct ExperimentCommand {
  report::ExperimentOptions options;
  std::string backend = "local";
  report::SlurmOptions slurm;
  std::string status, stage;
  int task = -1;
};

void run(ExperimentCommand& c) {
  if (!c.status.empty()) {
    std::fputs(report::experiment_status(c.status).c_str(), stdout);
    return;
  }
  if (c.options.out.empty()) throw InputError("--out: required (the experiment directory)");
  if (!c.stage.empty()) {
    const std::optional<report::Stage> stage = value_of(report::stage_names(), c.stage);
    if (!stage) throw InputError("--stage: expected predictors or report, got \"" + c.stage + "\"");
    return report::run_stage(c.options.out, *stage);
  }
  if (c.task >= 0) return report::run_task(c.options.out, c.task);
  const std::optional<report::Backend> backend = value_of(report::backend_names(), c.backend);
  if (!backend) throw InputError("--backend: expected local or slurm, got \"" + c.backend + "\"");
  std::error_code ec;
  c.options.sarad_binary = std::filesystem::read_symlink("/proc/self/exe", ec).string();
  c.options.command_line = g_command_line;
  report::run_experiment(c.options, *backend, c.slurm);
}

}  // namespace

void register_experiment_command(CLI::App& app) {
  auto c = std::make_shared<ExperimentCommand>();
  report::ExperimentOptions* o = &c->options;
  report::SlurmOptions* s = &c->slurm;
  CLI::App* cmd = app.add_subcommand("experiment", "The paper's ablation: every variant x seed, Tables 2 and 3, Figure 4");
  cmd->add_option("--variants", o->variants, "Comma-separated configs of --configs")->capture_default_str();
  cmd->add_option("--seeds", o->seeds, "Seeds per variant (0 .. N-1)")->capture_default_str();
  cmd->add_option("--steps", o->steps, "Env steps per run")->capture_default_str();
  cmd->add_option("--jobs", o->jobs, "local: runs at a time (each single-threaded)")->capture_default_str();
  cmd->add_option("--llm", o->llm, "LLM config: the sarad-* experts become the LLM (and sarad-dlh's predictor, given predictor_model)");
  cmd->add_option("--out", o->out, "Experiment directory (re-run to resume; absolute and shared with --backend slurm)");
  cmd->add_option("--configs", o->configs, "Directory of the variant configs")->capture_default_str();
  cmd->add_option("--set", o->sets,
                  "KEY=VALUE for every variant's config, as sarad train --set (repeatable), e.g. expert.lookahead_steps=0");
  cmd->add_option("--per-class", o->per_class, "Collision dataset: pairs per class")->capture_default_str();
  cmd->add_option("--eval-episodes", o->eval_episodes, "Greedy evaluation episodes per run")->capture_default_str();
  cmd->add_option("--backend", c->backend, "local (a process pool here) or slurm (sbatch job arrays)")->capture_default_str();
  cmd->add_option("--partition", s->partition, "slurm: partition");
  cmd->add_option("--time", s->time, "slurm: time limit per run (sbatch --time)");
  cmd->add_option("--cpus-per-task", s->cpus_per_task, "slurm: CPUs per job")->capture_default_str();
  cmd->add_option("--mem", s->mem, "slurm: memory per job (sbatch --mem)");
  cmd->add_option("--account", s->account, "slurm: account");
  cmd->add_option("--qos", s->qos, "slurm: quality of service");
  cmd->add_option("--sbatch-arg", s->sbatch_args, "slurm: another sbatch option, passed through (repeatable)");
  cmd->add_option("--max-concurrent", s->max_concurrent, "slurm: runs at a time (the array's %N throttle; 0: no limit)")
      ->capture_default_str();
  cmd->add_option("--signal", s->signal, "slurm: sbatch --signal (SIGTERM before the time limit: a final checkpoint)")
      ->capture_default_str();
  cmd->add_flag("--dry-run", s->dry_run, "slurm: write the plan and the sbatch scripts, submit nothing");
  cmd->add_option("--status", c->status, "Show the state of each run of experiment directory DIR, then exit");
  cmd->add_option("--stage", c->stage, "What a Slurm job runs: predictors or report (of --out's plan)");
  cmd->add_option("--task", c->task, "What a Slurm array task runs: run N of --out's plan");
  cmd->callback([c] { run(*c); });
}

void remember_command_line(int argc, char** argv) {
  g_command_line = "sarad";
  for (int i = 1; i < argc; ++i) g_command_line += std::string(" ") + argv[i];
}

}  // namespace sarad::cli
