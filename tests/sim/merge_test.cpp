// merge-v0 against highway-env 1.12.1's own recordings
// (tests/data/highway-env/scn_merge-v0_seed*.jsonl, docs/spec/merge.md).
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
#include "test_util.h"

namespace sarad::sim {
namespace {

using json = nlohmann::json;

// The lines of a recording: header, reset, steps (the "end" line dropped).
std::vector<json> read_recording(const std::string& name) {
  std::vector<json> lines;
  for (const std::string& line : testing::read_lines(testing::data_path("highway-env/" + name))) {
    json j = json::parse(line);
    if (j["kind"] != "end") lines.push_back(std::move(j));
  }
  return lines;
}

LaneId lane_of(const RoadNetwork& network, const json& index) {
  return network.lane_id(index[0].get<std::string>(), index[1].get<std::string>(), index[2].get<int>());
}

// Field `name` of a recorded vehicle row (fields: the header's veh_fields).
const json& field(const json& header, const json& row, const char* name) {
  const json& fields = header["veh_fields"];
  for (size_t k = 0; k < fields.size(); ++k) {
    if (fields[k] == name) return row[k];
  }
  throw std::out_of_range(name);
}

// Within 1e-9 relative to max(1, |want|): the recordings are repr-exact.
void expect_close(double got, double want, const std::string& what) {
  EXPECT_NEAR(got, want, 1e-9 * std::max(1.0, std::fabs(want))) << what;
}

// The vehicles (then the obstacle) of a reset or step line.
void expect_vehicles(const json& header, const json& line, const EnvState& state, const std::string& where) {
  const RoadNetwork& road = *state.road;
  const json& rows = line["veh"];
  const json& objects = line["obj"];
  ASSERT_EQ(state.vehicles.size(), rows.size() + objects.size()) << where;
  for (size_t k = 0; k < rows.size(); ++k) {
    const std::string at = where + " vehicle " + std::to_string(k);
    const Vehicle& v = state.vehicles[k];
    const json& row = rows[k];
    EXPECT_EQ(v.is_ego, k == 0) << at;
    EXPECT_FALSE(v.is_obstacle) << at;
    for (const auto& [name, value] : {std::pair{"x", v.x}, std::pair{"y", v.y}, std::pair{"vx", v.vx()},
                                      std::pair{"vy", v.vy()}, std::pair{"heading", v.heading},
                                      std::pair{"speed", v.speed}, std::pair{"target_speed", v.target_speed}}) {
      expect_close(value, field(header, row, name).get<double>(), at + " " + name);
    }
    EXPECT_EQ(v.lane, lane_of(road, field(header, row, "lane"))) << at;
    EXPECT_EQ(v.target_lane, lane_of(road, field(header, row, "target_lane"))) << at;
    EXPECT_EQ(v.crashed, field(header, row, "crashed").get<bool>()) << at;
    if (k == 0) {
      EXPECT_EQ(v.speed_index, field(header, row, "speed_index").get<int>()) << at;
    } else {
      expect_close(v.timer, field(header, row, "timer").get<double>(), at + " timer");
      expect_close(v.delta, field(header, row, "delta").get<double>(), at + " delta");
    }
  }
  for (size_t k = 0; k < objects.size(); ++k) {  // obj_fields: id, kind, x, y, heading, crashed, hit
    const std::string at = where + " object " + std::to_string(k);
    const Vehicle& o = state.vehicles[rows.size() + k];
    EXPECT_TRUE(o.is_obstacle) << at;
    EXPECT_EQ(o.x, objects[k][2].get<double>()) << at;
    EXPECT_EQ(o.y, objects[k][3].get<double>()) << at;
    EXPECT_EQ(o.heading, objects[k][4].get<double>()) << at;
    EXPECT_EQ(o.speed, 0) << at;
    EXPECT_EQ(o.crashed, objects[k][5].get<bool>()) << at;
  }
}

void expect_observation(const json& line, const Observation& obs, int columns, const std::string& where) {
  const json& rows = line["obs"];
  ASSERT_EQ(obs.size(), rows.size() * columns) << where;
  for (size_t r = 0; r < rows.size(); ++r) {
    for (int c = 0; c < columns; ++c) {
      EXPECT_EQ(obs[r * columns + c], rows[r][c].get<float>()) << where << " obs " << r << "," << c;
    }
  }
}

void expect_terms(const RewardTerms& terms, const json& want, const std::string& where) {
  ASSERT_EQ(want.size(), reward_term_names(Scenario::kMerge).size()) << where;
  for (const RewardTermName& t : reward_term_names(Scenario::kMerge)) {
    const json& value = want.at(t.name);  // collision and lane change are Python bools
    expect_close(terms.*t.term, value.is_boolean() ? double{value.get<bool>()} : value.get<double>(), where + " " + t.name);
  }
}

class MergeRecordingTest : public ::testing::TestWithParam<const char*> {};

// The recorded episode from its seed and actions: every vehicle, the
// obstacle, the observation, reward, terms, end flags and available actions.
TEST_P(MergeRecordingTest, ReplaysTheEpisodeFromTheSeed) {
  const std::vector<json> lines = read_recording(GetParam());
  const json& header = lines[0];
  EnvConfig config = make_preset(header["env"].get<std::string>());
  apply_config_json(&config, header["config"].dump(), "header");
  HighwayEnv env(config);
  const int columns = env.observation_columns();
  env.reset(header["seed"].get<uint64_t>());
  expect_vehicles(header, lines[1], env.state(), "reset");
  expect_observation(lines[1], env.observation(), columns, "reset");
  expect_terms(env.reward_terms(lines[1]["info"]["action"].get<int>()), lines[1]["info"]["rewards"], "reset");
  ASSERT_GT(lines.size(), 2u);
  for (size_t k = 2; k < lines.size(); ++k) {
    const json& line = lines[k];
    const std::string where = "t=" + std::to_string(line["t"].get<int>());
    const StepResult& r = env.step(line["action"].get<int>());
    expect_vehicles(header, line, env.state(), where);
    expect_observation(line, *r.observation, columns, where);
    expect_close(r.reward, line["reward"].get<double>(), where + " reward");
    expect_terms(r.rewards, line["info"]["rewards"], where);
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
                         ::testing::Values("scn_merge-v0_seed0.jsonl", "scn_merge-v0_seed5.jsonl"));

// reset(seed) draws highway-env's scene through merge_scene alone.
TEST(MergeSceneTest, DrawsTheRecordedScene) {
  const std::vector<json> lines = read_recording("scn_merge-v0_seed0.jsonl");
  const MergeRoad road = merge_road();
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
  EXPECT_THROW(apply_config_json(&config, R"({"neighbour_vehicles_connected_lanes": true})", "c"), InputError);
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

}  // namespace
}  // namespace sarad::sim
