// The scene text: DiLu's description with the traffic view's gaps and times
// to collision, only available actions, and `sarad sim --scene-text`.
#include <gtest/gtest.h>

#include <cstdio>
#include <nlohmann/json.hpp>
#include <random>
#include <regex>
#include <sstream>

#include "scene/scene_text.h"
#include "sim/highway_env.h"
#include "sim/scene.h"
#include "sim/traffic_view.h"
#include "test_util.h"

namespace sarad {
namespace {

using nlohmann::json;

TEST(SceneTextTest, DescribesNeighboursWithGapsAndOnlyAvailableActions) {
  sim::HighwayEnv env(sim::make_preset("highway-v0"));
  env.reset(sim::load_scene(testing::data_path("highway-env/ref3_scene.json")));
  const std::string text = scene::scene_text(env.config(), env.state(), env.available_actions());
  EXPECT_NE(text.find("road with 4 lanes, and you are currently driving in the third lane from the left"), std::string::npos);
  EXPECT_NE(text.find("Your current position is (100.00, 8.00) m, speed is 25.00 m/s"), std::string::npos);
  // car 4: 20 m ahead on the right lane at 23 m/s -> 15 m gap closing at 2 m/s
  EXPECT_NE(text.find("Vehicle 4 is driving on the lane to your right and is ahead of you."), std::string::npos);
  EXPECT_NE(text.find("The gap is 15.00 m, its speed relative to yours is -2.00 m/s, and the time to collision is 7.50 s."),
            std::string::npos);
  // car 5: 30 m behind on the same lane, 2 m/s faster
  EXPECT_NE(text.find("Vehicle 5 is driving on the same lane as you and is behind you."), std::string::npos);
  EXPECT_EQ(text.find("Vehicle 3"), std::string::npos);  // two lanes away: not a neighbour
  EXPECT_NE(text.find("Turn-right - change lane to the right of the current lane Action_id: 2"), std::string::npos);
  env.step(sim::kLaneRight);
  const std::string after = scene::scene_text(env.config(), env.state(), env.available_actions());
  EXPECT_NE(after.find("the rightmost lane"), std::string::npos);
  EXPECT_EQ(after.find("Action_id: 2"), std::string::npos);  // no lane to the right any more
  EXPECT_NE(after.find("the gap is not closing"), std::string::npos);
}

// A car on the next lane that overlaps the ego's length is beside it: no gap
// and no time to collision (both would read 0.00, an imminent crash), but the
// lane change it forbids. A value that rounds to zero prints as 0.00.
TEST(SceneTextTest, ACarOverlappingTheEgoOnTheNextLaneIsBesideIt) {
  sim::HighwayEnv env(sim::make_preset("highway-v0"));
  env.reset(sim::parse_scene(R"({"ego": {"x": 100, "lane": 1, "speed": 25},
      "others": [{"x": 102, "lane": 0, "speed": 23}, {"x": 97, "lane": 2, "speed": 27},
                 {"x": 130, "lane": 1, "speed": 24.999}]})",
                             "beside"));
  const std::string text = scene::scene_description(env.config(), env.state());
  EXPECT_NE(text.find("- Vehicle 1 is driving on the lane to your left and is beside you."), std::string::npos) << text;
  EXPECT_NE(text.find("- Vehicle 2 is driving on the lane to your right and is beside you."), std::string::npos) << text;
  EXPECT_NE(text.find("It overlaps your length: a lane change into its lane would collide now; its speed relative to "
                      "yours is -2.00 m/s."),
            std::string::npos)
      << text;
  EXPECT_EQ(text.find("The gap is 0.00 m"), std::string::npos) << text;
  EXPECT_EQ(text.find("time to collision is 0.00 s"), std::string::npos) << text;
  // car 3: 0.001 m/s slower, 25 m ahead: "-0.00" before
  EXPECT_NE(text.find("its speed relative to yours is 0.00 m/s, and the time to collision is 25000.00 s."),
            std::string::npos)
      << text;
  EXPECT_EQ(text.find("-0.00"), std::string::npos) << text;
}

// The scene text tells the LLM the gaps and times to collision the rule
// expert and the shield act on (sim::view_of): per lane around the lane the
// ego drives to, the nearest vehicle ahead and behind, with the same numbers.
TEST(SceneTextTest, TellsTheGapsAndTimesToCollisionOfTheTrafficView) {
  sim::HighwayEnv env(sim::make_preset("sarad"));
  env.reset(5);
  std::mt19937_64 rng(11);
  const std::regex line(
      R"(- Vehicle (\d+) is driving on (the same lane as you|the lane to your left|the lane to your right) and is )"
      R"((ahead of|behind) you\..* The gap is ([0-9.]+) m, .* and (the time to collision is ([0-9.]+) s|the gap is not closing)\.)");
  const auto fixed2 = [](double v) {
    char text[32];
    std::snprintf(text, sizeof text, "%.2f", v);
    return std::string(text);
  };
  // every line of the text against the view of the same state
  const auto check = [&](const sim::EnvState& state) {
    const sim::TrafficView view = sim::view_of(env.config(), state);
    std::istringstream in(scene::scene_description(env.config(), state));
    int lines = 0;
    for (std::string row; std::getline(in, row);) {
      std::smatch m;
      if (!std::regex_match(row, m, line)) continue;
      const sim::LaneGaps& lane = m[2] == "the lane to your left" ? view.left()
                                  : m[2] == "the same lane as you"  ? view.own()
                                                                    : view.right();
      const bool ahead = m[3] == "ahead of";
      const double ttc = ahead ? lane.ttc_ahead : lane.ttc_behind;
      EXPECT_EQ(m[4].str(), fixed2(ahead ? lane.gap_ahead : lane.gap_behind)) << row;
      if (ttc < sim::kFar) {
        EXPECT_EQ(m[6].str(), fixed2(ttc)) << row;
      } else {
        EXPECT_EQ(m[5].str(), "the gap is not closing") << row;
      }
      ++lines;
    }
    return lines;
  };
  int lines_checked = 0, changing_lanes_checked = 0;
  for (int step = 0; step < 400; ++step) {
    lines_checked += check(env.state());
    // the same scene with the ego changing lanes (its target lane one over)
    sim::EnvState changing = env.state();
    sim::Vehicle& ego = changing.vehicles.front();
    ego.target_lane = ego.lane + (ego.lane + 1 < env.config().lanes_count ? 1 : -1);
    changing_lanes_checked += check(changing);
    const sim::StepResult& r = env.step(std::uniform_int_distribution<int>(0, sim::kNumActions - 1)(rng));
    if (r.terminated || r.truncated) env.reset();
  }
  EXPECT_GT(lines_checked, 1000);
  EXPECT_GT(changing_lanes_checked, 1000);
}

TEST(SceneTextTest, SimPrintsItPerStep) {
  const auto r = testing::run_sarad({"sim", "--init", testing::data_path("highway-env/ref3_scene.json"), "--actions",
                                     "IDLE,FASTER", "--scene-text"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = [&] {
    std::vector<json> out;
    std::istringstream in(r.out);
    for (std::string line; std::getline(in, line);) out.push_back(json::parse(line));
    return out;
  }();
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[0]["scene_text_version"], scene::kSceneTextVersion);
  for (size_t k = 1; k < lines.size(); ++k) EXPECT_NE(lines[k]["scene_text"].get<std::string>().find("Available actions:"), std::string::npos);
}

}  // namespace
}  // namespace sarad
