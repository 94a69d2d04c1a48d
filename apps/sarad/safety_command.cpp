// sarad collect / fit-predictor: the collision dataset and its predictors.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "apps/sarad/commands.h"
#include "base/error.h"
#include "base/files.h"
#include "base/progress.h"
#include "safety/dataset.h"
#include "safety/fit.h"
#include "train/config.h"
#include "train/policy_registry.h"

namespace sarad::cli {
namespace {

namespace fs = std::filesystem;

// The registry's options for collect's --policy: a name, or greedy:RUN_DIR.
train::PolicyOptions behaviour_policy(const std::string& name, double epsilon) {
  train::PolicyOptions o;
  o.policy = name;
  if (name.rfind("greedy:", 0) == 0) {
    o.policy = "greedy";
    o.run = name.substr(7);
    o.epsilon = epsilon;
  } else if (name == "greedy") {
    throw InputError("--policy greedy: give the run as greedy:RUN_DIR");
  }
  return o;
}

struct CollectCommand {
  safety::CollectOptions options;
  std::string env = "sarad";
  std::string out = "data/collisions";
  double epsilon = 0.1;                // greedy:RUN_DIR only
  std::vector<std::string> export_to;  // {"llama-factory", DIR}
};

void run_collect(CollectCommand c) {
  sim::EnvConfig env = sim::make_preset(c.env);
  const policy::Factory behaviour = train::policy_factory(behaviour_policy(c.options.policy, c.epsilon), &env);
  if (!c.export_to.empty()) {
    if (c.export_to.size() != 2 || c.export_to[0] != "llama-factory")
      throw InputError("--export: expected `--export llama-factory DIR`");
    c.options.keep_scene_text = true;
  }
  ProgressLine line(10);
  const auto start = std::chrono::steady_clock::now();
  const safety::Dataset d = safety::collect(env, c.options, behaviour, [&](int64_t risky, int64_t safe) {
    // the scarcer class sets the pace
    const double done = static_cast<double>(std::min({risky, safe, static_cast<int64_t>(c.options.per_class)}));
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    char text[160];
    std::snprintf(text, sizeof text, "collecting: %lld risky, %lld safe of %d each  %s", static_cast<long long>(risky),
                  static_cast<long long>(safe), c.options.per_class,
                  eta_text(c.options.per_class - done, done / std::max(seconds, 1e-9)).c_str());
    line.show(text);
  });
  line.end();
  safety::save_dataset(d, c.out);
  if (!c.export_to.empty()) safety::export_llama_factory(d, c.export_to[1]);
  const nlohmann::json m = nlohmann::json::parse(d.manifest_json);
  std::printf("%zu rows (%d risky + %d safe) from %lld episodes, %lld steps; base rate %.4f; splits %s\nwrote %s\n",
              d.size(), c.options.per_class, c.options.per_class, static_cast<long long>(m["episodes"].get<int64_t>()),
              static_cast<long long>(m["steps"].get<int64_t>()), m["base_rate"].get<double>(), m["splits"].dump().c_str(),
              (c.out + "/dataset.bin").c_str());
}

struct FitCommand {
  safety::FitOptions options;
  std::string data;
  std::string out;
  std::string report;  // default: <out without extension>.report.json
  std::string llm;     // kind llm: an LLM config
  std::string kind = safety::predictor_kind_name(safety::FitOptions{}.kind);  // --kind, options.kind's name
};

void run_fit(FitCommand c) {
  if (c.data.empty()) throw InputError("--data: required (a directory written by sarad collect)");
  const std::optional<safety::PredictorKind> kind = value_of(safety::predictor_kind_names(), c.kind);
  if (!kind) throw InputError("--kind: unknown predictor '" + c.kind + "'; kinds: gbdt-lr, neural, llm");
  c.options.kind = *kind;
  if (c.out.empty() && c.options.kind != safety::PredictorKind::kLlm) throw InputError("--out: required (the predictor file to write)");
  const safety::Dataset d = safety::load_dataset(c.data);
  // the folders of the files it writes, before the fit: none is lost to a missing folder
  for (const std::string& file : {c.out, c.report})
    if (const fs::path folder = fs::path(file).parent_path(); !folder.empty()) fs::create_directories(folder);
  llm::Settings settings;
  if (!c.llm.empty()) {
    settings = train::load_llm_settings(c.llm);
    c.options.llm = &settings;
  }
  // the oracle rolls out the dataset's own behaviour, unless it needs a run or a server
  const std::string behaviour = nlohmann::json::parse(d.manifest_json).value("policy", "");
  policy::Factory oracle;
  if (!behaviour.empty() && behaviour.rfind("greedy", 0) != 0 && behaviour != "llm") {
    sim::EnvConfig unused;
    oracle = train::policy_factory(behaviour_policy(behaviour, 0), &unused);
  }
  const std::string report = safety::fit_predictor(d, c.options, c.out, oracle);
  std::string path = c.report;
  if (path.empty()) {
    path = c.out.empty() ? c.data + "/llm.report.json"
                         : (fs::path(c.out).parent_path() / (fs::path(c.out).stem().string() + ".report.json")).string();
  }
  write_file_atomic(path, report + "\n");
  const nlohmann::json r = nlohmann::json::parse(report);
  std::printf("%s: test ROC-AUC %.4f, PR-AUC %.4f, recall %.3f at 1 %% FPR, %.3f at 5 %% FPR (TTC rule: ROC-AUC %.4f)\n",
              c.kind.c_str(), r["model"]["roc_auc"].get<double>(), r["model"]["pr_auc"].get<double>(),
              r["model"]["recall_at_1pct_fpr"].get<double>(), r["model"]["recall_at_5pct_fpr"].get<double>(),
              r["baselines"]["time_to_collision"]["roc_auc"].get<double>());
  if (!c.out.empty() && c.options.kind != safety::PredictorKind::kLlm) std::printf("wrote %s\n", c.out.c_str());
  std::printf("report %s\n", path.c_str());
}

}  // namespace

void register_safety_commands(CLI::App& app) {
  auto c = std::make_shared<CollectCommand>();
  CLI::App* collect = app.add_subcommand("collect", "Collect the collision dataset (risky and safe state-action pairs)");
  collect->add_option("--per-class", c->options.per_class, "Pairs of each class")->capture_default_str();
  collect->add_option("--policy", c->options.policy, "Behaviour policy: random, rule, mixed, idle, planner, greedy:RUN_DIR (with --epsilon)")
      ->capture_default_str();
  collect->add_option("--epsilon", c->epsilon, "greedy:RUN_DIR: rate of uniform random actions")->capture_default_str();
  collect->add_option("--seed", c->options.seed, "Seed of the episodes, splits and sampling")->capture_default_str();
  collect->add_option("--env", c->env, "Env preset")->capture_default_str();
  collect->add_option("--threads", c->options.threads, "Threads (results do not depend on it)")->capture_default_str();
  collect->add_option("--out", c->out, "Dataset directory")->capture_default_str();
  collect->add_option("--export", c->export_to, "Also write the dataset for LLaMA-Factory: --export llama-factory DIR")
      ->expected(2);
  collect->callback([c] { run_collect(*c); });

  auto f = std::make_shared<FitCommand>();
  CLI::App* fit = app.add_subcommand("fit-predictor", "Fit a collision predictor and write its test report");
  fit->add_option("--kind", f->kind, "gbdt-lr, neural, or llm (evaluates a served model)")->capture_default_str();
  fit->add_option("--data", f->data, "Dataset directory (sarad collect)");
  fit->add_option("--out", f->out, "Predictor file to write");
  fit->add_option("--report", f->report, "Report path (default: beside --out, <name>.report.json)");
  fit->add_option("--trees", f->options.gbdt.trees, "gbdt-lr: boosting rounds")->capture_default_str();
  fit->add_option("--depth", f->options.gbdt.max_depth, "gbdt-lr: tree depth")->capture_default_str();
  fit->add_option("--eta", f->options.gbdt.eta, "gbdt-lr: learning rate")->capture_default_str();
  fit->add_option("--lr-c", f->options.gbdt.lr_c, "gbdt-lr: inverse L2 strength of the regression")->capture_default_str();
  fit->add_option("--epochs", f->options.neural.epochs, "neural: epochs")->capture_default_str();
  fit->add_option("--oracle-rollouts", f->options.oracle_rollouts, "Rollouts per test row of the label oracle")
      ->capture_default_str();
  fit->add_option("--llm", f->llm, "llm: LLM config naming the server and predictor_model");
  fit->add_option("--fallback", f->options.fallback, "llm: feature predictor answering when the server fails");
  fit->callback([f] { run_fit(*f); });
}

}  // namespace sarad::cli
