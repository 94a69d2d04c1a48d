// The experiment runner (report/experiment.h): the plan of variant x seed
// runs, the predictor cache, the local process pool of `sarad train`
// children, the greedy evaluation, and the report files.
#include "report/experiment.h"

#include <sys/prctl.h>
#include <sys/utsname.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "base/error.h"
#include "base/files.h"
#include "base/progress.h"
#include "llm/cache.h"
#include "render/render.h"
#include "report/figure.h"
#include "report/tables.h"
#include "safety/dataset.h"
#include "safety/fit.h"
#include "safety/shield.h"
#include "train/config.h"
#include "train/driving_policy.h"
#include "train/evaluate.h"
#include "train/trainer.h"

namespace sarad::report {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;


struct Run {
  std::string variant;  // the config's name
  std::string name;     // as reported (sarad-dlh runs offline as sarad-dnh)
  uint64_t seed = 0;
  std::string dir;
  std::vector<std::string> args;  // of `sarad train`
  std::string predictor;          // the shield's file, "" without a shield
};

double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

// The predictor file of `kind` fitted on the default dataset, from the
// cache when an identical one was fitted before.
std::string cached_predictor(const ExperimentOptions& o, const sim::EnvConfig& env, const std::string& kind) {
  safety::CollectOptions collect;
  collect.per_class = o.per_class;
  safety::FitOptions fit;
  fit.kind = kind;
  const PredictorCacheEntry entry = predictor_cache_entry(o.out + "/cache", env, collect, fit);
  if (!fs::exists(entry.dataset_dir + "/dataset.bin")) {
    std::printf("collecting the collision dataset (%d + %d pairs) into %s\n", collect.per_class, collect.per_class,
                entry.dataset_dir.c_str());
    std::fflush(stdout);
    safety::save_dataset(safety::collect(env, collect, safety::builtin_policy(collect.policy)), entry.dataset_dir);
  }
  if (!fs::exists(entry.predictor)) {
    std::printf("fitting the %s predictor into %s\n", kind.c_str(), entry.predictor.c_str());
    std::fflush(stdout);
    const std::string report = safety::fit_predictor(safety::load_dataset(entry.dataset_dir), fit, entry.predictor,
                                                     safety::builtin_policy(collect.policy));
    write_file_atomic(entry.predictor.substr(0, entry.predictor.size() - 4) + ".report.json", report + "\n");
  }
  return entry.predictor;
}

std::vector<Run> plan(const ExperimentOptions& o) {
  const llm::Settings* llm = nullptr;
  llm::Settings settings;
  if (!o.llm.empty()) {
    settings = train::load_llm_settings(o.llm);
    llm = &settings;
  }
  std::vector<Run> runs;
  for (const std::string& variant : split(o.variants)) {
    const std::string config_path = o.configs + "/" + variant + ".toml";
    if (!fs::exists(config_path))
      throw InputError("--variants " + variant + ": no " + config_path + " (variants: dqn, sarad-g, sarad-dg, sarad-dgh, sarad-dlh)");
    const train::TrainConfig config = train::load_train_config(config_path, {});
    std::string name = variant;
    std::vector<std::string> sets = {"run.learner_threads=1", "run.torch_threads=1"};
    std::string predictor;
    const bool llm_predictor = variant == "sarad-dlh" && llm && !llm->predictor_model.empty();
    if (config.shield.mode != safety::ShieldMode::kOff) {
      predictor = cached_predictor(o, config.env, config.shield.predictor_kind);
      sets.push_back("shield.predictor=\"" + predictor + "\"");
      if (llm_predictor) sets.push_back("shield.llm_predictor=true");
      if (variant == "sarad-dlh" && !llm_predictor) name = "sarad-dnh";  // no table claims an LLM that was not used
    }
    for (int s = 0; s < o.seeds; ++s) {
      Run r;
      r.variant = variant;
      r.name = name;
      r.seed = static_cast<uint64_t>(s);
      r.dir = o.out + "/" + name + "/seed" + std::to_string(s);
      r.predictor = predictor;
      r.args = {"train", "--config", config_path, "--seed", std::to_string(s), "--steps", std::to_string(o.steps), "--out", r.dir};
      for (const std::string& set : sets) {
        r.args.push_back("--set");
        r.args.push_back(set);
      }
      if (config.memory.enabled()) {
        r.args.push_back("--set");
        r.args.push_back("memory.memory_path=\"" + r.dir + "/memory.sqlite\"");  // each run grows its own memory
      }
      if (llm && config.agent.expert_exploration) {
        r.args.push_back("--llm");
        r.args.push_back(o.llm);
      }
      runs.push_back(std::move(r));
    }
  }
  return runs;
}

bool finished(const Run& r, int64_t steps) {
  try {
    const json s = json::parse(read_file(r.dir + "/summary.json"));
    return !s.value("interrupted", true) && s.value("steps", int64_t{0}) == steps;
  } catch (const std::exception&) {
    return false;
  }
}

// Starts `sarad train` (or --resume) for the run; it dies with us.
pid_t start(const Run& r, int64_t steps, const std::string& log_dir, const std::string& program) {
  std::vector<std::string> args = r.args;
  if (fs::exists(train::latest_checkpoint(r.dir))) {
    args = {"train", "--resume", r.dir, "--steps", std::to_string(steps)};
  } else if (fs::exists(r.dir)) {
    fs::remove_all(r.dir);  // killed before its first checkpoint: start over
  }
  const std::string log = log_dir + "/" + r.name + "-seed" + std::to_string(r.seed) + ".log";
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (!std::freopen(log.c_str(), "a", stdout) || !std::freopen(log.c_str(), "a", stderr)) ::_exit(127);
    std::vector<char*> argv;
    std::string path = program;
    argv.push_back(path.data());
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(path.c_str(), argv.data());
    ::_exit(127);
  }
  return pid;
}

