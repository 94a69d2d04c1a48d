// base: the error kinds of file writes, appends that leave no partial line,
// the directory lock and the progress line's ETA.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <csignal>
#include <filesystem>
#include <fstream>

#include "base/error.h"
#include "base/files.h"
#include "base/lock.h"
#include "base/progress.h"
#include "test_util.h"

namespace sarad {
namespace {

// Runs `body` with a file-size limit of `bytes` (SIGXFSZ ignored, so a write
// past it fails with EFBIG as on a full disk), then lifts the limit.
template <typename Body>
void with_file_size_limit(rlim_t bytes, Body body) {
  rlimit old{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old), 0);
  auto* previous = std::signal(SIGXFSZ, SIG_IGN);
  rlimit limited = old;
  limited.rlim_cur = bytes;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &limited), 0);
  body();
  ::setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, previous);
}

TEST(Files, AFailedAppendLeavesNoPartialLine) {
  testing::TempDir dir;
  const std::string path = dir.file("rows.csv");
  append_file(path, "a,b\n1,2\n");
  with_file_size_limit(12, [&] {
    try {
      append_file(path, "3,4,5,6,7,8\n");  // 4 bytes fit, the rest does not
      FAIL() << "the append past the limit succeeded";
    } catch (const EnvironmentError& e) {
      EXPECT_NE(std::string(e.what()).find(path + ": cannot append (File too large)"), std::string::npos) << e.what();
    }
  });
  EXPECT_EQ(testing::read_text(path), "a,b\n1,2\n");
  append_file(path, "3,4\n");
  EXPECT_EQ(testing::read_text(path), "a,b\n1,2\n3,4\n");
}

TEST(Files, WriteErrorsAreInputOrEnvironmentByTheirCause) {
  testing::TempDir dir;
  EXPECT_THROW(write_file_atomic(dir.file("missing/x.json"), "{}"), InputError);  // a directory the user named
  EXPECT_THROW(append_file(dir.file("missing/x.csv"), "1\n"), InputError);
  with_file_size_limit(4, [&] { EXPECT_THROW(write_file_atomic(dir.file("big.json"), "0123456789"), EnvironmentError); });
  EXPECT_FALSE(std::filesystem::exists(dir.file("big.json")));  // nothing half-written
}

// flock(2) locks belong to an open file: a second try, even from this
// process, is refused with the holder's pid until the first is released; a
// child forked and exec'd does not hold it; a missing directory is bad input.
TEST(DirectoryLock, OneHolderAtATimeNamedByItsPid) {
  testing::TempDir dir;
  DirectoryLock first, second;
  long holder = 0;
  ASSERT_TRUE(first.try_lock(dir.path(), "x.lock", &holder));
  EXPECT_TRUE(first.held());
  EXPECT_FALSE(second.try_lock(dir.path(), "x.lock", &holder));
  EXPECT_FALSE(second.held());
  EXPECT_EQ(holder, ::getpid());
  EXPECT_EQ(testing::read_text(dir.file("x.lock")), std::to_string(::getpid()) + "\n");
  EXPECT_NE(std::system(("flock -n " + dir.file("x.lock") + " true").c_str()), 0) << "another process took it";
  const pid_t child = ::fork();  // exec'd while the lock is held: it must not keep it
  if (child == 0) {
    ::execlp("sleep", "sleep", "5", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::usleep(300000);  // until it has exec'd (before, its copy of the descriptor holds the lock too)
  first.release();
  EXPECT_TRUE(second.try_lock(dir.path(), "x.lock", &holder)) << "the exec'd child holds the lock";
  ::kill(child, SIGKILL);
  testing::wait_exit(child);
  DirectoryLock moved = std::move(second);
  EXPECT_TRUE(moved.held());
  EXPECT_FALSE(first.try_lock(dir.path(), "x.lock", &holder));
  EXPECT_THROW(first.try_lock(dir.file("missing"), "x.lock", &holder), InputError);
}

TEST(Progress, EtaTextScalesItsUnit) {
  EXPECT_EQ(eta_text(100, 10), "ETA 10 s");
  EXPECT_EQ(eta_text(600, 1), "ETA 10 min");
  EXPECT_EQ(eta_text(3900, 1), "ETA 65 min");
  EXPECT_EQ(eta_text(7500, 1), "ETA 2 h 05 min");
  EXPECT_EQ(eta_text(100, 0), "ETA ?");
}

}  // namespace
}  // namespace sarad
