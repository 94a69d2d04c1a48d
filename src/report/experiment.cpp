// The experiment runner (report/experiment.h): the local process pool of
// `sarad train` children, the stages the Slurm scripts run, the greedy
// evaluation, the report files and the status of a directory.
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
#include <optional>
#include <set>
#include <sstream>

#include "base/error.h"
#include "base/files.h"
#include "base/lock.h"
#include "base/process.h"
#include "base/progress.h"
#include "llm/cache.h"
#include "render/render.h"
#include "report/crashes.h"
#include "report/figure.h"
#include "report/plan.h"
#include "report/slurm.h"
#include "report/tables.h"
#include "safety/dataset.h"
#include "safety/fit.h"
#include "safety/shield.h"
#include "train/config.h"
#include "train/policy_registry.h"
#include "train/evaluate.h"
#include "train/trainer.h"

namespace sarad::report {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;


std::string pid_file(const Plan& plan, const Run& r) {
  const std::string log = run_log(plan, r);
  return log.substr(0, log.size() - 4) + ".pid";
}

// Is the local run's child alive (its pid file names a live process)?
bool running_locally(const Plan& plan, const Run& r) {
  try {
    const pid_t pid = static_cast<pid_t>(std::stol(read_file(pid_file(plan, r))));
    return pid > 0 && ::kill(pid, 0) == 0;
  } catch (const std::exception&) {
    return false;
  }
}

std::string last_line(const std::string& path) {
  std::ifstream in(path);
  std::string last;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty()) last = line;
  }
  return last;
}

double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// Starts the run's `sarad train` as a child that dies with us; its pid is
// kept in OUT/logs/NAME-seedS.pid while it runs (for --status).
pid_t start(const Plan& plan, const Run& r) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    exec_run(plan, r);
    ::_exit(127);
  }
  write_file_atomic(pid_file(plan, r), std::to_string(pid) + "\n");
  return pid;
}

