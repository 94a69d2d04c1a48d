#include "report/slurm.h"

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "base/error.h"
#include "base/files.h"
#include "base/process.h"

namespace sarad::report {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string jobs_path(const std::string& out) { return out + "/slurm/jobs.json"; }

// Single-quoted for bash.
std::string quoted(const std::string& text) {
  std::string out = "'";
  for (char c : text) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string header(const std::string& name, const std::string& what, const SlurmOptions& o, const std::string& out) {
  std::string s = "#!/bin/bash\n# sarad experiment " + out + ": " + what + "\n# Written by `sarad experiment --backend slurm`; submit.sh shows how it is submitted.\n";
  s += "#SBATCH --job-name=sarad-" + name + "\n";
  s += "#SBATCH --cpus-per-task=" + std::to_string(o.cpus_per_task) + "\n";
  if (!o.time.empty()) s += "#SBATCH --time=" + o.time + "\n";
  if (!o.partition.empty()) s += "#SBATCH --partition=" + o.partition + "\n";
  if (!o.mem.empty()) s += "#SBATCH --mem=" + o.mem + "\n";
  if (!o.account.empty()) s += "#SBATCH --account=" + o.account + "\n";
  if (!o.qos.empty()) s += "#SBATCH --qos=" + o.qos + "\n";
  s += "#SBATCH --open-mode=append\n";
  return s;
}

std::string footer(const SlurmOptions& o) {
  std::string s;
  for (const std::string& a : o.sbatch_args) s += "#SBATCH " + a + "\n";
  return s;
}

// The job id sbatch --parsable printed ("123" or "123;cluster").
std::string submit(const std::vector<std::string>& args) {
  const CommandResult r = run_command(args);
  std::string id = r.output.substr(0, r.output.find_first_of(";\n"));
  if (r.status != 0 || id.empty() || id.find_first_not_of("0123456789") != std::string::npos) {
    std::string command;
    for (const std::string& a : args) command += (command.empty() ? "" : " ") + a;
    std::string said = r.output;
    while (!said.empty() && (said.back() == '\n' || said.back() == ' ')) said.pop_back();
    throw EnvironmentError(command + " failed (status " + std::to_string(r.status) + "): " + said);
  }
  return id;
}

}  // namespace

void check_slurm_submission(const std::string& out, const SlurmOptions& o) {
  if (!fs::path(out).is_absolute())
    throw InputError("--out " + out + ": the Slurm backend needs an absolute path on a filesystem every node sees");
  for (const char* local : {"/tmp/", "/dev/shm/", "/var/tmp/"}) {
    if (out.rfind(local, 0) == 0)
      throw InputError("--out " + out + ": " + local + " is local to each node; use a shared filesystem");
  }
  if (find_on_path("sbatch").empty()) throw InputError("--backend slurm: no sbatch on PATH (is Slurm installed here?)");
  if (o.cpus_per_task < 1) throw InputError("--cpus-per-task: must be >= 1");
  if (o.max_concurrent < 0) throw InputError("--max-concurrent: must be >= 0");
  if (!o.partition.empty()) {
    const CommandResult r = run_command({"sinfo", "-h", "-o", "%R"});
    if (r.status != 0) throw EnvironmentError("sinfo failed (status " + std::to_string(r.status) + "): " + r.output);
    std::stringstream lines(r.output);
    std::string names;
    for (std::string line; std::getline(lines, line);) {
      if (line == o.partition) return;
      names += (names.empty() ? "" : ", ") + line;
    }
    throw InputError("--partition " + o.partition + ": no such partition (partitions: " + names + ")");
  }
}

// The array jobs of earlier submissions (OUT/slurm/jobs.json).
std::vector<std::string> submitted_arrays(const std::string& out) {
  if (!fs::exists(jobs_path(out))) return {};
  try {
    return json::parse(read_file(jobs_path(out))).value("arrays", std::vector<std::string>{});
  } catch (const json::exception&) {
    return {};
  }
}

std::map<int, std::string> slurm_states(const std::string& out) {
  std::map<int, std::string> states;
  if (find_on_path("squeue").empty()) return states;
  for (const std::string& array : submitted_arrays(out)) {
    const CommandResult r = run_command({"squeue", "-h", "-r", "-j", array, "-o", "%K %T"});
    if (r.status != 0) continue;  // Slurm no longer knows the job: nothing of it is queued
    std::stringstream lines(r.output);
    int task = 0;
    std::string state;
    while (lines >> task >> state) states[task] = state;
  }
  return states;
}

void submit_to_slurm(const Plan& plan, const SlurmOptions& o) {
  const std::string& out = plan.options.out;
  const std::map<int, std::string> queued = slurm_states(out);
  std::string array;
  int todo = 0;
  for (size_t i = 0; i < plan.runs.size(); ++i) {
    if (finished(plan.runs[i], plan.options.steps) || queued.count(static_cast<int>(i))) continue;
    array += (array.empty() ? "" : ",") + std::to_string(i);
    ++todo;
  }
  if (todo == 0 && queued.empty() && fs::exists(out + "/report.md")) {
    std::printf("every run is done and reported: nothing to submit\n");
    return;
  }
  const std::string dir = out + "/slurm";
  fs::create_directories(dir);
  fs::create_directories(out + "/logs");
  const std::string sarad = quoted(plan.options.sarad_binary), at = quoted(out);
  const bool needs_predictors = !predictors_ready(plan);
  write_file_atomic(dir + "/predictors.sbatch",
                    header("predictors", "the collision dataset and the shields' predictors", o, out) +
                        "#SBATCH --output=" + out + "/logs/slurm-predictors-%j.out\n" + footer(o) +
                        "exec " + sarad + " experiment --out " + at + " --stage predictors\n");
  if (todo > 0) {
    write_file_atomic(dir + "/runs.sbatch",
                      header("runs", "the training runs, one array task per run not done (task id = the run's index in plan.json)", o, out) +
                          "#SBATCH --array=" + array + (o.max_concurrent > 0 ? "%" + std::to_string(o.max_concurrent) : "") + "\n" +
                          "#SBATCH --signal=" + o.signal + "\n#SBATCH --requeue\n" +
                          "#SBATCH --output=" + out + "/logs/slurm-runs-%A_%a.out\n" + footer(o) +
                          "exec " + sarad + " experiment --out " + at + " --task \"$SLURM_ARRAY_TASK_ID\"\n");
  }
  write_file_atomic(dir + "/report.sbatch",
                    header("report", "Tables 2 and 3, Figure 4, eval.md and report.md, after every run", o, out) +
                        "#SBATCH --output=" + out + "/logs/slurm-report-%j.out\n" + footer(o) +
                        "exec " + sarad + " experiment --out " + at + " --stage report\n");
  // The chain: predictors, then the array (afterok), then the report
  // (afterany: it names the runs that failed); runs still queued from an
  // earlier submission keep their jobs, and the report waits for those too.
  std::vector<std::string> arrays;
  std::string earlier;  // ":ID" per earlier array still queued
  for (const std::string& id : submitted_arrays(out)) {
    arrays.push_back(id);
    if (!queued.empty()) earlier += ":" + id;
  }
  std::string script = "#!/bin/bash\n# The submission of `sarad experiment --backend slurm` (or what --dry-run would submit).\n"
                       "set -euo pipefail\ncd " + quoted(dir) + "\n";
  if (needs_predictors) script += "predictors=$(sbatch --parsable predictors.sbatch)\n";
  if (todo > 0)
    script += std::string("runs=$(sbatch --parsable ") + (needs_predictors ? "--dependency=afterok:$predictors " : "") + "runs.sbatch)\n";
  const std::string report_after = (todo > 0 ? ":$runs" : "") + earlier;
  script += "sbatch --parsable " + (report_after.empty() ? std::string() : "--dependency=afterany" + report_after + " ") + "report.sbatch\n";
  write_file_atomic(dir + "/submit.sh", script);
  fs::permissions(dir + "/submit.sh", fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec, fs::perm_options::add);
  if (o.dry_run) {
    std::printf("wrote %s/{predictors,runs,report}.sbatch and submit.sh (%d runs to submit); nothing submitted (--dry-run)\n",
                dir.c_str(), todo);
    return;
  }
  std::string predictors_id, runs_id;
  if (needs_predictors) predictors_id = submit({"sbatch", "--parsable", dir + "/predictors.sbatch"});
  if (todo > 0) {
    std::vector<std::string> args = {"sbatch", "--parsable"};
    if (needs_predictors) args.push_back("--dependency=afterok:" + predictors_id);
    args.push_back(dir + "/runs.sbatch");
    runs_id = submit(args);
    arrays.push_back(runs_id);
  }
  const std::string after = (runs_id.empty() ? "" : ":" + runs_id) + earlier;
  std::vector<std::string> args = {"sbatch", "--parsable"};
  if (!after.empty()) args.push_back("--dependency=afterany" + after);
  args.push_back(dir + "/report.sbatch");
  const std::string report_id = submit(args);
  write_file_atomic(jobs_path(out), json{{"arrays", arrays}, {"predictors", predictors_id}, {"report", report_id}}.dump(2) + "\n");
  std::printf("submitted %d runs (array job %s)%s and the report (job %s); watch with: sarad experiment --status %s\n", todo,
              runs_id.empty() ? "-" : runs_id.c_str(), needs_predictors ? (" after the predictor job " + predictors_id).c_str() : "",
              report_id.c_str(), out.c_str());
}

}  // namespace sarad::report
