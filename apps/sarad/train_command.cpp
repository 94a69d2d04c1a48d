// sarad train / eval / bench train: training runs, their evaluation and speed.
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

#include "apps/sarad/commands.h"
#include "base/error.h"
#include "base/files.h"
#include "apps/sarad/policy.h"
#include "train/evaluate.h"
#include "train/trainer.h"

namespace sarad::cli {
namespace {

namespace fs = std::filesystem;

struct TrainOptions {
  std::string config;
  int64_t steps = 0;  // 0: the config's total_timesteps
  int64_t seed = -1;  // -1: the config's seed
  std::string out;
  std::string resume;
  std::string llm;  // an LLM config: the expert becomes the LLM
  std::vector<std::string> sets;
};

// SIGINT (Ctrl-C) and SIGTERM (a cluster's preemption or time limit) both
// stop the run at the next step with a final checkpoint; the exit status is
// 128 + the signal's number, as a shell reports a process the signal ended.
volatile std::sig_atomic_t g_stop_signal = 0;

extern "C" void on_stop_signal(int signal) {
  g_stop_signal = signal;
  train::request_stop();
}

int interrupted_status() { return 128 + (g_stop_signal ? g_stop_signal : SIGINT); }

void print_outcome(const train::TrainOutcome& o, const std::string& run_dir) {
  std::printf("%s at step %lld: %.0f env steps/s, %.0f gradient steps/s; run directory %s\n",
              o.interrupted ? "interrupted" : "finished", static_cast<long long>(o.steps), o.env_steps_per_s,
              o.grad_steps_per_s, run_dir.c_str());
  if (o.interrupted) std::printf("continue with: sarad train --resume %s\n", run_dir.c_str());
}

int run_train(const TrainOptions& o) {
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  if (!o.resume.empty()) {
    if (!o.config.empty() || !o.sets.empty() || o.seed >= 0 || !o.out.empty() || !o.llm.empty())
      throw InputError("--resume continues a run with its own config: drop --config, --set, --seed, --llm and --out");
    const auto outcome = train::resume(o.resume, o.steps > 0 ? std::optional<int64_t>(o.steps) : std::nullopt);
    print_outcome(outcome, o.resume);
    return outcome.interrupted ? interrupted_status() : 0;
  }
  train::TrainRequest request;
  request.config_path = o.config;
  request.sets = o.sets;
  request.steps = o.steps;
  request.seed = o.seed;
  request.llm = o.llm;
  const train::TrainConfig config = train::resolve_train_request(request);
  const train::VariantName variant = train::variant_name(train::variant_of(o.config), config);
  const std::string out = !o.out.empty() ? o.out : "runs/" + variant.name + "-seed" + std::to_string(config.run.seed);
  const auto outcome = train::train(config, out, variant);
  print_outcome(outcome, out);
  return outcome.interrupted ? interrupted_status() : 0;
}

struct EvalOptions {
  train::PolicyOptions policy;
  int episodes = 100;
  uint64_t seed = 1000000;
  std::string out;
};

void run_eval(const EvalOptions& o) {
  if (o.episodes < 1) throw InputError("--episodes: must be >= 1");
  train::PolicyOptions policy_options = o.policy;
  policy_options.seed = o.seed;
  const train::DrivingPolicy p = train::make_driving_policy(policy_options);
  const train::EvalResult result = train::evaluate(p.env, *p.policy, p.name, o.episodes, o.seed);
  std::string text = train::eval_json(result);
  const std::string report = p.policy->report();
  if (p.shield || !report.empty()) {
    nlohmann::json j = nlohmann::json::parse(text);
    if (p.shield) {
      j["shield"] = nlohmann::json::parse(p.shield->stats().to_json(0));
      j["shield"]["predictor"] = p.predictor;
      j["shield"]["threshold"] = p.shield->options().threshold;
    }
    if (!report.empty()) j["decisions"] = nlohmann::json::parse(report);
    text = j.dump(2) + "\n";
  }
  std::fputs(text.c_str(), stdout);
  const std::string& run = o.policy.run;
  const std::string out = !o.out.empty() ? o.out : (!run.empty() ? run + "/eval.json" : "");
  if (!out.empty()) write_file_atomic(out, text);
}

struct BenchTrainOptions {
  std::string config;
  int64_t steps = 5000;
  std::vector<std::string> sets;  // --set, before the step budget
};

void run_bench_train(const BenchTrainOptions& o) {
  if (o.steps < 1) throw InputError("--steps: must be >= 1");
  std::vector<std::string> sets = o.sets;
  sets.push_back("run.total_timesteps=" + std::to_string(o.steps));
  const train::TrainConfig config =
      o.config.empty() ? train::parse_train_config("", "(defaults)", sets) : train::load_train_config(o.config, sets);
  const train::TrainOutcome r = train::train_in_memory(config);
  const nlohmann::json line = {{"bench", "train"},
                               {"config", o.config.empty() ? "(defaults)" : o.config},
                               {"algorithm", train::algorithm_name(config.algorithm.name)},
                               {"steps", r.steps},
                               {"grad_steps", r.grad_steps},
                               {"torch_threads", config.run.torch_threads},
                               {"steps_per_s", r.env_steps_per_s},
                               {"grad_steps_per_s", r.grad_steps_per_s}};
  std::printf("%s\n", line.dump().c_str());
}

}  // namespace

void register_train_command(CLI::App& app) {
  auto o = std::make_shared<TrainOptions>();
  CLI::App* cmd = app.add_subcommand("train", "Train an agent, DQN or PPO (a run directory with checkpoints and metrics)");
  cmd->add_option("--config", o->config, "TOML config (configs/dqn.toml); embedded defaults when omitted");
  cmd->add_option("--steps", o->steps, "Env steps in all (overrides [run] total_timesteps)");
  cmd->add_option("--seed", o->seed, "Run seed (overrides [run] seed)");
  cmd->add_option("--out", o->out, "Run directory (default runs/<config>-seed<S>)");
  cmd->add_option("--resume", o->resume, "Continue the run in this directory from its last checkpoint");
  cmd->add_option("--set", o->sets, "Override a config key: table.key=value (repeatable)");
  cmd->add_option("--llm", o->llm, "LLM config (configs/llm/*.toml): the expert becomes the LLM, the rule expert its fallback");
  cmd->callback([o] {
    const int status = run_train(*o);
    if (status != 0) std::exit(status);
  });

  auto e = std::make_shared<EvalOptions>();
  CLI::App* eval = app.add_subcommand("eval", "Evaluate a policy on fresh seeded episodes");
  add_policy_options(eval, &e->policy);
  eval->add_option("--episodes", e->episodes, "Episodes")->capture_default_str();
  eval->add_option("--seed", e->seed, "Episode i starts from reset(seed + i)")->capture_default_str();
  eval->add_option("--out", e->out, "Write eval.json here (default: the run directory's eval.json)");
  eval->callback([e] { run_eval(*e); });

  auto b = std::make_shared<BenchTrainOptions>();
  CLI::App* bench = app.get_subcommand("bench")->add_subcommand(
      "train", "Training env steps per second, no files written");
  bench->add_option("--config", b->config, "TOML training config (default: the embedded DQN defaults)");
  bench->add_option("--steps", b->steps, "Env steps")->capture_default_str();
  bench->add_option("--set", b->sets, "Override a config key: table.key=value (repeatable)");
  bench->callback([b] { run_bench_train(*b); });
}

}  // namespace sarad::cli
