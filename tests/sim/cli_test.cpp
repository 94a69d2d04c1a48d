// `sarad sim` and `sarad bench sim` through the binary: bad input gets a
// one-line error naming what is wrong, exit status 2, and nothing written.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <utility>

#include "test_util.h"

namespace sarad {
namespace {

using testing::expect_input_error;
using testing::run_sarad;


TEST(SimCliTest, UnknownPresetIsNamed) {
  expect_input_error({"sim", "--env", "highway-v9", "--actions", "IDLE"}, "'highway-v9' (did you mean 'highway-v0'?)");
}

TEST(SimCliTest, MergeRunsAndRefusesHighwayKeys) {
  expect_input_error({"sim", "--env", "merge-v0", "--config", R"({"lanes_count": 3})", "--actions", "IDLE"},
                     "--config: lanes_count: not read by merge-v0");
  const auto run = testing::run_sarad({"bench", "sim", "--env", "merge-v0", "--steps", "50"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find(R"("env":"merge-v0")"), std::string::npos) << run.out;
  const auto trajectory = testing::run_sarad({"sim", "--env", "merge-v0", "--seed", "0", "--actions", "IDLE"});
  ASSERT_EQ(trajectory.exit_code, 0) << trajectory.err;
  EXPECT_NE(trajectory.out.find(R"("merging_speed_reward":0.0)"), std::string::npos) << trajectory.out;
}

TEST(SimCliTest, TwoWayAndUTurnRunAndRefuseHighwayKeys) {
  for (const std::string env : {"two-way-v0", "u-turn-v0"}) {
    expect_input_error({"sim", "--env", env, "--config", R"({"lanes_count": 3})", "--actions", "IDLE"},
                       "--config: lanes_count: not read by " + env);
    const auto run = testing::run_sarad({"bench", "sim", "--env", env, "--steps", "50"});
    ASSERT_EQ(run.exit_code, 0) << run.err;
    EXPECT_NE(run.out.find(R"("env":")" + env + "\""), std::string::npos) << run.out;
    const auto trajectory = testing::run_sarad({"sim", "--env", env, "--seed", "0", "--actions", "IDLE"});
    ASSERT_EQ(trajectory.exit_code, 0) << trajectory.err;
    EXPECT_NE(trajectory.out.find(R"("left_lane_reward":)"), std::string::npos) << trajectory.out;
  }
}

TEST(SimCliTest, ExitAndTheV1IdsRunAndRefuseKeysTheyDoNotRead) {
  for (const std::string env : {"exit-v0", "exit-v1"}) {
    expect_input_error({"sim", "--env", env, "--config", R"({"npc_collisions": false})", "--actions", "IDLE"},
                       "--config: npc_collisions: not read by " + env);
    expect_input_error({"sim", "--env", env, "--config", R"({"lanes_count": 1})", "--actions", "IDLE"},
                       "lanes_count 1");
  }
  for (const std::string env : {"exit-v0", "exit-v1", "merge-v1", "u-turn-v1", "roundabout-v1"}) {
    const auto run = testing::run_sarad({"bench", "sim", "--env", env, "--steps", "50"});
    ASSERT_EQ(run.exit_code, 0) << run.err;
    EXPECT_NE(run.out.find(R"("env":")" + env + "\""), std::string::npos) << run.out;
    const auto trajectory = testing::run_sarad({"sim", "--env", env, "--seed", "0", "--actions", "IDLE"});
    ASSERT_EQ(trajectory.exit_code, 0) << trajectory.err;
  }
  const auto trajectory = testing::run_sarad({"sim", "--env", "exit-v0", "--seed", "0", "--actions", "IDLE"});
  EXPECT_NE(trajectory.out.find(R"("goal_reward":0.0)"), std::string::npos) << trajectory.out;
}

TEST(SimCliTest, IntersectionRunsWithItsThreeActionsAndRefusesKeysItDoesNotRead) {
  for (const std::string env : {"intersection-v0", "intersection-v2"}) {
    expect_input_error({"sim", "--env", env, "--config", R"({"lanes_count": 3})", "--actions", "IDLE"},
                       "--config: lanes_count: not read by " + env);
    expect_input_error({"sim", "--env", env, "--actions", "IDLE,LANE_LEFT"},
                       "--actions: 'LANE_LEFT' is not an action of this env (SLOWER, IDLE, FASTER, or 0..2)");
    const auto run = testing::run_sarad({"bench", "sim", "--env", env, "--steps", "50"});
    ASSERT_EQ(run.exit_code, 0) << run.err;
    EXPECT_NE(run.out.find(R"("env":")" + env + "\""), std::string::npos) << run.out;
    const auto trajectory = testing::run_sarad({"sim", "--env", env, "--seed", "0", "--actions", "FASTER,IDLE,SLOWER,2"});
    ASSERT_EQ(trajectory.exit_code, 0) << trajectory.err;
    EXPECT_NE(trajectory.out.find(R"("action_names":["SLOWER","IDLE","FASTER"])"), std::string::npos) << trajectory.out;
    EXPECT_NE(trajectory.out.find(R"("arrived_reward":)"), std::string::npos) << trajectory.out;
  }
}

