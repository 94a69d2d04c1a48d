// `sarad sim` replays every trajectory recorded from highway-env 1.12.1
// (tests/data/highway-env) and reproduces it: positions, speeds, headings and
// observations within the precision the files were written with (10
// significant digits: 5e-10 relative, at least 5e-10 absolute), identical
// lanes, crash flags and episode ends, rewards within 1e-9.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "test_util.h"

namespace sarad {
namespace {

using nlohmann::json;
using testing::data_path;

struct Tolerances {
  double state = 5e-10;  // relative to max(1, |value|): half the last of 10 significant digits
  double reward = 1e-9;
};

void expect_rows_near(const json& want, const json& got, const std::vector<std::string>& fields,
                      const std::string& where) {
  ASSERT_EQ(want.size(), got.size()) << where << ": row count";
  for (size_t r = 0; r < want.size(); ++r) {
    ASSERT_EQ(want[r].size(), got[r].size()) << where << " row " << r;
    for (size_t c = 0; c < want[r].size(); ++c) {
      const std::string at = where + " row " + std::to_string(r) + " " + (c < fields.size() ? fields[c] : "col");
      const json& w = want[r][c];
      const json& g = got[r][c];
      if (w.is_null()) {
        EXPECT_TRUE(g.is_null()) << at;
      } else if (c < fields.size() &&
                 (fields[c] == "lane" || fields[c] == "target_lane" || fields[c] == "crashed")) {
        EXPECT_EQ(w.get<int>(), g.get<int>()) << at;
      } else {
        EXPECT_NEAR(w.get<double>(), g.get<double>(), Tolerances{}.state * std::max(1.0, std::fabs(w.get<double>()))) << at;
      }
    }
  }
}

void replay(const std::string& name) {
  const auto want = testing::read_lines(data_path("highway-env/" + name));
  ASSERT_GE(want.size(), 2u);
  const json header = json::parse(want[0]);
  testing::TempDir dir;
  std::ofstream(dir.file("config.json")) << header["config"].dump();
  std::string actions;
  for (const auto& a : header["actions"]) actions += (actions.empty() ? "" : ",") + std::to_string(a.get<int>());
  std::vector<std::string> args = {"sim", "--env", header["env"].get<std::string>(), "--config",
                                   dir.file("config.json"), "--actions", actions, "--out", dir.file("out.jsonl")};
  if (header["init"].is_null()) {
    args.insert(args.end(), {"--seed", std::to_string(header["seed"].get<int>())});
  } else {
    args.insert(args.end(), {"--init", data_path("highway-env/" + header["init"].get<std::string>())});
  }
  const bool frames = header.contains("frame_fields");
  if (frames) args.push_back("--frames");
  const auto run = testing::run_sarad(args);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto got = testing::read_lines(dir.file("out.jsonl"));
  ASSERT_EQ(got.size(), want.size()) << "number of lines (episode end)";

  const auto veh_fields = header["veh_fields"].get<std::vector<std::string>>();
  EXPECT_EQ(json::parse(got[0])["delta"].size(), header["delta"].size());
  for (size_t k = 0; k < header["delta"].size(); ++k) {
    if (!header["delta"][k].is_null()) EXPECT_NEAR(json::parse(got[0])["delta"][k].get<double>(), header["delta"][k].get<double>(), 1e-9);
  }
  for (size_t line = 1; line < want.size(); ++line) {
    const json w = json::parse(want[line]);
    const json g = json::parse(got[line]);
    const std::string where = name + " t=" + std::to_string(w["t"].get<int>());
    ASSERT_EQ(g["kind"], w["kind"]) << where;
    expect_rows_near(w["veh"], g["veh"], veh_fields, where + " veh");
    expect_rows_near(w["obs"], g["obs"], {}, where + " obs");
    EXPECT_EQ(g["speed_index"], w["speed_index"]) << where;
    if (w["kind"] != "step") continue;
    EXPECT_NEAR(g["reward"].get<double>(), w["reward"].get<double>(), Tolerances{}.reward) << where;
    for (const auto& [term, value] : w["rewards"].items()) {
      EXPECT_NEAR(g["rewards"][term].get<double>(), value.get<double>(), Tolerances{}.reward) << where << " " << term;
    }
    EXPECT_EQ(g["terminated"], w["terminated"]) << where;
    EXPECT_EQ(g["truncated"], w["truncated"]) << where;
    EXPECT_EQ(g["available"], w["available"]) << where;
    if (frames) {
      const auto frame_fields = header["frame_fields"].get<std::vector<std::string>>();
      ASSERT_EQ(g["frames"].size(), w["frames"].size()) << where;
      for (size_t f = 0; f < w["frames"].size(); ++f) {
        expect_rows_near(w["frames"][f], g["frames"][f], frame_fields, where + " frame " + std::to_string(f));
      }
    }
  }
}

TEST(ReferenceReplayTest, HighwayV0Seed0LaneChanges) { replay("ref1_highway-v0_seed0.jsonl"); }
TEST(ReferenceReplayTest, HighwayFastV0Seed0) { replay("ref2_highway-fast-v0_seed0.jsonl"); }
TEST(ReferenceReplayTest, SceneFileWithMobilFrames) { replay("ref3_highway-v0_scene_frames.jsonl"); }
TEST(ReferenceReplayTest, RearEndCrashFrames) { replay("ref4_highway-v0_seed1_crash_frames.jsonl"); }
TEST(ReferenceReplayTest, SaradPresetSeed3Crash) { replay("ref5_sarad-preset_seed3.jsonl"); }
TEST(ReferenceReplayTest, TruncatedAfterFortySeconds) { replay("ref6_highway-v0_seed4_truncated.jsonl"); }

// The seeded scene equals the scene file recorded for it.
TEST(ReferenceReplayTest, Seed0SceneEqualsInitFile) {
  testing::TempDir dir;
  const auto run = testing::run_sarad({"sim", "--env", "highway-v0", "--config", R"({"vehicles_count": 10})",
                                       "--seed", "0", "--actions", "IDLE", "--dump-scene", dir.file("scene.json"),
                                       "--out", dir.file("out.jsonl")});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const json got = json::parse(testing::read_text(dir.file("scene.json")));
  const json want = json::parse(testing::read_text(data_path("highway-env/ref1_init.json")));
  ASSERT_EQ(got["others"].size(), want["others"].size());
  for (const char* key : {"x", "y", "speed", "target_speed"}) {
    EXPECT_NEAR(got["ego"][key].get<double>(), want["ego"][key].get<double>(), 1e-12) << key;
    for (size_t k = 0; k < want["others"].size(); ++k) {
      EXPECT_NEAR(got["others"][k][key].get<double>(), want["others"][k][key].get<double>(), 1e-12) << key << k;
    }
  }
  for (size_t k = 0; k < want["others"].size(); ++k) {
    EXPECT_NEAR(got["others"][k]["delta"].get<double>(), want["others"][k]["delta"].get<double>(), 1e-15);
    EXPECT_NEAR(got["others"][k]["timer"].get<double>(), want["others"][k]["timer"].get<double>(), 1e-12);
    EXPECT_EQ(got["others"][k]["lane"], want["others"][k]["lane"]);
  }
}

}  // namespace
}  // namespace sarad
