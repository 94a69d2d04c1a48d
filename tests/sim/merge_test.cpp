// merge-v0 and merge-v1 (the connected-lane neighbour search) against highway-env 1.12.1's own
// recordings (tests/data/highway-env/scn_merge-v*_seed*.jsonl, docs/spec/merge.md); the
// generic variant's keys, scene and end (its recordings: scenario_recording_test.cpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "base/error.h"
#include "sim/config.h"
#include "sim/highway_env.h"
#include "sim/merge.h"
#include "sim/recording.h"
#include "test_util.h"

namespace sarad::sim {
namespace {

using namespace recording;

class MergeRecordingTest : public ::testing::TestWithParam<const char*> {};

// The recorded episode from its seed and actions: every vehicle, the
// obstacle, the observation, reward, terms, end flags and available actions.
TEST_P(MergeRecordingTest, ReplaysTheEpisodeFromTheSeed) {
  const std::vector<json> lines = read_recording(GetParam());
  const json& header = lines[0];
  EnvConfig config = make_preset(header["env"].get<std::string>());
  apply_config_json(&config, header["config"].dump(), "header");
  HighwayEnv env(config);
  env.reset(header["seed"].get<uint64_t>());
  expect_vehicles(header, lines[1], env.state(), "reset");
  expect_observation(lines[1], env.observation(), "reset");
  expect_terms(env.reward_term_names(), env.reward_terms(lines[1]["info"]["action"].get<int>()), lines[1]["info"]["rewards"], "reset");
  ASSERT_GT(lines.size(), 2u);
  for (size_t k = 2; k < lines.size(); ++k) {
    const json& line = lines[k];
    const std::string where = "t=" + std::to_string(line["t"].get<int>());
    const StepResult& r = env.step(line["action"].get<int>());
    expect_vehicles(header, line, env.state(), where);
    expect_observation(line, *r.observation, where);
    expect_close(r.reward, line["reward"].get<double>(), where + " reward");
    expect_terms(env.reward_term_names(), r.rewards, line["info"]["rewards"], where);
    EXPECT_EQ(r.terminated, line["terminated"].get<bool>()) << where;
    EXPECT_EQ(r.truncated, line["truncated"].get<bool>()) << where;
    EXPECT_EQ(r.speed, line["info"]["speed"].get<double>()) << where;
    EXPECT_EQ(r.crashed, line["info"]["crashed"].get<bool>()) << where;
    const AvailableActions actions = env.available_actions();
    const std::vector<int> available(actions.begin(), actions.end());
    EXPECT_EQ(available, line["available_actions"].get<std::vector<int>>()) << where;
  }
  EXPECT_TRUE(env.last_step().terminated) << "every merge recording ends by termination";
}

INSTANTIATE_TEST_SUITE_P(Recordings, MergeRecordingTest,
                         ::testing::Values("scn_merge-v0_seed0.jsonl", "scn_merge-v0_seed5.jsonl",
                                           "scn_merge-v1_seed0.jsonl", "scn_merge-v1_seed5.jsonl"));

// reset(seed) draws highway-env's scene through merge_scene alone.
TEST(MergeSceneTest, DrawsTheRecordedScene) {
  const std::vector<json> lines = read_recording("scn_merge-v0_seed0.jsonl");
  const MergeRoad road = merge_road(kMergeV0);
  NumpyGenerator rng(0);
  EnvState state;
  state.road = std::shared_ptr<const RoadNetwork>(&road.network, [](const RoadNetwork*) {});
  state.vehicles = merge_scene(road, {20, 25, 30}, &rng);
  expect_vehicles(lines[0], lines[1], state, "scene");
}

// The obstacle at the end of the merge lane stops what drives into it:
// the vehicle takes the whole impact, the obstacle neither moves nor acts.
TEST(MergeObstacleTest, AVehicleDrivingIntoItCrashesAndTheObstacleStays) {
  HighwayEnv env(make_preset("merge-v0"));
  env.reset(uint64_t{0});
  EnvState state = env.snapshot();
  Vehicle& npc = state.vehicles[1];
  const Vehicle obstacle = state.vehicles.back();
  ASSERT_TRUE(obstacle.is_obstacle);
  npc.x = obstacle.x - 4;
  npc.y = obstacle.y;
  npc.speed = 10;
  npc.target_speed = 10;
  npc.lane = npc.target_lane = env.road().lane_id("b", "c", 2);
  env.restore(state);
  env.step(kIdle);
  const Vehicle& after = env.state().vehicles.back();
  EXPECT_TRUE(env.state().vehicles[1].crashed);
  EXPECT_TRUE(after.crashed);
  EXPECT_EQ(after.x, obstacle.x);
  EXPECT_EQ(after.y, obstacle.y);
  EXPECT_EQ(after.speed, 0);
  EXPECT_LT(env.state().vehicles[1].x, obstacle.x) << "pushed back, not through";
}

TEST(MergeConfigTest, KeysMergeEnvDoesNotReadAreErrors) {
  EnvConfig config = make_preset("merge-v0");
  try {
    apply_config_json(&config, R"({"lanes_count": 3})", "--config");
    FAIL() << "lanes_count accepted";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "--config: lanes_count: not read by merge-v0");
  }
  EXPECT_THROW(apply_config_json(&config, R"({"neighbour_vehicles_connected_lanes": 1})", "c"), InputError);
  apply_config_json(&config, R"({"neighbour_vehicles_connected_lanes": true})", "c");
  EXPECT_TRUE(config.neighbour_vehicles_connected_lanes);
  EXPECT_TRUE(make_preset("merge-v1").neighbour_vehicles_connected_lanes);
  EXPECT_FALSE(make_preset("merge-v0").neighbour_vehicles_connected_lanes);
  apply_config_json(&config, R"({"merging_speed_reward": -1, "lane_change_reward": 0})", "c");
  EXPECT_EQ(config.merging_speed_reward, -1);
  EnvConfig highway = make_preset("highway-v0");
  EXPECT_THROW(apply_config_json(&highway, R"({"merging_speed_reward": -1})", "c"), InputError);
}

TEST(MergeConfigTest, UnknownPresetSuggestsTheNearest) {
  try {
    make_preset("merge-v9");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("merge-v0"), std::string::npos) << e.what();
  }
}

