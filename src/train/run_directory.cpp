#include "train/run_directory.h"

#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include "base/error.h"
#include "base/files.h"

namespace sarad::train {

namespace fs = std::filesystem;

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

}  // namespace sarad::train
