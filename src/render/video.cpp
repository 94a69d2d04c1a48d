#include "render/video.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstring>
#include <filesystem>
#include <vector>

#include "base/error.h"
#include "base/files.h"

extern char** environ;

namespace sarad::render {

namespace {

std::string last_line(const std::string& text) {
  std::string t = text;
  while (!t.empty() && (t.back() == '\n' || t.back() == '\r')) t.pop_back();
  const size_t nl = t.find_last_of('\n');
  return nl == std::string::npos ? t : t.substr(nl + 1);
}

}  // namespace

Mp4Writer::Mp4Writer(const std::string& path, int width, int height, int frames_per_second)
    : path_(path), temp_(path + ".tmp-" + std::to_string(::getpid()) + ".mp4"), log_(temp_ + ".log") {
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  if (!dir.empty() && !std::filesystem::is_directory(dir))
    throw InputError(path + ": cannot write (no directory " + dir.string() + ")");
  const std::string size = std::to_string(width) + "x" + std::to_string(height);
  const std::string fps = std::to_string(frames_per_second);
  // yuv420p (what players expect) needs even sizes: pad by one pixel if odd.
  std::vector<std::string> args = {"ffmpeg", "-nostdin", "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt",
                                   "rgb24", "-s", size, "-r", fps, "-i", "-", "-vf",
                                   "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264", "-pix_fmt", "yuv420p",
                                   "-crf", "20", "-movflags", "+faststart", "-f", "mp4", temp_};
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[0], STDIN_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int spawned = ::posix_spawnp(&pid, "ffmpeg", &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(fds[0]);
  if (spawned != 0) {
    ::close(fds[1]);
    std::filesystem::remove(log_);
    throw InputError(path + ": cannot start ffmpeg (" + std::strerror(spawned) + "); writing MP4 needs it: apt-get install ffmpeg");
  }
  pid_ = pid;
  pipe_ = ::fdopen(fds[1], "w");
  std::signal(SIGPIPE, SIG_IGN);  // ffmpeg failing shows as a write error, then in its log
}

Mp4Writer::~Mp4Writer() {
  if (pid_ < 0) return;
  if (pipe_) std::fclose(pipe_);
  ::kill(pid_, SIGTERM);
  ::waitpid(pid_, nullptr, 0);
  std::error_code ec;
  std::filesystem::remove(temp_, ec);
  std::filesystem::remove(log_, ec);
}

void Mp4Writer::add_frame(const sim::Image& frame) {
  rgb_.clear();
  frame.append_rgb(&rgb_);
  std::fwrite(rgb_.data(), 1, rgb_.size(), pipe_);  // failures show in finish()
}

void Mp4Writer::finish() {
  const bool written = std::fclose(pipe_) == 0;
  pipe_ = nullptr;
  int status = 0;
  ::waitpid(pid_, &status, 0);
  pid_ = -1;
  std::error_code ec;
  const std::string log = std::filesystem::exists(log_) ? read_file(log_) : "";
  std::filesystem::remove(log_, ec);
  if (!written || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::filesystem::remove(temp_, ec);
    throw InputError(path_ + ": ffmpeg failed: " + (log.empty() ? "no message" : last_line(log)));
  }
  std::filesystem::rename(temp_, path_, ec);
  if (ec) throw InputError(path_ + ": cannot write (" + ec.message() + ")");
}

}  // namespace sarad::render
