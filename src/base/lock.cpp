#include "base/lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "base/error.h"

namespace sarad {
namespace {

// The pid written in the lock file open as `fd` (0 when none is yet).
long written_pid(int fd) {
  char buffer[32] = {};
  const ssize_t n = ::pread(fd, buffer, sizeof buffer - 1, 0);
  if (n <= 0) return 0;
  try {
    return std::stol(std::string(buffer, static_cast<size_t>(n)));
  } catch (const std::exception&) {
    return 0;
  }
}

}  // namespace

DirectoryLock& DirectoryLock::operator=(DirectoryLock&& other) noexcept {
  if (this != &other) {
    release();
    fd_ = other.fd_;
    other.fd_ = -1;
  }
  return *this;
}

void DirectoryLock::release() {
  if (fd_ >= 0) ::close(fd_);  // closing the last descriptor releases the flock
  fd_ = -1;
}

bool DirectoryLock::try_lock(const std::string& dir, const std::string& file_name, long* holder) {
  release();
  const std::string path = dir + "/" + file_name;
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) {
    const std::string message = path + ": cannot open the lock file (" + std::strerror(errno) + ")";
    if (errno == ENOENT || errno == ENOTDIR) throw InputError(message);
    throw EnvironmentError(message);
  }
  while (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    if (errno == EINTR) continue;
    const int error_number = errno;
    if (error_number == EWOULDBLOCK) {
      // the holder writes its pid right after taking the lock: give it a moment
      long pid = written_pid(fd);
      for (int k = 0; pid == 0 && k < 20; ++k) {
        ::usleep(10000);
        pid = written_pid(fd);
      }
      ::close(fd);
      if (holder) *holder = pid;
      return false;
    }
    ::close(fd);
    throw EnvironmentError(path + ": cannot lock (" + std::strerror(error_number) + ")");
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
    const int error_number = errno;
    ::close(fd);
    throw EnvironmentError(path + ": cannot write the lock file (" + std::strerror(error_number) + ")");
  }
  fd_ = fd;
  return true;
}

}  // namespace sarad