void run_all(const Plan& plan) {
  const std::vector<Run>& runs = plan.runs;
  const ExperimentOptions& o = plan.options;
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
      running[start(plan, *r)] = r;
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
    fs::remove(pid_file(plan, *r));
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

// Refuses (InputError) a run whose checkpoint was trained on another config
// than the one the plan trains it with now (its variant's config file, --set
// or --llm changed), but for the keys a resume may change: a run keeps the
// config it was trained with, finished or not.
void check_runs_unchanged(const Plan& plan) {
  for (const Run& r : plan.runs) {
    if (!fs::exists(r.dir + "/config.toml")) continue;  // not started (or not a run: its own start names it)
    const train::TrainConfig planned = train::resolve_train_request(r.request);
    std::vector<std::string> changed;
    try {
      changed = train::config_changes_since_checkpoint(r.dir, planned);
    } catch (const InputError&) {
      continue;  // a corrupt checkpoint: the run's resume names it, and the run fails alone
    }
    if (changed.empty()) continue;
    std::string list, may_change;
    for (const std::string& c : changed) list += (list.empty() ? "" : ", ") + c;
    for (const std::string& k : train::keys_resume_may_change()) may_change += (may_change.empty() ? "" : ", ") + k;
    throw InputError(r.name + " seed " + std::to_string(r.seed) + " (" + r.dir + ") was trained on another config than " +
                     r.request.config_path + (plan.options.sets.empty() ? "" : " with --set") + " gives now: " + list +
                     "; undo the change to resume it (a run may change only " + may_change + "), or use another --out");
  }
}

constexpr uint64_t kEvalSeed = 2000000;  // evaluation episode i starts from reset(kEvalSeed + i)

// A run's final greedy agent, behind the shield of `predictor` when not "".
train::DrivingPolicy greedy_policy(const Run& r, const std::string& predictor) {
  train::PolicyOptions o;
  o.run = r.dir;
  if (!predictor.empty()) {
    o.shield = train::ShieldUse::kAll;
    o.predictor = predictor;
  }
  return train::make_driving_policy(o);
}

// The reference policies of an experiment, not trained variants: the
// oracle planner (the ceiling of this env) and the rule expert alone (the
// fair teacher: no simulator lookahead), in the first run's env; each
// either a policy or why it cannot drive that env.
struct Reference {
  std::string label;
  std::optional<train::DrivingPolicy> policy;
  std::string not_applicable;  // InputError's text when no policy
};
std::vector<Reference> reference_policies(const std::vector<Run>& runs) {
  std::vector<Reference> out;
  for (const auto& [label, policy] : {std::pair<const char*, const char*>{"planner (oracle ceiling)", "planner"},
                                      std::pair<const char*, const char*>{"rule expert (no lookahead)", "rule"}}) {
    train::PolicyOptions o;
    o.run = runs.front().dir;
    o.policy = policy;
    o.lookahead = 0;
    Reference r{label, std::nullopt, ""};
    try {
      r.policy = train::make_driving_policy(o);
    } catch (const InputError& e) {
      r.not_applicable = e.what();
    }
    out.push_back(std::move(r));
  }
  return out;
}

// The first evaluation episode of each variant's first run as the variant
// drives it (with its shield, if it has one), and of the planner: a GIF and
// the replay viewer under episodes/, and the report's section showing them.
std::string episode_gallery(const std::vector<Run>& runs, const std::string& out) {
  fs::create_directories(out + "/episodes");
  std::string md = "## One evaluation episode per variant\n\nreset(seed=" + std::to_string(kEvalSeed) +
                   "), the first evaluation episode, driven by each variant's first run as trained (with its shield "
                   "when it has one) and by the oracle planner; the ego is green, crashed vehicles red. Each links to "
                   "its replay viewer (actions, their source, predicted risk, reward and scene text per step).\n\n";
  const auto show = [&](const std::string& name, train::DrivingPolicy policy, const std::string& driver) {
    const std::string title = driver + ": " + policy.name + ", reset(seed=" + std::to_string(kEvalSeed) + ")";
    const render::Recording recording = train::record_driving_episode(policy, kEvalSeed, title);
    for (const char* ext : {".gif", ".html"}) {
      render::write_recording(recording, out + "/episodes/" + name + ext, render::RenderOptions{});
    }
    const bool crashed = !recording.steps.empty() && recording.steps.back().crashed;
    char caption[160];
    std::snprintf(caption, sizeof caption, "%s (%s): %zu steps, total reward %.2f, %s", name.c_str(),
                  policy.name.c_str(), recording.steps.size(), recording.total_reward(),
                  crashed ? "ends in a collision" : "no collision");
    md += "**" + std::string(caption) + "** ([replay viewer](episodes/" + name + ".html))\n\n![" + name +
          "](episodes/" + name + ".gif)\n\n";
  };
  std::set<std::string> shown;
  for (const Run& r : runs) {
    if (!shown.insert(r.name).second) continue;
    show(r.name, greedy_policy(r, r.predictor), r.name + " seed " + std::to_string(r.seed));
  }
  auto references = reference_policies(runs);
  if (references.front().policy) show("planner", std::move(*references.front().policy), references.front().label);
  return md;
}

// The shield column of eval.md for a variant's runs: "all, threshold T /
// emergency braking above H" (calibrated probabilities, or the predictor's
// validated threshold, when so configured); an annealed threshold as the
// range its runs ended at.
std::string shield_settings_text(const std::vector<safety::ShieldOptions>& runs) {
  const safety::ShieldOptions& s = runs.front();
  double lowest = s.threshold, highest = s.threshold;
  for (const safety::ShieldOptions& r : runs) {
    lowest = std::min(lowest, r.threshold);
    highest = std::max(highest, r.threshold);
  }
  char threshold[64];
  if (!s.threshold_final) {
    std::snprintf(threshold, sizeof threshold, "%g", s.threshold);
  } else if (lowest == highest) {
    std::snprintf(threshold, sizeof threshold, "annealed to %.2f", lowest);
  } else {
    std::snprintf(threshold, sizeof threshold, "annealed to %.2f-%.2f", lowest, highest);
  }
  char text[192];
  std::snprintf(text, sizeof text, "all, threshold %s%s / braking above %g%s", threshold,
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
  std::map<std::string, std::vector<safety::ShieldOptions>> shield_settings;  // per variant: as its runs' shields screen
  std::vector<std::string> order;
  for (const Run& r : runs) {
    std::pair<train::EvalResult, train::EvalResult> results;
    const train::DrivingPolicy plain = greedy_policy(r, "");
    results.first = train::evaluate(plain.env, *plain.policy, "greedy", o.eval_episodes, kEvalSeed);
    const std::string predictor = r.predictor.empty() ? any_predictor : r.predictor;
    if (!predictor.empty()) {
      const train::DrivingPolicy shielded = greedy_policy(r, predictor);
      results.second = train::evaluate(shielded.env, *shielded.policy, "greedy+shield", o.eval_episodes, kEvalSeed);
      shield_settings[r.name].push_back(shielded.shield->options());
    }
    if (!by_variant.count(r.name)) order.push_back(r.name);
    by_variant[r.name].push_back(std::move(results));
  }
  // the roads that define success (exit, intersection) get its column
  const bool success = !runs.empty() && by_variant[runs.front().name].front().first.success.has_value();
  std::string md = "# Greedy evaluation of the final policies\n\n" + std::to_string(o.eval_episodes) +
                   " episodes per run from reset(" + std::to_string(kEvalSeed) +
                   " + i), the same for every run; mean ± 95 % CI over seeds of each run's mean.\n"
                   "The shield is the variant's own predictor and settings (for variants without one: " +
                   (any_predictor.empty() ? "none" : fs::path(any_predictor).filename().string()) +
                   " with the shield's defaults); the shield column gives its thresholds (an annealed one where its runs "
                   "left it).\n"
                   "The last two rows are references, not trained variants: the oracle planner (the true simulator as "
                   "its model: the ceiling) and the rule expert alone, without lookahead (the fair teacher).\n\n"
                   "| variant | shield | collision rate | steps / episode | total reward / episode | speed [m/s] |" +
                   std::string(success ? " success rate |\n|---|---|---|---|---|---|---|\n" : "\n|---|---|---|---|---|---|\n");
  const auto cell = [](const std::vector<double>& v, int decimals) {
    const train::MeanCi m = train::mean_ci(v);
    char text[64];
    std::snprintf(text, sizeof text, m.n > 1 ? "%.*f ± %.*f" : "%.*f", decimals, m.mean, decimals, m.half_width);
    return std::string(text);
  };
  for (const std::string& name : order) {
    for (int shielded = 0; shielded < 2; ++shielded) {
      std::vector<double> collision, steps, reward, speed, successes;
      for (const auto& [plain, with_shield] : by_variant[name]) {
        const train::EvalResult& e = shielded ? with_shield : plain;
        if (e.episodes.empty()) continue;
        collision.push_back(e.collision.mean);
        steps.push_back(e.steps.mean);
        reward.push_back(e.total_reward.mean);
        speed.push_back(e.mean_speed.mean);
        if (e.success) successes.push_back(e.success->mean);
      }
      if (collision.empty()) continue;
      md += "| " + name + " | " + (shielded ? shield_settings_text(shield_settings[name]) : "off") + " | " + cell(collision, 3) + " | " + cell(steps, 1) + " | " +
            cell(reward, 1) + " | " + cell(speed, 1) + " |" + (success ? " " + cell(successes, 3) + " |" : "") + "\n";
    }
  }
  // the same episodes under the reference policies (one evaluation each: no interval over seeds)
  for (Reference& reference : reference_policies(runs)) {
    if (!reference.policy) {
      md += "| " + reference.label + " | | not applicable: " + reference.not_applicable + " | | | |" + (success ? " |" : "") + "\n";
      continue;
    }
    const train::DrivingPolicy& policy = *reference.policy;
    const train::EvalResult e = train::evaluate(policy.env, *policy.policy, policy.name, o.eval_episodes, kEvalSeed);
    md += "| " + reference.label + " | off | " + cell({e.collision.mean}, 3) + " | " + cell({e.steps.mean}, 1) + " | " +
          cell({e.total_reward.mean}, 1) + " | " + cell({e.mean_speed.mean}, 1) + " |" +
          (success ? " " + (e.success ? cell({e.success->mean}, 3) : std::string()) + " |" : "") + "\n";
  }
  return md;
}

// What a shell command prints, trailing blanks removed.
std::string command_output(const std::string& command) {
  std::string out = run_command({"sh", "-c", command}).output;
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

void write_report(const Plan& plan, double start) {
  const ExperimentOptions& o = plan.options;
  const std::vector<Run>& runs = plan.runs;
  std::string unfinished;
  for (const Run& r : runs) {
    if (!finished(r, o.steps)) unfinished += (unfinished.empty() ? "" : ", ") + r.name + " seed " + std::to_string(r.seed);
  }
  if (!unfinished.empty())
    throw InputError("runs not finished: " + unfinished + "; re-run the same sarad experiment command to resume them");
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
  write_file_atomic(o.out + "/crashes.md", crash_causes_markdown(crash_causes(metrics), window));
  write_file_atomic(o.out + "/eval.md", evaluation(runs, o));
  write_fig4(metrics, o.out);
  const std::string wall_clock_figure =
      has_wall_clock(metrics) ? "The same curves against each run's wall-clock time ([png](fig4-wall.png), [svg](fig4-wall.svg)):\n\n"
                                "![Figure 4 against wall-clock time](fig4-wall.png)\n\n"
                              : "";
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
                    "[greedy evaluation](eval.md), [crash causes](crashes.md), Figure 4 ([png](fig4.png), [svg](fig4.svg)).\n\n"
                    "![Figure 4](fig4.png)\n\n" + wall_clock_figure + episode_gallery(runs, o.out) + "## Runs\n\n" + run_list);
  std::printf("\n%s\nwrote %s/report.md (%s)\n", table3.c_str(), o.out.c_str(), wall);
}

}  // namespace

void run_experiment(const ExperimentOptions& o, Backend backend, const SlurmOptions& slurm) {
  if (o.out.empty()) throw InputError("--out: required (the experiment directory)");
  if (o.seeds < 1 || o.jobs < 1 || o.steps < 1) throw InputError("--seeds, --jobs and --steps must be >= 1");
  if (backend == Backend::kSlurm) check_slurm_submission(o.out, slurm);
  const double start = now_s();
  const Plan unfitted = make_plan(o, false);
  // one experiment at a time in OUT (its lock file, base/lock.h), held to
  // the end: the runs lock their own directories, a Slurm array's tasks
  // (run_task) and stages take no lock of OUT, --status only reads
  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec) throw EnvironmentError(o.out + ": cannot create (" + ec.message() + ")");
  DirectoryLock lock;
  long holder = 0;
  if (!lock.try_lock(o.out, "experiment.lock", &holder))
    throw InputError(o.out + ": in use by another sarad experiment (pid " +
                     (holder > 0 ? std::to_string(holder) : "unknown") + "); see its runs with: sarad experiment --status " +
                     o.out);
  save_plan(unfitted);  // refuses another plan in OUT before anything is fitted or run
  check_runs_unchanged(unfitted);
  if (backend == Backend::kSlurm) {
    submit_to_slurm(unfitted, slurm);
    return;
  }
  const Plan plan = make_plan(o, true);
  run_all(plan);
  write_report(plan, start);
}