// The env steps a run has done: all when finished, else its last progress
// line in train.log ("step N/M ..."), else 0.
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

void run_all(const std::vector<Run>& runs, const ExperimentOptions& o) {
  const std::string logs = o.out + "/logs";
  fs::create_directories(logs);
  std::vector<const Run*> queue;
  for (const Run& r : runs) {
    if (finished(r, o.steps)) {
      std::printf("%s seed %llu: finished before, skipped\n", r.name.c_str(), static_cast<unsigned long long>(r.seed));
    } else {
      queue.push_back(&r);
    }
  }
  const auto plan_steps_done = [&] {
    int64_t done = 0;
    for (const Run& r : runs) done += steps_done(r, o.steps);
    return done;
  };
  const double started = now_s();
  const int64_t plan_steps = o.steps * static_cast<int64_t>(runs.size()), first_done = plan_steps_done();
  ProgressLine line(60);
  const auto say = [&](const Run& r, const std::string& what) {
    line.end();
    std::printf("%s seed %llu: %s\n", r.name.c_str(), static_cast<unsigned long long>(r.seed), what.c_str());
    std::fflush(stdout);
  };
  std::map<pid_t, const Run*> running;
  std::vector<std::string> failed;
  size_t next = 0, finished_runs = runs.size() - queue.size();
  while (next < queue.size() || !running.empty()) {
    while (next < queue.size() && static_cast<int>(running.size()) < o.jobs) {
      const Run* r = queue[next++];
      say(*r, "training (" + r->dir + ")");
      running[start(*r, o.steps, logs, o.sarad_binary)] = r;
    }
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, WNOHANG);
    if (pid < 0) break;
    if (pid == 0) {  // all still running: show the plan's progress
      const int64_t done = plan_steps_done();
      const double rate = (done - first_done) / std::max(now_s() - started, 1e-9);
      char text[200];
      std::snprintf(text, sizeof text, "experiment: runs %zu/%zu done, %zu running  steps %lld/%lld  %s", finished_runs,
                    runs.size(), running.size(), static_cast<long long>(done), static_cast<long long>(plan_steps),
                    eta_text(static_cast<double>(plan_steps - done), rate).c_str());
      line.show(text);
      ::usleep(200000);
      continue;
    }
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const Run* r = it->second;
    running.erase(it);
    const bool ok = WIFEXITED(status) && WEXITSTATUS(status) == 0 && finished(*r, o.steps);
    ++finished_runs;
    say(*r, ok ? "done" : "FAILED");
    if (!ok) failed.push_back(r->name + " seed " + std::to_string(r->seed) + " (see " + logs + ")");
  }
  line.end();
  if (!failed.empty()) {
    std::string list;
    for (const std::string& f : failed) list += (list.empty() ? "" : "; ") + f;
    throw InputError("runs failed: " + list + "; fix and re-run the same command to resume");
  }
}

constexpr uint64_t kEvalSeed = 2000000;  // evaluation episode i starts from reset(kEvalSeed + i)

// A run's final greedy agent, behind the shield of `predictor` when not "".
train::DrivingPolicy greedy_policy(const Run& r, const std::string& predictor) {
  train::PolicyOptions o;
  o.run = r.dir;
  if (!predictor.empty()) {
    o.shield = "all";
    o.predictor = predictor;
  }
  return train::make_driving_policy(o);
}

