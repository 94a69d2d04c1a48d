// A training run's directory and the one way its files are written.
//
//   config.toml        the fully resolved config
//   episodes.csv       one row per finished episode
//   summary.json       the paper's metrics over the whole run and the last window
//   train.log          progress and events (also on stderr)
//   shield.jsonl, decisions.jsonl, reflections.jsonl   one line per event
//   checkpoints/latest.ckpt   everything needed to continue exactly
//   train.lock         the lock of the process training it (base/lock.h), its pid
//
// Appends are checked: a full disk, a file-size limit or an unwritable
// directory throws EnvironmentError naming the file, so no row is dropped
// silently. A RunDirectory without a path (benchmarks) writes nothing.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "base/lock.h"

namespace sarad::train {

class RunDirectory {
 public:
  RunDirectory() = default;  // no files
  explicit RunDirectory(std::string path) : path_(std::move(path)) {}

  // Creates `path` for a new run and locks it (lock()). Throws InputError
  // when it holds a run, is not a directory or is locked, EnvironmentError
  // when it cannot be created.
  static RunDirectory create(const std::string& path);
  // Takes the run's lock (train.lock) for as long as this object or a copy
  // of it lives, so that one process at a time trains in it. Throws
  // InputError naming the holder's pid when another process holds it.
  void lock();

  bool has_files() const { return !path_.empty(); }
  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }
  std::string latest_checkpoint() const { return file("checkpoints/latest.ckpt"); }

  // Appends whole lines to the run's file `name`.
  void append(const std::string& name, const std::string& lines) const;
  // A line for train.log and stderr.
  void log(const std::string& line) const;
  // Drops the rows of episodes.csv and the lines of the event logs of the
  // steps after `step` (a killed run's, after its checkpoint). Throws
  // InputError naming a file and line that are not a row or a log line.
  void drop_rows_after(int64_t step) const;

 private:
  std::string path_;
  std::shared_ptr<DirectoryLock> lock_;  // shared by the copies (the trainer's)
};

}  // namespace sarad::train
