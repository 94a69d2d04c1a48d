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
  if (fs::exists(dir.file("config.toml")) || fs::exists(dir.file("episodes.csv")))
    throw InputError(path + ": already holds a run; use --resume " + path + " or another --out");
  std::error_code ec;
  fs::create_directories(dir.file("checkpoints"), ec);
  if (ec) throw EnvironmentError(path + ": cannot create (" + ec.message() + ")");
  return dir;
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