// The first evaluation episode of each variant's first run as the variant
// drives it (with its shield, if it has one): a GIF and the replay viewer
// under episodes/, and the report's section showing them.
std::string episode_gallery(const std::vector<Run>& runs, const std::string& out) {
  fs::create_directories(out + "/episodes");
  std::string md = "## One evaluation episode per variant\n\nreset(seed=" + std::to_string(kEvalSeed) +
                   "), the first evaluation episode, driven by each variant's first run as trained (with its shield "
                   "when it has one); the ego is green, crashed vehicles red. Each links to its replay viewer "
                   "(actions, their source, predicted risk, reward and scene text per step).\n\n";
  std::set<std::string> shown;
  for (const Run& r : runs) {
    if (!shown.insert(r.name).second) continue;
    const train::DrivingPolicy policy = greedy_policy(r, r.predictor);
    const std::string title = r.name + " seed " + std::to_string(r.seed) + ": " + policy.name + ", reset(seed=" +
                              std::to_string(kEvalSeed) + ")";
    const render::Recording recording = train::record_driving_episode(policy, kEvalSeed, title);
    for (const char* ext : {".gif", ".html"}) {
      render::write_recording(recording, out + "/episodes/" + r.name + ext, render::RenderOptions{});
    }
    const bool crashed = !recording.steps.empty() && recording.steps.back().crashed;
    char caption[160];
    std::snprintf(caption, sizeof caption, "%s (%s): %zu steps, total reward %.2f, %s", r.name.c_str(),
                  policy.name.c_str(), recording.steps.size(), recording.total_reward(),
                  crashed ? "ends in a collision" : "no collision");
    md += "**" + std::string(caption) + "** ([replay viewer](episodes/" + r.name + ".html))\n\n![" + r.name +
          "](episodes/" + r.name + ".gif)\n\n";
  }
  return md;
}

// The shield column of eval.md: "all, threshold T / emergency braking
// above H" (calibrated probabilities, or the predictor's validated
// threshold, when so configured).
std::string shield_settings_text(const safety::ShieldOptions& s) {
  char text[160];
  std::snprintf(text, sizeof text, "all, threshold %g%s / braking above %g%s", s.threshold,
                s.validated_threshold ? " (validated)" : "", s.high_risk_threshold, s.calibrated ? " (calibrated)" : "");
  return text;
}

// Greedy evaluation of every final policy on the same held-out seeds,
// without and with the shield (the variant's predictor; for runs without
// one the first predictor of the experiment).
std::string evaluation(const std::vector<Run>& runs, const ExperimentOptions& o) {
  std::string any_predictor;
  for (const Run& r : runs) {
    if (any_predictor.empty()) any_predictor = r.predictor;
  }
  std::map<std::string, std::vector<std::pair<train::EvalResult, train::EvalResult>>> by_variant;
  std::map<std::string, std::string> shield_settings;  // per variant: as its runs' shields screen
  std::vector<std::string> order;
  for (const Run& r : runs) {
    std::pair<train::EvalResult, train::EvalResult> results;
    const train::DrivingPolicy plain = greedy_policy(r, "");
    results.first = train::evaluate(plain.env, train::actions_of(plain), "greedy", o.eval_episodes, kEvalSeed);
    const std::string predictor = r.predictor.empty() ? any_predictor : r.predictor;
    if (!predictor.empty()) {
      const train::DrivingPolicy shielded = greedy_policy(r, predictor);
      results.second = train::evaluate(shielded.env, train::actions_of(shielded), "greedy+shield", o.eval_episodes, kEvalSeed);
      shield_settings[r.name] = shield_settings_text(shielded.shield->options());
    }
    if (!by_variant.count(r.name)) order.push_back(r.name);
    by_variant[r.name].push_back(std::move(results));
  }
  std::string md = "# Greedy evaluation of the final policies\n\n" + std::to_string(o.eval_episodes) +
                   " episodes per run from reset(" + std::to_string(kEvalSeed) +
                   " + i), the same for every run; mean ± 95 % CI over seeds of each run's mean.\n"
                   "The shield is the variant's own predictor and settings (for variants without one: " +
                   (any_predictor.empty() ? "none" : fs::path(any_predictor).filename().string()) +
                   " with the shield's defaults); the shield column gives its thresholds.\n\n"
                   "| variant | shield | collision rate | steps / episode | total reward / episode | speed [m/s] |\n"
                   "|---|---|---|---|---|---|\n";
  const auto cell = [](const std::vector<double>& v, int decimals) {
    const train::MeanCi m = train::mean_ci(v);
    char text[64];
    std::snprintf(text, sizeof text, m.n > 1 ? "%.*f ± %.*f" : "%.*f", decimals, m.mean, decimals, m.half_width);
    return std::string(text);
  };
  for (const std::string& name : order) {
    for (int shielded = 0; shielded < 2; ++shielded) {
      std::vector<double> collision, steps, reward, speed;
      for (const auto& [plain, with_shield] : by_variant[name]) {
        const train::EvalResult& e = shielded ? with_shield : plain;
        if (e.episodes.empty()) continue;
        collision.push_back(e.collision.mean);
        steps.push_back(e.steps.mean);
        reward.push_back(e.total_reward.mean);
        speed.push_back(e.mean_speed.mean);
      }
      if (collision.empty()) continue;
      md += "| " + name + " | " + (shielded ? shield_settings[name] : "off") + " | " + cell(collision, 3) + " | " + cell(steps, 1) + " | " +
            cell(reward, 1) + " | " + cell(speed, 1) + " |\n";
    }
  }
  return md;
}