TEST(SimCliTest, ContinuousIntersectionTakesAccelerationAndSteering) {
  const auto trajectory = testing::run_sarad({"sim", "--env", "intersection-v1", "--seed", "0", "--actions", "0.5:-0.1,1:0.2"});
  ASSERT_EQ(trajectory.exit_code, 0) << trajectory.err;
  EXPECT_NE(trajectory.out.find(R"("action":[1.0,0.2])"), std::string::npos) << trajectory.out;
  EXPECT_NE(trajectory.out.find(R"("dynamical":true)"), std::string::npos) << trajectory.out;
  expect_input_error({"sim", "--env", "intersection-v1", "--actions", "0.5:nan"}, "--actions: step 1 '0.5:nan': action[1] is NaN");
  expect_input_error({"sim", "--env", "intersection-v1", "--actions", "1.5:0"}, "action[0] 1.5 is outside [-1, 1]");
  expect_input_error({"sim", "--env", "intersection-v1", "--actions", "IDLE"}, "'IDLE' is not a number");
  expect_input_error({"sim", "--env", "intersection-v1", "--config", R"({"controlled_vehicles": 2})", "--actions", "0:0"},
                     "sarad runs one continuous ego on the intersection, got controlled_vehicles 2");
  const auto episodes = testing::run_sarad({"sim", "--env", "intersection-v1", "--episodes", "2"});
  ASSERT_EQ(episodes.exit_code, 0) << episodes.err;
  const auto bench = testing::run_sarad({"bench", "sim", "--env", "intersection-v1", "--steps", "50"});
  ASSERT_EQ(bench.exit_code, 0) << bench.err;
  EXPECT_NE(bench.out.find(R"("env":"intersection-v1")"), std::string::npos) << bench.out;
}

