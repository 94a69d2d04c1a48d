#include "train/run_directory.h"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "base/error.h"
#include "base/files.h"
#include "train/metrics.h"

namespace sarad::train {

namespace fs = std::filesystem;

namespace {

// Keeps the lines of a step-stamped JSON-lines log (shield.jsonl, ...) at or
// before `step`: the resumed run writes the later ones again.
void drop_lines_after(const std::string& path, int64_t step) {
  if (!fs::exists(path)) return;
  std::istringstream in(read_file(path));
  std::string kept;
  int number = 0;
  for (std::string line; std::getline(in, line);) {
    ++number;
    int64_t at = 0;
    try {
      at = nlohmann::json::parse(line).at("step").get<int64_t>();
    } catch (const nlohmann::json::exception& e) {
      throw InputError(path + ":" + std::to_string(number) + ": not a log line with a step (" + e.what() + ")");
    }
    if (at <= step) kept += line + "\n";
  }
  write_file_atomic(path, kept);
}

}  // namespace

RunDirectory RunDirectory::create(const std::string& path) {
  if (fs::exists(path) && !fs::is_directory(path)) throw InputError(path + ": exists and is not a directory");
  RunDirectory dir(path);
  const auto refuse_a_run = [&] {
    if (fs::exists(dir.file("config.toml")) || fs::exists(dir.file("episodes.csv")))
      throw InputError(path + ": already holds a run; use --resume " + path + " or another --out");
  };
  refuse_a_run();  // before anything in it is touched
  std::error_code ec;
  fs::create_directories(dir.file("checkpoints"), ec);
  if (ec) throw EnvironmentError(path + ": cannot create (" + ec.message() + ")");
  dir.lock();
  refuse_a_run();  // a run started beside this one, before the lock
  return dir;
}

void RunDirectory::lock() {
  if (!has_files() || lock_) return;
  auto lock = std::make_shared<DirectoryLock>();
  long holder = 0;
  if (!lock->try_lock(path_, "train.lock", &holder))
    throw InputError(path_ + ": in use by another sarad train (pid " + (holder > 0 ? std::to_string(holder) : "unknown") +
                     "); wait for it to end or stop it, then resume with: sarad train --resume " + path_);
  lock_ = std::move(lock);
}

void RunDirectory::append(const std::string& name, const std::string& lines) const {
  if (has_files()) append_file(file(name), lines);
}

void RunDirectory::log(const std::string& line) const {
  if (!has_files()) return;
  std::fprintf(stderr, "%s%s\n", ::isatty(2) ? "\r\033[K" : "", line.c_str());
  append("train.log", line + "\n");
}

void RunDirectory::drop_rows_after(int64_t step) const {
  std::string csv = episodes_csv_header() + "\n";
  for (const EpisodeRecord& r : read_episodes_csv(file("episodes.csv"))) {
    if (r.last_step <= step) csv += episodes_csv_row(r) + "\n";
  }
  write_file_atomic(file("episodes.csv"), csv);
  for (const char* log : {"shield.jsonl", "reflections.jsonl", "decisions.jsonl"}) drop_lines_after(file(log), step);
}

}  // namespace sarad::train