std::string command_output(const std::string& command) {
  std::string out;
  if (FILE* p = ::popen(command.c_str(), "r")) {
    char buffer[256];
    while (std::fgets(buffer, sizeof buffer, p)) out += buffer;
    ::pclose(p);
  }
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  return out;
}

std::string machine() {
  utsname u{};
  ::uname(&u);
  const std::string cpu = command_output("grep -m1 'model name' /proc/cpuinfo | cut -d: -f2");
  return std::string(u.sysname) + " " + u.release + " " + u.machine + ", " + std::to_string(::sysconf(_SC_NPROCESSORS_ONLN)) +
         " cores," + cpu;
}

}  // namespace

PredictorCacheEntry predictor_cache_entry(const std::string& cache_dir, const sim::EnvConfig& env,
                                          const safety::CollectOptions& collect, const safety::FitOptions& fit) {
  const std::string data_hash = llm::sha256_hex(safety::collect_identity_json(env, collect)).substr(0, 12);
  PredictorCacheEntry entry;
  entry.dataset_dir = cache_dir + "/collisions-" + data_hash;
  entry.predictor = cache_dir + "/" + fit.kind + "-" +
                    llm::sha256_hex(data_hash + "\n" + safety::fit_identity_json(fit)).substr(0, 12) + ".bin";
  return entry;
}

void run_experiment(const ExperimentOptions& o) {
  if (o.out.empty()) throw InputError("--out: required (the experiment directory)");
  if (o.seeds < 1 || o.jobs < 1 || o.steps < 1) throw InputError("--seeds, --jobs and --steps must be >= 1");
  const double start = now_s();
  fs::create_directories(o.out);
  const std::vector<Run> runs = plan(o);
  run_all(runs, o);
  std::vector<RunMetrics> metrics;
  for (const Run& r : runs) metrics.push_back(read_run(r.dir, r.name, r.seed));
  const auto whole = variant_rows(metrics, false), last = variant_rows(metrics, true);
  const int64_t window = std::min<int64_t>(80000, o.steps / 2);
  write_file_atomic(o.out + "/table2.md", "# Table 2: the whole run (" + std::to_string(o.steps) + " steps)\n\n" +
                                              table_markdown(whole, 2));
  write_file_atomic(o.out + "/table2.csv", table_csv(whole));
  const std::string table3 = "# Table 3: the last " + std::to_string(window) + " steps\n\n" + table_markdown(last, 3);
  write_file_atomic(o.out + "/table3.md", table3);
  write_file_atomic(o.out + "/table3.csv", table_csv(last));
  write_file_atomic(o.out + "/eval.md", evaluation(runs, o));
  write_fig4(metrics, o.out);
  std::string run_list;
  for (const Run& r : runs) {
    run_list += "- [" + r.name + " seed " + std::to_string(r.seed) + "](" + fs::relative(r.dir, o.out).string() + "/)\n";
  }
  const std::string commit = command_output("git rev-parse --short HEAD 2>/dev/null");
  char wall[64];
  std::snprintf(wall, sizeof wall, "%.0f s", now_s() - start);
  write_file_atomic(o.out + "/report.md",
                    "# sarad experiment\n\n"
                    "- command: `" + o.command_line + "`\n"
                    "- commit: " + (commit.empty() ? "unknown" : commit) + "\n"
                    "- machine: " + machine() + "\n"
                    "- wall time of this invocation: " + wall + " (finished runs are not re-run)\n"
                    "- variants: " + o.variants + "; seeds: " + std::to_string(o.seeds) + "; steps: " + std::to_string(o.steps) + "\n\n"
                    "Results: [Table 2](table2.md) ([csv](table2.csv)), [Table 3](table3.md) ([csv](table3.csv)), "
                    "[greedy evaluation](eval.md), Figure 4 ([png](fig4.png), [svg](fig4.svg)).\n\n"
                    "![Figure 4](fig4.png)\n\n" + episode_gallery(runs, o.out) + "## Runs\n\n" + run_list);
  std::printf("\n%s\nwrote %s/report.md (%s)\n", table3.c_str(), o.out.c_str(), wall);
}

}  // namespace sarad::report