TEST(SimCliTest, MultiAgentIntersectionTakesOneActionPerAgentJoinedBySlashes) {
  for (const std::string env : {"intersection-multi-agent-v0", "intersection-multi-agent-v1", "intersection-multi-agent-v2"}) {
    const auto trajectory = testing::run_sarad({"sim", "--env", env, "--seed", "0", "--actions", "FASTER/IDLE,0/2"});
    ASSERT_EQ(trajectory.exit_code, 0) << trajectory.err;
    EXPECT_NE(trajectory.out.find(R"("action":[2,1])"), std::string::npos) << trajectory.out;
    EXPECT_NE(trajectory.out.find(R"("available":[[)"), std::string::npos) << trajectory.out;  // per agent
    EXPECT_NE(trajectory.out.find(R"("obs":[[[)"), std::string::npos) << trajectory.out;        // per agent
    // the MultiAgentWrapper's reward per agent (-v1, -v2); -v0's the mean
    const bool wrapped = env != "intersection-multi-agent-v0";
    EXPECT_EQ(trajectory.out.find(R"("reward":[)") != std::string::npos, wrapped) << trajectory.out;
    expect_input_error({"sim", "--env", env, "--actions", "IDLE/IDLE,FASTER"},
                       "--actions: step 2 'FASTER': 2 agents take one action each, joined by '/' (e.g. IDLE/FASTER), got 1");
    expect_input_error({"sim", "--env", env, "--actions", "IDLE/LANE_LEFT"}, "'LANE_LEFT' is not an action of this env");
    expect_input_error({"sim", "--env", env, "--episodes", "1", "--policy", "idle"},
                       "--policy idle: a MultiAgentAction env runs under random (uniform ids per agent)");
    const auto episodes = testing::run_sarad({"sim", "--env", env, "--episodes", "2"});
    ASSERT_EQ(episodes.exit_code, 0) << episodes.err;
    const auto bench = testing::run_sarad({"bench", "sim", "--env", env, "--steps", "50"});
    ASSERT_EQ(bench.exit_code, 0) << bench.err;
    const auto vector = testing::run_sarad({"bench", "sim", "--env", env, "--steps", "50", "--envs", "2"});
    ASSERT_EQ(vector.exit_code, 0) << vector.err;
  }
  const auto three = testing::run_sarad({"sim", "--env", "intersection-multi-agent-v0", "--config",
                                         R"({"controlled_vehicles": 3})", "--seed", "1", "--actions", "1/1/1"});
  ASSERT_EQ(three.exit_code, 0) << three.err;
  expect_input_error({"sim", "--env", "intersection-v0", "--config", R"({"controlled_vehicles": 17})", "--actions", "IDLE"},
                     "--config: controlled_vehicles: must be in [1, 16], got 17");
  expect_input_error({"sim", "--config", R"({"action": {"type": "MultiAgentAction", "action_config": {"type": "DiscreteMetaAction"}}})",
                      "--actions", "IDLE"},
                     "--config: action.type: \"MultiAgentAction\": sarad runs several agents on intersection only, not on highway-v0's road");
}

TEST(SimCliTest, ContinuousAndDiscreteActionsRunAndBadOnesAreNamed) {
  const std::string continuous = R"({"vehicles_count": 5, "action": {"type": "ContinuousAction"}})";
  const auto trajectory =
      testing::run_sarad({"sim", "--config", continuous, "--seed", "0", "--actions", "0.5:-0.1,1:0"});
  ASSERT_EQ(trajectory.exit_code, 0) << trajectory.err;
  EXPECT_NE(trajectory.out.find(R"("action":[0.5,-0.1])"), std::string::npos) << trajectory.out;
  expect_input_error({"sim", "--config", continuous, "--actions", "0.5:-0.1,1:2"},
                     "--actions: step 2 '1:2': action[1] 2 is outside [-1, 1]");
  expect_input_error({"sim", "--config", continuous, "--actions", "0.5"}, "has 2 values, got 1");
  expect_input_error({"sim", "--config", continuous, "--actions", "0.5:x"}, "'x' is not a number");
  expect_input_error({"sim", "--config", R"({"action": {"type": "ContinuousAction", "steer": 1}})", "--actions", "0:0"},
                     "--config: action.steer: unknown key");
  expect_input_error({"sim", "--config", R"({"action": {"type": "DiscreteAction"}})", "--actions", "9"},
                     "'9' is not a DiscreteAction id 0..8");
  for (const std::string& config : {continuous, std::string(R"({"action": {"type": "DiscreteAction"}})")}) {
    const auto bench = testing::run_sarad({"bench", "sim", "--config", config, "--steps", "50"});
    ASSERT_EQ(bench.exit_code, 0) << bench.err;
    const auto episodes = testing::run_sarad({"sim", "--config", config, "--episodes", "2"});
    ASSERT_EQ(episodes.exit_code, 0) << episodes.err;
  }
}

TEST(SimCliTest, UnknownConfigKeySuggestsTheClosest) {
  expect_input_error({"sim", "--config", R"({"vehicle_count": 9})", "--actions", "IDLE"},
                     "vehicle_count: unknown key (did you mean 'vehicles_count'?)");
  expect_input_error({"sim", "--config", R"({"observation": {"type": "Kinematics", "feature": ["x"]}})",
                      "--actions", "IDLE"},
                     "observation.feature: unknown key");
}