void run_stage(const std::string& out, Stage stage) {
  const double start = now_s();
  if (stage == Stage::kPredictors) {
    load_plan(out, true);
  } else {
    write_report(load_plan(out, false), start);
  }
}

void run_task(const std::string& out, int task) {
  const Plan plan = load_plan(out, false);
  if (task < 0 || task >= static_cast<int>(plan.runs.size()))
    throw InputError("--task " + std::to_string(task) + ": the plan has runs 0.." + std::to_string(plan.runs.size() - 1));
  const Run& r = plan.runs[static_cast<size_t>(task)];
  if (finished(r, plan.options.steps)) {
    std::printf("%s seed %llu: finished before\n", r.name.c_str(), static_cast<unsigned long long>(r.seed));
    return;
  }
  if (!predictors_ready(plan)) throw InputError(out + ": the predictors are not fitted (the predictor job failed?)");
  check_runs_unchanged(plan);
  exec_run(plan, r);
  throw EnvironmentError("cannot start " + plan.options.sarad_binary + " for " + r.dir);
}

std::string experiment_status(const std::string& out) {
  const Plan plan = load_plan(out, false);
  const std::map<int, std::string> queued = slurm_states(out);
  std::string text;
  int done = 0;
  for (size_t i = 0; i < plan.runs.size(); ++i) {
    const Run& r = plan.runs[i];
    const int64_t steps = steps_done(r, plan.options.steps);
    const std::string at = " (step " + std::to_string(steps) + "/" + std::to_string(plan.options.steps) + ")";
    std::string state;
    const auto slurm = queued.find(static_cast<int>(i));
    if (finished(r, plan.options.steps)) {
      state = "done";
      ++done;
    } else if (slurm != queued.end() && slurm->second == "RUNNING") {
      state = "running" + at;
    } else if (slurm != queued.end()) {
      std::string name = slurm->second;
      std::transform(name.begin(), name.end(), name.begin(), ::tolower);
      state = name + (steps > 0 ? at : "");
    } else if (running_locally(plan, r)) {
      state = "running" + at;
    } else if (fs::exists(run_log(plan, r))) {
      state = "failed" + at + ": " + last_line(run_log(plan, r));
    } else {
      state = "pending";
    }
    text += std::to_string(i) + "  " + r.name + " seed " + std::to_string(r.seed) + "  " + state + "\n";
  }
  return text + std::to_string(done) + "/" + std::to_string(plan.runs.size()) + " runs done" +
         (fs::exists(out + "/report.md") ? "; report: " + out + "/report.md" : "") + "\n";
}

}  // namespace sarad::report
