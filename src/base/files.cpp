#include "base/files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "base/error.h"

namespace sarad {
namespace {

// The error kind of a failed write to `path` (see files.h).
[[noreturn]] void throw_write_error(const std::string& path, const std::string& what, int error_number) {
  const std::string message = path + ": " + what + " (" + std::strerror(error_number) + ")";
  if (error_number == ENOENT || error_number == ENOTDIR) throw InputError(message);
  throw EnvironmentError(message);
}

// Writes all of `text` to `fd`; false with errno set when a write fails.
bool write_all(int fd, const std::string& text) {
  for (size_t done = 0; done < text.size();) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return false;
    done += static_cast<size_t>(n);
  }
  return true;
}

}  // namespace

void write_file_atomic(const std::string& path, const std::string& content) {
  const std::string temp = path + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw_write_error(path, "cannot write", errno);
  if (!write_all(fd, content) || ::close(fd) != 0) {
    const int error_number = errno;
    ::close(fd);
    std::remove(temp.c_str());
    throw_write_error(path, "write failed", error_number);
  }
  if (std::rename(temp.c_str(), path.c_str()) != 0) {
    const int error_number = errno;
    std::remove(temp.c_str());
    throw_write_error(path, "cannot replace", error_number);
  }
}

void append_file(const std::string& path, const std::string& text) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw_write_error(path, "cannot append", errno);
  struct stat before {};
  const bool sized = ::fstat(fd, &before) == 0;
  if (!write_all(fd, text)) {
    const int error_number = errno;
    const bool restored = sized && ::ftruncate(fd, before.st_size) == 0;
    ::close(fd);
    throw_write_error(path, restored ? "cannot append" : "cannot append, a partial line is left", error_number);
  }
  if (::close(fd) != 0) throw_write_error(path, "cannot append", errno);
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open (" + std::strerror(errno) + ")");
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace sarad