TEST(SimCliTest, WrongTypeAndRangeAreNamed) {
  expect_input_error({"sim", "--config", R"({"lanes_count": "four"})", "--actions", "IDLE"},
                     "lanes_count: expected an integer, got \"four\"");
  expect_input_error({"sim", "--config", R"({"lanes_count": 0})", "--actions", "IDLE"}, "lanes_count: must be in [1, 100]");
  expect_input_error({"sim", "--config", R"({"duration": -4})", "--actions", "IDLE"}, "duration: must be a finite number > 0");
  expect_input_error({"sim", "--config", R"({"normalize_reward": 1})", "--actions", "IDLE"},
                     "normalize_reward: expected true or false");
  expect_input_error({"sim", "--config", R"({"observation": {"type": "Kinematics", "features": ["x", "speed"]}})",
                      "--actions", "IDLE"},
                     "unknown feature 'speed'");
  expect_input_error({"sim", "--config", R"({"lanes_count": 4)", "--actions", "IDLE"}, "--config: not valid JSON");
}

// other_vehicles_type: an unknown class is named with the four known ones (exit status 2).
TEST(SimCliTest, UnknownVehicleClassIsNamedWithTheKnownOnes) {
  expect_input_error({"sim", "--env", "roundabout-v0", "--config",
                      R"({"other_vehicles_type": "highway_env.vehicle.behavior.MDPVehicle"})", "--actions", "IDLE"},
                     "--config: other_vehicles_type: unknown class \"highway_env.vehicle.behavior.MDPVehicle\"; known: "
                     "highway_env.vehicle.behavior.IDMVehicle, highway_env.vehicle.behavior.LinearVehicle, "
                     "highway_env.vehicle.behavior.AggressiveVehicle, highway_env.vehicle.behavior.DefensiveVehicle");
}

TEST(SimCliTest, UnknownActionIsNamed) {
  expect_input_error({"sim", "--actions", "IDLE,JUMP"}, "unknown action 'JUMP'");
  expect_input_error({"sim", "--actions", "1,7"}, "unknown action '7'");
}

TEST(SimCliTest, BadSceneFilesAreNamed) {
  testing::TempDir dir;
  expect_input_error({"sim", "--init", dir.file("missing.json"), "--actions", "IDLE"}, "missing.json: cannot open");
  std::ofstream(dir.file("broken.json")) << "{\"ego\": {\"x\": 10,";
  expect_input_error({"sim", "--init", dir.file("broken.json"), "--actions", "IDLE"}, "broken.json: not valid JSON");
  std::ofstream(dir.file("offroad.json")) << R"({"ego": {"x": 100, "y": 30, "speed": 25}})";
  expect_input_error({"sim", "--init", dir.file("offroad.json"), "--actions", "IDLE"}, "is off the road");
  std::ofstream(dir.file("nospeed.json")) << R"({"ego": {"x": 100, "lane": 1}})";
  expect_input_error({"sim", "--init", dir.file("nospeed.json"), "--actions", "IDLE"}, "ego: missing \"speed\"");
}

