#include "report/plan.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "base/error.h"
#include "base/files.h"
#include "llm/cache.h"
#include "train/config.h"
#include "train/policy_registry.h"
#include "train/trainer.h"

namespace sarad::report {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kPlanFormat = "sarad-experiment-plan-v1";

std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

// The predictor file of `kind` fitted on the default dataset, cached; with
// fit_missing, collected and fitted when it is not there yet.
std::string cached_predictor(const ExperimentOptions& o, const sim::EnvConfig& env, safety::PredictorKind kind,
                             bool fit_missing) {
  safety::CollectOptions collect;
  collect.per_class = o.per_class;
  safety::FitOptions fit;
  fit.kind = kind;
  const PredictorCacheEntry entry = predictor_cache_entry(o.out + "/cache", env, collect, fit);
  train::PolicyOptions behaviour_options;
  behaviour_options.policy = collect.policy;
  sim::EnvConfig behaviour_env;  // the policy names no run
  const policy::Factory behaviour = train::policy_factory(behaviour_options, &behaviour_env);
  if (fit_missing && !fs::exists(entry.dataset_dir + "/dataset.bin")) {
    std::printf("collecting the collision dataset (%d + %d pairs) into %s\n", collect.per_class, collect.per_class,
                entry.dataset_dir.c_str());
    std::fflush(stdout);
    safety::save_dataset(safety::collect(env, collect, behaviour), entry.dataset_dir);
  }
  if (fit_missing && !fs::exists(entry.predictor)) {
    std::printf("fitting the %s predictor into %s\n", safety::predictor_kind_name(kind), entry.predictor.c_str());
    std::fflush(stdout);
    const std::string report = safety::fit_predictor(safety::load_dataset(entry.dataset_dir), fit, entry.predictor,
                                                     behaviour);
    write_file_atomic(entry.predictor.substr(0, entry.predictor.size() - 4) + ".report.json", report + "\n");
  }
  return entry.predictor;
}

// What makes two plans the same (the binary and the command line do not).
// `sets` only when given: plans written before it existed stay the same.
json identity_of(const ExperimentOptions& o) {
  json id = {{"variants", o.variants}, {"seeds", o.seeds},         {"steps", o.steps},
             {"configs", o.configs},   {"llm", o.llm},             {"per_class", o.per_class},
             {"eval_episodes", o.eval_episodes}};
  if (!o.sets.empty()) id["sets"] = o.sets;
  return id;
}

std::string plan_path(const std::string& out) { return out + "/plan.json"; }

}  // namespace

Plan make_plan(const ExperimentOptions& o, bool fit_missing) {
  const llm::Settings* llm = nullptr;
  llm::Settings settings;
  if (!o.llm.empty()) {
    settings = train::load_llm_settings(o.llm);
    llm = &settings;
  }
  Plan plan;
  plan.options = o;
  for (const std::string& variant : split(o.variants)) {
    const std::string config_path = o.configs + "/" + variant + ".toml";
    if (!fs::exists(config_path))
      throw InputError("--variants " + variant + ": no " + config_path + " (variants: dqn, sarad-g, sarad-dg, sarad-dgh, sarad-dlh)");
    train::TrainRequest base;
    base.config_path = config_path;
    base.sets = o.sets;
    if (llm && train::load_train_config(config_path, o.sets).agent.exploration.expert) base.llm = o.llm;
    // as sarad train resolves it: --llm naming a predictor_model gives sarad-dlh the LLM predictor
    const train::TrainConfig config = train::resolve_train_request(base);
    if (o.steps > 0) {  // what sarad train would refuse, refused before any run starts
      train::TrainConfig stepped = config;
      stepped.run.total_timesteps = o.steps;
      train::check_total_timesteps(stepped, "--variants " + variant + " --steps " + std::to_string(o.steps));
    }
    const bool llm_predictor = config.shield.llm_predictor;
    // no table claims an LLM that was not used: sarad-dlh offline is sarad-dnh (train::variant_name)
    const std::string name = train::variant_name(variant, config).name;
    // the experiment's own settings come last: they win
    std::vector<std::string> sets = o.sets;
    sets.insert(sets.end(), {"run.learner_threads=1", "run.torch_threads=1"});
    std::string predictor;
    if (config.shield.mode != safety::ShieldMode::kOff) {
      predictor = cached_predictor(o, config.env, config.shield.predictor_kind, fit_missing);
      if (std::find(plan.predictors.begin(), plan.predictors.end(), predictor) == plan.predictors.end())
        plan.predictors.push_back(predictor);
      sets.push_back("shield.predictor=\"" + predictor + "\"");
    }
    for (int s = 0; s < o.seeds; ++s) {
      Run r;
      r.variant = variant;
      r.name = name;
      r.seed = static_cast<uint64_t>(s);
      r.dir = o.out + "/" + name + "/seed" + std::to_string(s);
      r.predictor = predictor;
      train::TrainRequest& q = r.request;
      q.config_path = config_path;
      q.seed = s;
      q.steps = o.steps;
      q.sets = sets;
      if (config.memory.enabled()) q.sets.push_back("memory.memory_path=\"" + r.dir + "/memory.sqlite\"");  // each run grows its own memory
      // one response cache per run: SQLite on a network filesystem is unsafe across nodes
      if (llm && (config.agent.exploration.expert || llm_predictor)) q.sets.push_back("llm.cache_path=\"" + r.dir + "/llm-cache.sqlite\"");
      if (llm && config.agent.exploration.expert) q.llm = o.llm;
      r.args = {"train", "--config", config_path, "--seed", std::to_string(s), "--steps", std::to_string(o.steps), "--out", r.dir};
      for (const std::string& set : q.sets) {
        r.args.push_back("--set");
        r.args.push_back(set);
      }
      if (!q.llm.empty()) {
        r.args.push_back("--llm");
        r.args.push_back(q.llm);
      }
      plan.runs.push_back(std::move(r));
    }
  }
  return plan;
}

