// parking-v0, parking-ActionRepeat-v0 and parking-parked-v0 (docs/spec/parking.md):
// highway-env 1.12.1's recordings (tests/data/highway-env/scn_parking*_seed0.jsonl)
// replayed from the seed and their ContinuousAction values bit for bit to
// their end (the scene, the KinematicsGoal observation, reward, flags and
// is_success), compute_reward, collisions with the walls and parked vehicles,
// and the config's errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "base/binary_io.h"
#include "base/error.h"
#include "sim/collision.h"
#include "sim/config.h"
#include "sim/highway_env.h"
#include "sim/parking.h"
#include "sim/recording.h"
#include "sim/state_io.h"

namespace sarad::sim {
namespace {

using namespace recording;

// The vehicles (ego, parked), then the road objects (goal, walls) of a line, exactly.
void expect_parking_vehicles(const json& line, const EnvState& state, const std::string& where) {
  const RoadNetwork& road = *state.road;
  const json& rows = line["veh"];    // id, kind, x, y, vx, vy, heading, speed, lane, ..., crashed (11)
  const json& objects = line["obj"];  // id, kind, x, y, heading, crashed, hit
  ASSERT_EQ(state.vehicles.size(), rows.size() + objects.size()) << where;
  for (size_t k = 0; k < rows.size(); ++k) {
    const std::string at = where + " vehicle " + std::to_string(k);
    const Vehicle& v = state.vehicles[k];
    const json& row = rows[k];
    EXPECT_EQ(v.is_ego, k == 0) << at;
    EXPECT_FALSE(v.controlled) << at;  // a plain Vehicle: the ContinuousAction ego, or parked
    EXPECT_EQ(v.x, row[2].get<double>()) << at;
    EXPECT_EQ(v.y, row[3].get<double>()) << at;
    EXPECT_EQ(v.vx(), row[4].get<double>()) << at;
    EXPECT_EQ(v.vy(), row[5].get<double>()) << at;
    EXPECT_EQ(v.heading, row[6].get<double>()) << at;
    EXPECT_EQ(v.speed, row[7].get<double>()) << at;
    EXPECT_EQ(v.lane, lane_of(road, row[8])) << at;
    EXPECT_EQ(v.crashed, row[11].get<bool>()) << at;
  }
  for (size_t k = 0; k < objects.size(); ++k) {
    const std::string at = where + " object " + std::to_string(k);
    const Vehicle& o = state.vehicles[rows.size() + k];
    EXPECT_TRUE(o.is_obstacle) << at;
    EXPECT_EQ(o.is_landmark, objects[k][1] == "Landmark") << at;
    EXPECT_EQ(o.x, objects[k][2].get<double>()) << at;
    EXPECT_EQ(o.y, objects[k][3].get<double>()) << at;
    EXPECT_EQ(o.heading, objects[k][4].get<double>()) << at;
    if (!o.is_landmark) {  // a landmark's is never set
      EXPECT_EQ(o.crashed, objects[k][5].get<bool>()) << at;
    }
  }
}

// The dict observation, row by row (observation, achieved_goal, desired_goal), as float32.
void expect_goal_observation(const json& line, const Observation& obs, const std::string& where) {
  const char* keys[] = {"observation", "achieved_goal", "desired_goal"};
  const size_t columns = line["obs"]["observation"].size();
  ASSERT_EQ(obs.size(), 3 * columns) << where;
  for (size_t row = 0; row < 3; ++row) {
    for (size_t col = 0; col < columns; ++col) {
      EXPECT_EQ(obs[row * columns + col], line["obs"][keys[row]][col].get<float>())
          << where << " " << keys[row] << "[" << col << "]";
    }
  }
}

HighwayEnv env_of(const json& header) {
  EnvConfig config = make_preset(header["env"].get<std::string>());
  return HighwayEnv(config);
}

class ParkingRecordingTest : public ::testing::TestWithParam<const char*> {};

TEST_P(ParkingRecordingTest, ReplaysTheEpisodeFromTheSeed) {
  const std::vector<json> lines = read_recording(GetParam());
  HighwayEnv env = env_of(lines[0]);
  env.reset(lines[0]["seed"].get<uint64_t>());
  expect_parking_vehicles(lines[1], env.state(), "reset");
  expect_goal_observation(lines[1], env.observation(), "reset");
  const StepOutcome outcome = env.rules().outcome(env.state(), env.config(), env.reward_terms());
  ASSERT_TRUE(outcome.is_success);
  EXPECT_EQ(*outcome.is_success, lines[1]["info"]["is_success"].get<bool>());
  EXPECT_TRUE(env.reward_term_names().empty()) << "ParkingEnv's info has no rewards";
  ASSERT_GT(lines.size(), 2u);
  for (size_t k = 2; k < lines.size(); ++k) {
    const json& line = lines[k];
    const std::string where = "t=" + std::to_string(line["t"].get<int>());
    const StepResult& r = step_recorded(&env, line["action"]);
    expect_parking_vehicles(line, env.state(), where);
    expect_goal_observation(line, *r.observation, where);
    EXPECT_EQ(r.reward, line["reward"].get<double>()) << where;
    EXPECT_EQ(r.terminated, line["terminated"].get<bool>()) << where;
    EXPECT_EQ(r.truncated, line["truncated"].get<bool>()) << where;
    EXPECT_EQ(r.speed, line["info"]["speed"].get<double>()) << where;
    EXPECT_EQ(r.crashed, line["info"]["crashed"].get<bool>()) << where;
    ASSERT_TRUE(r.is_success) << where;
    EXPECT_EQ(*r.is_success, line["info"]["is_success"].get<bool>()) << where;
    EXPECT_EQ(env.available_actions().count, 0) << where << ": ContinuousAction has none";
  }
  EXPECT_TRUE(env.last_step().terminated || env.last_step().truncated) << "a recording ends with its episode";
}

INSTANTIATE_TEST_SUITE_P(Recordings, ParkingRecordingTest,
                         ::testing::Values("scn_parking-v0_seed0.jsonl", "scn_parking-ActionRepeat-v0_seed0.jsonl",
                                           "scn_parking-parked-v0_seed0.jsonl"));

TEST(ParkingTest, TheLotHas28SpotsInGraphOrder) {
  const RoadNetwork road = parking_road();
  ASSERT_EQ(road.lane_count(), 28);
  for (int k = 0; k < 14; ++k) {
    const Lane& up = road.lane(road.lane_id("a", "b", k));
    const Lane& down = road.lane(road.lane_id("b", "c", k));
    EXPECT_EQ(road.lane_id("a", "b", k), k);
    EXPECT_EQ(road.lane_id("b", "c", k), 14 + k);
    EXPECT_EQ(up.position(0, 0).x, 4.0 * k - 26);
    EXPECT_EQ(up.position(0, 0).y, 10);
    EXPECT_EQ(down.position(8, 0).y, -18);
    EXPECT_EQ(up.length(), 8);
  }
}

TEST(ParkingTest, ComputeRewardIsTheWeightedRootDistance) {
  const std::vector<double> weights = {1, 0.3, 0, 0, 0.02, 0.02};
  const ParkingGoal achieved = {0, 0, 0.4, -0.2, 1, 0};
  const ParkingGoal desired = {0.26, 0.14, 0, 0, 0, 1};
  // |dx| + 0.3 |dy| + 0.02 (|dcos| + |dsin|); velocities unweighted
  EXPECT_DOUBLE_EQ(parking_goal_reward(achieved, desired, weights), -std::sqrt(0.26 + 0.3 * 0.14 + 0.02 + 0.02));
  EXPECT_EQ(parking_goal_reward(desired, desired, weights), -0.0);
}

TEST(ParkingTest, ParkedVehiclesFillDrawnFreeSpotsUntilNoneIsLeft) {
  EnvConfig config = make_preset("parking-parked-v0");
  apply_config_json(&config, R"({"vehicles_count": 40})", "test");
  HighwayEnv env(config);
  env.reset(3);
  // 28 spots: the ego's and the goal's are taken, 26 parked vehicles, then the goal and 4 walls
  ASSERT_EQ(env.state().vehicles.size(), 1u + 26 + 1 + 4);
  std::vector<int> spots;
  for (size_t k = 0; k < env.state().vehicles.size(); ++k) {
    const Vehicle& v = env.state().vehicles[k];
    if (!v.is_obstacle || v.is_landmark) spots.push_back(v.lane);  // the ego, parked vehicles, the goal
  }
  std::sort(spots.begin(), spots.end());
  EXPECT_EQ(std::unique(spots.begin(), spots.end()), spots.end()) << "one vehicle or goal per spot";
}

TEST(ParkingTest, WallsAreOptional) {
  EnvConfig config = make_preset("parking-v0");
  apply_config_json(&config, R"({"add_walls": false})", "test");
  HighwayEnv env(config);
  env.reset(0);
  ASSERT_EQ(env.state().vehicles.size(), 2u);  // the ego and its goal
  EXPECT_TRUE(env.state().vehicles[1].is_landmark);
}

TEST(ParkingTest, TheConfigNamesWhatParkingDoesNotRead) {
  auto error_of = [](const std::string& json_text) {
    EnvConfig config = make_preset("parking-v0");
    try {
      apply_config_json(&config, json_text, "cfg");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error_of(R"({"lanes_count": 3})").find("lanes_count: not read by parking-v0"), std::string::npos);
  EXPECT_NE(error_of(R"({"high_speed_reward": 1})").find("high_speed_reward"), std::string::npos);
  EXPECT_NE(error_of(R"({"controlled_vehicles": 2})").find("controlled_vehicles"), std::string::npos);
  EXPECT_NE(error_of(R"({"reward_weights": [1, 2]})").find("reward_weights"), std::string::npos);
  EXPECT_NE(error_of(R"({"observation": {"type": "Kinematics"}})").find("KinematicsGoal"), std::string::npos);
  EXPECT_NE(error_of(R"({"observation": {"type": "KinematicsGoal", "features": ["x", "y"], "scales": [1]}})")
                .find("one scale per feature"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"observation": {"type": "KinematicsGoal", "features": ["heading"], "scales": [1]}})")
                .find("'heading' is not a feature of the goal"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"observation": {"type": "KinematicsGoal", "features": ["x"], "scales": [1], "clip": true}})")
                .find("observation.clip: unknown key"),
            std::string::npos);
  EXPECT_EQ(error_of(R"({"success_goal_reward": 0.2, "add_walls": false, "steering_range": 0.5})"), "");
  EnvConfig highway = make_preset("highway-v0");
  EXPECT_THROW(apply_config_json(&highway, R"({"observation": {"type": "KinematicsGoal", "scales": [1, 1, 1, 1, 1]}})",
                                 "cfg"),
               InputError);
}

TEST(ParkingTest, AConfiguredGoalObservationScalesEachFeature) {
  EnvConfig config = make_preset("parking-v0");
  apply_config_json(&config, R"({"observation": {"type": "KinematicsGoal", "features": ["presence", "x", "y"], "scales": [2, 10, 10]}})",
                    "test");
  HighwayEnv env(config);
  env.reset(0);
  const Vehicle& goal = parking_goal(env.state().vehicles);
  const Observation& obs = env.observation();
  ASSERT_EQ(obs.size(), 9u);
  EXPECT_EQ(obs[0], 0.5f);  // presence / 2
  EXPECT_EQ(obs[3], 0.5f);
  EXPECT_EQ(obs[7], static_cast<float>(goal.x / 10));
  EXPECT_EQ(obs[8], static_cast<float>(goal.y / 10));
}

// The state carries each vehicle's is_landmark, length and width from v10 (the
// goal a landmark, the walls 70 x 1 and 42 x 1 m): a restored lot steps as the
// original. A v9 stream (lane-keeping's fields, no sizes) still reads: its
// vehicles 5 x 2 m, its road objects 2 x 2 m.
TEST(ParkingTest, StateCarriesSizesFromVersion10AndV9StatesStillRead) {
  HighwayEnv env(make_preset("parking-v0"));
  env.reset(2);
  ContinuousValues action;
  action.values = {0.4, -0.3};
  action.size = 2;
  env.step(action);
  std::ostringstream out;
  write_state(out, env.state());
  const std::string latest = out.str();
  uint32_t version = 0;
  std::memcpy(&version, latest.data(), sizeof version);
  EXPECT_EQ(version, 11u);
  std::istringstream in(latest);
  const EnvState back = read_state(in);
  check_state(back, env.config(), env.road());
  ASSERT_EQ(back.vehicles.size(), env.state().vehicles.size());
  for (size_t k = 0; k < back.vehicles.size(); ++k) {
    const Vehicle& v = env.state().vehicles[k];
    EXPECT_EQ(back.vehicles[k].is_landmark, v.is_landmark) << k;
    EXPECT_EQ(back.vehicles[k].length, v.length) << k;
    EXPECT_EQ(back.vehicles[k].width, v.width) << k;
  }
  EXPECT_EQ(back.vehicles.back().length, 42.0f) << "a wall";
  HighwayEnv restored(make_preset("parking-v0"));
  restored.restore(back);
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(restored.step(action).reward, env.step(action).reward) << "step " << k;
    EXPECT_EQ(restored.float64_observation(), env.float64_observation()) << "step " << k;
  }