// Values no step could produce are refused with the vehicle and the field,
// and the trajectory is not written.
TEST(SimCliTest, SceneFilesWithImpossibleValuesAreRefused) {
  testing::TempDir dir;
  const std::pair<const char*, const char*> cases[] = {
      {R"({"ego": {"x": 100, "lane": 1, "speed": 1e308}})",
       "impossible.json: ego: speed 1e+308 m/s is outside highway-env's vehicle limits [-40, 40]"},
      {R"({"ego": {"x": 100, "lane": 1, "speed": 25}, "others": [{"x": 150, "lane": 2, "speed": 99999}]})",
       "impossible.json: others[0]: speed 99999 m/s is outside highway-env's vehicle limits [-40, 40]"},
      {R"({"ego": {"x": 100, "lane": 1, "speed": 25, "target_speed": -41}})",
       "impossible.json: ego: target_speed -41 m/s is outside"},
      {R"({"ego": {"x": 100, "lane": 1, "speed": 1e999}})", "impossible.json: not valid JSON: "},
      {R"({"ego": {"x": 100, "lane": 7, "speed": 25}})", "impossible.json: ego: lane 7 is not on a 4-lane road"},
      {R"({"ego": {"x": 100, "lane": 1, "speed": 25, "target_lane": 4}})",
       "impossible.json: ego: target_lane 4 is not on a 4-lane road"},
      {R"({"ego": {"x": -50, "lane": 1, "speed": 25}})", "impossible.json: ego: position (-50, 4) m is off the road"},
  };
  for (const auto& [scene, error] : cases) {
    std::ofstream(dir.file("impossible.json")) << scene;
    expect_input_error({"sim", "--init", dir.file("impossible.json"), "--actions", "IDLE", "--out", dir.file("t.jsonl")},
                       error);
    EXPECT_FALSE(std::filesystem::exists(dir.file("t.jsonl"))) << scene;
  }
  std::ofstream(dir.file("overflow.json")) << R"({"vehicles_count": 1e999})";  // once an internal error, exit 1
  expect_input_error({"sim", "--config", dir.file("overflow.json"), "--actions", "IDLE"}, "overflow.json: not valid JSON: ");
}

TEST(SimCliTest, FailedRunLeavesTheOutputFileAlone) {
  testing::TempDir dir;
  std::ofstream(dir.file("out.jsonl")) << "keep me\n";
  const auto r = run_sarad({"sim", "--actions", "IDLE,NOPE", "--out", dir.file("out.jsonl")});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(testing::read_text(dir.file("out.jsonl")), "keep me\n");
}

TEST(SimCliTest, ConfigFromAFile) {
  testing::TempDir dir;
  std::ofstream(dir.file("c.json")) << R"({"vehicles_count": 3, "lanes_count": 2})";
  const auto r = run_sarad({"sim", "--config", dir.file("c.json"), "--seed", "5", "--actions", "IDLE"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto header = nlohmann::json::parse(r.out.substr(0, r.out.find('\n')));
  EXPECT_EQ(header["config"]["vehicles_count"], 3);
  EXPECT_EQ(header["delta"].size(), 4u);
  expect_input_error({"sim", "--config", dir.file("nope.json"), "--actions", "IDLE"}, "nope.json: cannot open");
}

TEST(SimCliTest, EpisodesModePrintsStatistics) {
  const auto r = run_sarad({"sim", "--env", "sarad", "--episodes", "5", "--policy", "idle", "--seed", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto summary = nlohmann::json::parse(r.out);
  EXPECT_EQ(summary["episodes"], 5);
  EXPECT_GT(summary["mean_steps"].get<double>(), 1.0);
  EXPECT_LE(summary["mean_steps"].get<double>(), 40.0);
  EXPECT_GE(summary["collision_rate"].get<double>(), 0.0);
  EXPECT_GT(summary["steps_per_s"].get<double>(), 0.0);
  expect_input_error({"sim", "--policy", "greedy"}, "unknown policy 'greedy'");
}

TEST(BenchCliTest, SimBenchPrintsOneJsonLine) {
  const auto r = run_sarad({"bench", "sim", "--env", "highway-fast-v0", "--steps", "2000", "--envs", "4", "--threads", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto line = nlohmann::json::parse(r.out);
  EXPECT_EQ(line["bench"], "sim");
  EXPECT_EQ(line["env"], "highway-fast-v0");
  EXPECT_EQ(line["steps"], 2000);
  EXPECT_GT(line["steps_per_s"].get<double>(), 0.0);
  expect_input_error({"bench", "sim", "--steps", "0"}, "--steps: must be >= 1");
}

TEST(CliTest, UnknownOptionExitsWithTwo) {
  const auto r = run_sarad({"sim", "--frobnicate"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("frobnicate"), std::string::npos);
}

}  // namespace
}  // namespace sarad
