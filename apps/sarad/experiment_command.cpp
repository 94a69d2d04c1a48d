// sarad experiment: flags over report::run_experiment (src/report/experiment.h).
#include <filesystem>
#include <memory>

#include "apps/sarad/commands.h"
#include "report/experiment.h"

namespace sarad::cli {
namespace {

std::string g_command_line;  // for report.md

}  // namespace

void register_experiment_command(CLI::App& app) {
  auto o = std::make_shared<report::ExperimentOptions>();
  CLI::App* cmd = app.add_subcommand("experiment", "The paper's ablation: every variant x seed, Tables 2 and 3, Figure 4");
  cmd->add_option("--variants", o->variants, "Comma-separated configs of --configs")->capture_default_str();
  cmd->add_option("--seeds", o->seeds, "Seeds per variant (0 .. N-1)")->capture_default_str();
  cmd->add_option("--steps", o->steps, "Env steps per run")->capture_default_str();
  cmd->add_option("--jobs", o->jobs, "Runs at a time (each single-threaded)")->capture_default_str();
  cmd->add_option("--llm", o->llm, "LLM config: the sarad-* experts become the LLM (and sarad-dlh's predictor, given predictor_model)");
  cmd->add_option("--out", o->out, "Experiment directory (re-run to resume)")->required();
  cmd->add_option("--configs", o->configs, "Directory of the variant configs")->capture_default_str();
  cmd->add_option("--per-class", o->per_class, "Collision dataset: pairs per class")->capture_default_str();
  cmd->add_option("--eval-episodes", o->eval_episodes, "Greedy evaluation episodes per run")->capture_default_str();
  cmd->callback([o] {
    std::error_code ec;
    o->sarad_binary = std::filesystem::read_symlink("/proc/self/exe", ec).string();
    o->command_line = g_command_line;
    report::run_experiment(*o);
  });
}

void remember_command_line(int argc, char** argv) {
  g_command_line = "sarad";
  for (int i = 1; i < argc; ++i) g_command_line += std::string(" ") + argv[i];
}

}  // namespace sarad::cli