  // the same stream as v9 wrote it: each vehicle's 17 bytes of sizes cut
  // (after its 124 bytes of v7's fields; routes empty, IDM drivers here), and
  // v11's frame stack at the end (empty: its 8-byte length)
  std::string v9 = latest.substr(0, 12);
  const uint32_t nine = 9;
  std::memcpy(v9.data(), &nine, sizeof nine);
  size_t at = 12;
  for (const Vehicle& v : env.state().vehicles) {
    ASSERT_TRUE(v.route.empty() && v.driver == DriverClass::kIdm);
    v9 += latest.substr(at, 124);
    at += 124 + 17;
    v9 += latest.substr(at, 4 + 1);  // the route's length (0), the driver class
    at += 4 + 1;
  }
  v9 += latest.substr(at, latest.size() - at - 8);
  std::istringstream old(v9);
  const EnvState read = read_state(old);
  EXPECT_EQ(old.peek(), std::char_traits<char>::eof()) << "every byte of v9's layout read";
  ASSERT_EQ(read.vehicles.size(), back.vehicles.size());
  for (size_t k = 0; k < read.vehicles.size(); ++k) {
    const Vehicle& v = read.vehicles[k];
    EXPECT_EQ(v.x, back.vehicles[k].x) << k;
    EXPECT_FALSE(v.is_landmark) << k;
    EXPECT_EQ(v.length, v.is_obstacle ? kObstacleSize : 5.0f) << k;
    EXPECT_EQ(v.width, v.is_obstacle ? kObstacleSize : 2.0f) << k;
  }
  EXPECT_EQ(read.time, back.time);
  EXPECT_EQ(read.steps, back.steps);
  EXPECT_EQ(read.reference_lane, back.reference_lane);
}

