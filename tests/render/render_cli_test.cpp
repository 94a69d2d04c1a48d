// `sarad render` (sarad-learn): a policy driven into the replay viewer, a
// recorded trajectory rendered, bad input named.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "test_util.h"

namespace sarad::render {
namespace {

using sarad::testing::data_path;
using sarad::testing::run_sarad;
using sarad::testing::TempDir;

TEST(Cli, RenderDrivesAPolicyIntoTheViewer) {
  TempDir dir;
  const std::string html = dir.file("rule.html");
  const auto r = run_sarad({"render", "--policy", "rule", "--episode-seed", "5", "--out", html});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("40 steps, 601 frames"), std::string::npos) << r.out;
  const std::string page = sarad::testing::read_text(html);
  EXPECT_NE(page.find("\"source\":\"expert\""), std::string::npos);
  EXPECT_NE(page.find("You are driving on a road with 4 lanes"), std::string::npos) << "scene text per step";
  sarad::testing::expect_input_error({"render", "--episode-seed", "1", "--out", dir.file("a.gif")}, "--policy greedy needs --run");
  sarad::testing::expect_input_error(
      {"render", "--policy", "random", "--shield", "all", "--episode-seed", "1", "--out", dir.file("a.gif")},
      "--shield all needs --predictor");
  sarad::testing::expect_input_error({"render", "--policy", "rule", "--episode-seed", "1", "--out", dir.file("a.jpg")},
                                     "unknown render format");
  sarad::testing::expect_input_error({"render", "--out", dir.file("a.gif")}, "either --episode-seed S");
  const auto recorded = run_sarad({"render", "--trajectory", data_path("highway-env/ref4_highway-v0_seed1_crash_frames.jsonl"),
                                   "--out", dir.file("ref4.gif")});
  ASSERT_EQ(recorded.exit_code, 0) << recorded.err;
  EXPECT_NE(recorded.out.find("18 steps, 271 frames"), std::string::npos) << recorded.out;
  sarad::testing::expect_input_error({"render", "--trajectory", data_path("highway-env/README.md"), "--out", dir.file("b.gif")},
                                     "README.md:1:");
}

}  // namespace
}  // namespace sarad::render