void save_plan(const Plan& plan) {
  const ExperimentOptions& o = plan.options;
  const std::string path = plan_path(o.out);
  if (fs::exists(path)) {
    json saved;
    try {
      saved = json::parse(read_file(path)).at("identity");
    } catch (const json::exception& e) {
      throw InputError(path + ": corrupt plan (" + e.what() + ")");
    }
    const json asked = identity_of(o);
    for (const auto& [key, value] : asked.items()) {
      if (saved.value(key, json()) != value)
        throw InputError(o.out + " holds an experiment of " + key + " " + saved.value(key, json()).dump() +
                         ", this command asks for " + value.dump() + ": use another --out (or the same options)");
    }
  }
  json runs = json::array();
  for (const Run& r : plan.runs) runs.push_back({{"name", r.name}, {"seed", r.seed}, {"dir", r.dir}});
  const json j = {{"format", kPlanFormat},
                  {"identity", identity_of(o)},
                  {"out", o.out},
                  {"jobs", o.jobs},
                  {"sarad", o.sarad_binary},
                  {"command_line", o.command_line},
                  {"runs", runs}};
  fs::create_directories(o.out);
  write_file_atomic(path, j.dump(2) + "\n");
}

Plan load_plan(const std::string& out, bool fit_missing) {
  const std::string path = plan_path(out);
  if (!fs::exists(path)) throw InputError(out + ": not an experiment directory (no plan.json)");
  ExperimentOptions o;
  try {
    const json j = json::parse(read_file(path));
    if (j.at("format") != kPlanFormat) throw InputError(path + ": unknown plan format " + j.at("format").dump());
    const json& id = j.at("identity");
    o.variants = id.at("variants");
    o.seeds = id.at("seeds");
    o.steps = id.at("steps");
    o.configs = id.at("configs");
    o.llm = id.at("llm");
    o.per_class = id.at("per_class");
    o.eval_episodes = id.at("eval_episodes");
    if (id.contains("sets")) o.sets = id.at("sets").get<std::vector<std::string>>();
    o.out = j.at("out");
    o.jobs = j.at("jobs");
    o.sarad_binary = j.at("sarad");
    o.command_line = j.at("command_line");
  } catch (const json::exception& e) {
    throw InputError(path + ": corrupt plan (" + e.what() + ")");
  }
  return make_plan(o, fit_missing);
}

bool predictors_ready(const Plan& plan) {
  for (const std::string& p : plan.predictors) {
    if (!fs::exists(p)) return false;
  }
  return true;
}

bool finished(const Run& r, int64_t steps) {
  try {
    const json s = json::parse(read_file(r.dir + "/summary.json"));
    return !s.value("interrupted", true) && s.value("steps", int64_t{0}) == steps;
  } catch (const std::exception&) {
    return false;
  }
}

int64_t steps_done(const Run& r, int64_t steps) {
  if (finished(r, steps)) return steps;
  std::ifstream log(r.dir + "/train.log");
  int64_t done = 0;
  for (std::string line; std::getline(log, line);) {
    long long n = 0;
    if (std::sscanf(line.c_str(), "step %lld/", &n) == 1) done = n;
  }
  return done;
}

std::string run_log(const Plan& plan, const Run& r) {
  return plan.options.out + "/logs/" + r.name + "-seed" + std::to_string(r.seed) + ".log";
}

void exec_run(const Plan& plan, const Run& r) {
  std::vector<std::string> args = r.args;
  if (fs::exists(train::latest_checkpoint(r.dir))) {
    args = {"train", "--resume", r.dir, "--steps", std::to_string(plan.options.steps)};
  } else if (fs::exists(r.dir)) {
    fs::remove_all(r.dir);  // stopped before its first checkpoint: start over
  }
  const std::string log = run_log(plan, r);
  fs::create_directories(fs::path(log).parent_path());
  if (!std::freopen(log.c_str(), "a", stdout) || !std::freopen(log.c_str(), "a", stderr)) return;
  std::vector<char*> argv;
  std::string program = plan.options.sarad_binary;
  argv.push_back(program.data());
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  ::execv(program.c_str(), argv.data());
}

PredictorCacheEntry predictor_cache_entry(const std::string& cache_dir, const sim::EnvConfig& env,
                                          const safety::CollectOptions& collect, const safety::FitOptions& fit) {
  const std::string data_hash = llm::sha256_hex(safety::collect_identity_json(env, collect)).substr(0, 12);
  PredictorCacheEntry entry;
  entry.dataset_dir = cache_dir + "/collisions-" + data_hash;
  entry.predictor = cache_dir + "/" + safety::predictor_kind_name(fit.kind) + "-" +
                    llm::sha256_hex(data_hash + "\n" + safety::fit_identity_json(fit)).substr(0, 12) + ".bin";
  return entry;
}

}  // namespace sarad::report