// The goal is the lot's one landmark: a state without it, or a landmark on
// another road, is refused before anything reads it.
TEST(ParkingTest, AStateWithoutItsOneGoalLandmarkIsRefused) {
  HighwayEnv env(make_preset("parking-v0"));
  env.reset(4);
  EnvState state = env.state();
  check_state(state, env.config(), env.road());
  for (Vehicle& v : state.vehicles) v.is_landmark = false;
  try {
    check_state(state, env.config(), env.road());
    FAIL() << "a lot without its goal was accepted";
  } catch (const CorruptData& e) {
    EXPECT_STREQ(e.what(), "env state: parking-v0 has one goal landmark, the state 0");
  }
  HighwayEnv highway(make_preset("highway-v0"));
  highway.reset(4);
  EnvState with_goal = highway.state();
  Vehicle goal = make_obstacle(highway.road(), with_goal.ego().position());
  goal.is_landmark = true;
  with_goal.vehicles.push_back(goal);
  try {
    check_state(with_goal, highway.config(), highway.road());
    FAIL() << "a landmark on the highway was accepted";
  } catch (const CorruptData& e) {
    EXPECT_STREQ(e.what(), "env state: highway-v0 has no goal landmark, the state 1");
  }
}

}  // namespace
}  // namespace sarad::sim