// The message InputError gives for `json` on `preset`.
std::string config_error(const std::string& preset, const std::string& json) {
  EnvConfig config = make_preset(preset);
  try {
    apply_config_json(&config, json, "--config");
  } catch (const InputError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(MergeGenericConfigTest, BadSizesAreOneLineErrorsNamingTheKey) {
  EXPECT_EQ(config_error("merge-generic-v0", R"({"before_merge_length": -10})"),
            "--config: before_merge_length: must be a finite number > 0, got -10");
  EXPECT_EQ(config_error("merge-generic-v0", R"({"converge_merge_length": 0})"),
            "--config: converge_merge_length: must be a finite number > 0, got 0");
  EXPECT_EQ(config_error("merge-generic-v0", R"({"after_merge_length": 89.9})"),
            "--config: after_merge_length: must be a finite number >= 90, got 89.9");
  EXPECT_EQ(config_error("merge-generic-v0", R"({"lanes_count": 0})"), "--config: lanes_count: must be in [1, 100], got 0");
  EXPECT_EQ(config_error("merge-generic-v0", R"({"duration": 10})"), "--config: duration: not read by merge-generic-v0");
  EXPECT_EQ(config_error("merge-v0", R"({"parallel_merge_length": 50})"),
            "--config: parallel_merge_length: not read by merge-v0");
  EXPECT_EQ(config_error("merge-generic-v0", R"({"after_merge_length": 90, "lanes_count": 1})"), "accepted");
}

// Every key written out reads back as the same config.
TEST(MergeGenericConfigTest, ConfigRoundTrips) {
  EnvConfig config = make_preset("merge-generic-v1");
  apply_config_json(&config, R"({"lanes_count": 3, "vehicles_count": 7, "before_merge_length": 99.5,
                                 "converge_merge_length": 40, "parallel_merge_length": 60, "after_merge_length": 95})",
                    "c");
  EnvConfig again = make_preset("merge-generic-v1");
  apply_config_json(&again, config_to_json(config), "json");
  EXPECT_EQ(again, config);
  EXPECT_TRUE(again.neighbour_vehicles_connected_lanes);
}

// MergeGenericEnv's scene on three lanes: the ego on the last lane at 30 m,
// the others on a -> b (or past it, on b -> c) more than 15 m apart on a lane
// and never beyond before + converge + parallel, the merging vehicle 60 m
// along the ramp, the obstacle last.
TEST(MergeGenericSceneTest, PlacesTheVehiclesApartAlongTheirLanes) {
  const MergeLayout layout{3, 100, 50, 60, 90};
  const MergeRoad road = merge_road(layout);
  NumpyGenerator rng(11);
  const std::vector<Vehicle> vehicles = merge_generic_scene(road, layout, 40, {20, 25, 30}, &rng);
  ASSERT_GE(vehicles.size(), 3u + 5u);
  EXPECT_LT(vehicles.size(), 3u + 40u) << "40 vehicles do not fit 15 m apart on 3 x 210 m";
  EXPECT_EQ(vehicles.front().x, 30);
  EXPECT_EQ(vehicles.front().y, 8);
  const Vehicle& merging = vehicles[vehicles.size() - 2];
  EXPECT_EQ(merging.x, 60);
  EXPECT_EQ(merging.y, 18.5);
  EXPECT_EQ(merging.target_speed, 30);
  EXPECT_TRUE(vehicles.back().is_obstacle);
  EXPECT_EQ(vehicles.back().x, 210);
  for (size_t i = 0; i + 2 < vehicles.size(); ++i) {
    EXPECT_LE(vehicles[i].x, 210);
    for (size_t j = 0; j < i; ++j) {
      if (vehicles[i].y == vehicles[j].y) {
        EXPECT_GT(std::fabs(vehicles[i].x - vehicles[j].x), 15) << i << " " << j;
      }
    }
  }
}

// The end is the road's length less 90 m; on three lanes the merging term
// watches (b, c, 2), a highway lane.
TEST(MergeGenericEnvTest, EndsPastTheLayoutsEndAndWatchesLaneTwoOfTheParallelSection) {
  EnvConfig config = make_preset("merge-generic-v0");
  apply_config_json(&config, R"({"lanes_count": 3, "vehicles_count": 0, "before_merge_length": 60,
                                 "converge_merge_length": 30, "parallel_merge_length": 30, "after_merge_length": 90})",
                    "c");
  HighwayEnv env(config);
  env.reset(1);
  const double end_x = 60 + 30 + 30 + 90 - 90;
  for (int step = 0; step < 20; ++step) {
    const StepResult& r = env.step(kIdle);
    const Vehicle& ego = env.state().vehicles.front();
    EXPECT_EQ(r.terminated, ego.crashed || ego.x > end_x) << step;
    if (ego.lane == env.road().lane_id("b", "c", 2)) {
      EXPECT_EQ(r.rewards.merging_speed, (ego.target_speed - ego.speed) / ego.target_speed) << step;
    }
    if (r.terminated) return;
  }
  FAIL() << "the ego at 30 m/s passes x = " << end_x << " within 20 s";
}

}  // namespace
}  // namespace sarad::sim
