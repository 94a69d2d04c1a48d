// An exclusive lock on a directory, held by one process at a time.
//
// flock(2) on a lock file inside the directory: the kernel releases it when
// the holder exits or is killed, so a lock file left by a dead process (its
// pid still written in it) does not block the next one. The holder writes
// its pid into the file, for the message of the process it refuses. The
// file stays behind (removing it would race with the next holder).
// The descriptor is close-on-exec: a child started by fork + exec does not
// hold its parent's lock.
#pragma once

#include <string>

namespace sarad {

class DirectoryLock {
 public:
  DirectoryLock() = default;  // holds nothing
  DirectoryLock(DirectoryLock&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }
  DirectoryLock& operator=(DirectoryLock&& other) noexcept;
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;
  ~DirectoryLock() { release(); }

  // Takes the lock of `dir` (its file `file_name`, created) without waiting.
  // False when another process holds it, with the holder's pid in *holder
  // (0 when it has not written it yet). Throws InputError when `dir` does
  // not exist, EnvironmentError when the file cannot be opened or locked.
  bool try_lock(const std::string& dir, const std::string& file_name, long* holder);
  bool held() const { return fd_ >= 0; }
  void release();

 private:
  int fd_ = -1;
};

}  // namespace sarad
