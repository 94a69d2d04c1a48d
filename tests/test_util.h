// Helpers for tests that run the sarad binary and read the reference data.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace sarad::testing {

inline std::string data_path(const std::string& name) { return std::string(SARAD_TEST_DATA) + "/" + name; }

inline std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

inline std::vector<std::string> read_lines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty()) lines.push_back(line);
  }
  return lines;
}

// The lines of an episodes.csv without the last column (wall seconds, the
// only one that may differ between otherwise identical runs).
inline std::vector<std::string> rows_without_wall_time(const std::string& path) {
  std::vector<std::string> rows;
  // the last two columns: wall_seconds, run_seconds
  for (const std::string& line : read_lines(path)) rows.push_back(line.substr(0, line.rfind(',', line.rfind(',') - 1)));
  return rows;
}

// A fresh directory under the system temp dir, removed with the object.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "sarad-test-XXXXXX").string();
    path_ = ::mkdtemp(pattern.data());
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::string file(const std::string& name) const { return path_ + "/" + name; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

struct RunResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

inline std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// Runs build/sarad with the arguments (each quoted for the shell), after
// `shell_prefix` (e.g. "ulimit -f 16;") when given.
inline RunResult run_sarad(const std::vector<std::string>& args, const std::string& shell_prefix = "") {
  TempDir dir;
  std::string command = shell_prefix + " exec " + shell_quote(SARAD_BINARY);
  for (const auto& a : args) command += " " + shell_quote(a);
  command += " >" + dir.file("out") + " 2>" + dir.file("err");
  const int status = std::system(command.c_str());
  RunResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_text(dir.file("out"));
  r.err = read_text(dir.file("err"));
  return r;
}

// `args` fail with exit status 2 and a one-line error containing `needle`.
inline void expect_input_error(const std::vector<std::string>& args, const std::string& needle) {
  const RunResult r = run_sarad(args);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << "stderr: " << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line: " << r.err;
}

// Starts build/sarad in the background (output to files in `log_dir`).
inline pid_t spawn_sarad(const std::vector<std::string>& args, const std::string& log_dir) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const std::string out = log_dir + "/spawn.out", err = log_dir + "/spawn.err";
    if (!std::freopen(out.c_str(), "w", stdout) || !std::freopen(err.c_str(), "w", stderr)) ::_exit(127);
    std::vector<char*> argv;
    std::string binary = SARAD_BINARY;
    argv.push_back(binary.data());
    std::vector<std::string> copies = args;
    for (auto& a : copies) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(binary.c_str(), argv.data());
    ::_exit(127);
  }
  return pid;
}

// Exit status of a spawned process (128 + signal when killed).
inline int wait_exit(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// Polls until `path` exists or `seconds` pass.
inline bool wait_for_file(const std::string& path, double seconds) {
  for (int k = 0; k < static_cast<int>(seconds * 200); ++k) {
    if (std::filesystem::exists(path)) return true;
    ::usleep(5000);
  }
  return false;
}

}  // namespace sarad::testing
