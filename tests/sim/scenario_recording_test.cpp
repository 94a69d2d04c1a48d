// two-way-v0, u-turn-v0, roundabout-v0, u-turn-v1 and roundabout-v1 (the
// connected-lane neighbour search), exit-v0 and exit-v1, merge-generic-v0, roundabout-generic-v0
// and their -v1, intersection-v0, intersection-v1, intersection-v2 and intersection-multi-agent-v0/-v1/-v2, and highway-v0, roundabout-v0, merge-v0 and u-turn-v0 with
// LinearVehicle, AggressiveVehicle or DefensiveVehicle traffic, against
// highway-env 1.12.1's own recordings
// (tests/data/highway-env/scn_<id>_seed*.jsonl; docs/spec/two-way.md,
// docs/spec/u-turn.md, docs/spec/roundabout.md, docs/spec/merge.md, docs/spec/intersection.md),
// replayed from the seed bit for bit; highway-v0, exit-v0 and merge-v0
// under ContinuousAction and DiscreteAction; and the six racetrack ids.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sim/config.h"
#include "sim/highway_env.h"
#include "sim/recording.h"

namespace sarad::sim {
namespace {

using namespace recording;

class ScenarioRecordingTest : public ::testing::TestWithParam<const char*> {};

// The recorded episode from its seed and actions: every vehicle, the
// observation, reward, terms, end flags and available actions.
TEST_P(ScenarioRecordingTest, ReplaysTheEpisodeFromTheSeed) {
  const std::vector<json> lines = read_recording(GetParam());
  const json& header = lines[0];
  EnvConfig config = make_preset(header["env"].get<std::string>());
  apply_config_json(&config, header["config"].dump(), "header");
  HighwayEnv env(config);
  env.reset(header["seed"].get<uint64_t>());
  expect_vehicles(header, lines[1], env.state(), "reset");
  expect_observation(lines[1], env.observation(), "reset");
  // reset's info holds the terms for a sampled action (the lane change term's; MultiAgentAction: the first agent's)
  const json& sampled = env.config().multi_agent_action ? lines[1]["info"]["action"][0] : lines[1]["info"]["action"];
  expect_terms(env.reward_term_names(),
               sampled.is_array() ? env.reward_terms(continuous_values(sampled)) : env.reward_terms(sampled.get<int>()),
               lines[1]["info"]["rewards"], "reset");
  ASSERT_GT(lines.size(), 2u);
  for (size_t k = 2; k < lines.size(); ++k) {
    const json& line = lines[k];
    const std::string where = "t=" + std::to_string(line["t"].get<int>());
    const StepResult& r = step_recorded(&env, line["action"]);
    expect_vehicles(header, line, env.state(), where);
    expect_observation(line, *r.observation, where);
    expect_terms(env.reward_term_names(), r.rewards, line["info"]["rewards"], where);
    if (line["info"].contains("agents_rewards")) {
      ASSERT_EQ(r.agents_rewards.size(), line["info"]["agents_rewards"].size()) << where;
      for (size_t k = 0; k < r.agents_rewards.size(); ++k)
        expect_close(r.agents_rewards[k], line["info"]["agents_rewards"][k].get<double>(), where + " agents_rewards");
      EXPECT_EQ(r.agents_terminated, line["info"]["agents_terminated"].get<std::vector<bool>>()) << where;
    } else {
      EXPECT_TRUE(r.agents_rewards.empty() && r.agents_terminated.empty()) << where;
    }
    // the MultiAgentWrapper's reward and terminated are those tuples
    EXPECT_EQ(env.config().agents_wrapper, line["reward"].is_array()) << where;
    if (env.config().agents_wrapper) {
      EXPECT_EQ(line["reward"], line["info"]["agents_rewards"]) << where;
      EXPECT_EQ(line["terminated"], line["info"]["agents_terminated"]) << where;
    } else {
      expect_close(r.reward, line["reward"].get<double>(), where + " reward");
      EXPECT_EQ(r.terminated, line["terminated"].get<bool>()) << where;
    }
    EXPECT_EQ(r.truncated, line["truncated"].get<bool>()) << where;
    EXPECT_EQ(r.speed, line["info"]["speed"].get<double>()) << where;
    EXPECT_EQ(r.crashed, line["info"]["crashed"].get<bool>()) << where;
    if (line["info"].contains("is_success")) {
      ASSERT_TRUE(r.is_success) << where;
      EXPECT_EQ(*r.is_success, line["info"]["is_success"].get<bool>()) << where;
    } else {
      EXPECT_FALSE(r.is_success) << where;
    }
    if (line["available_actions"].is_string()) {  // NotImplementedError() of the continuous action types
      EXPECT_TRUE(env.available_actions().count == 0) << where;
    } else {
      EXPECT_EQ(available_actions_json(env), line["available_actions"]) << where;
    }
  }
  EXPECT_TRUE(env.last_step().terminated || env.last_step().truncated) << "a recording ends with its episode";
}

INSTANTIATE_TEST_SUITE_P(Recordings, ScenarioRecordingTest,
                         ::testing::Values("scn_two-way-v0_seed0.jsonl", "scn_two-way-v0_seed1.jsonl",
                                           "scn_u-turn-v0_seed0.jsonl", "scn_roundabout-v0_seed0.jsonl",
                                           "scn_u-turn-v1_seed0.jsonl", "scn_roundabout-v1_seed0.jsonl",
                                           "scn_exit-v0_seed0.jsonl", "scn_exit-v1_seed0.jsonl",
                                           "scn_merge-generic-v0_seed0.jsonl",
                                           "scn_roundabout-generic-v0_seed0.jsonl",
                                           "scn_merge-generic-v1_seed0.jsonl",
                                           "scn_roundabout-generic-v1_seed0.jsonl",
                                           "scn_intersection-v0_seed0.jsonl", "scn_intersection-v2_seed0.jsonl",
                                           // a BicycleVehicle ego under ContinuousAction, mostly off its lane
                                           "scn_intersection-v1_seed0.jsonl",
                                           // two egos: MultiAgentObservation, MultiAgentAction, the wrapper's tuples
                                           "scn_intersection-multi-agent-v0_seed0.jsonl",
                                           "scn_intersection-multi-agent-v1_seed0.jsonl",
                                           "scn_intersection-multi-agent-v2_seed0.jsonl",
                                           // ContinuousAction and DiscreteAction (docs/spec/continuous-actions.md)
                                           "scn_highway-v0_ContinuousAction_seed0.jsonl",
                                           "scn_exit-v0_ContinuousAction_seed1.jsonl",
                                           "scn_merge-v0_DiscreteAction_seed0.jsonl",
                                           // other_vehicles_type: each class, randomised or not
                                           "scn_highway-v0_linear_seed0.jsonl", "scn_highway-v0_linear_seed1.jsonl",
                                           "scn_roundabout-v0_aggressive_seed0.jsonl",
                                           "scn_merge-v0_defensive_seed1.jsonl", "scn_u-turn-v0_linear_seed0.jsonl",
                                           // the racetracks (docs/spec/racetrack.md): ContinuousAction steering
                                           "scn_racetrack-v0_seed0.jsonl", "scn_racetrack-v1_seed0.jsonl",
                                           "scn_racetrack-large-v0_seed0.jsonl", "scn_racetrack-large-v1_seed0.jsonl",
                                           "scn_racetrack-oval-v0_seed0.jsonl", "scn_racetrack-oval-v1_seed0.jsonl",
                                           "scn_racetrack-v0_traffic_seed1.jsonl",
                                           "scn_racetrack-oval-v0_obstacles_seed2.jsonl"));

}  // namespace
}  // namespace sarad::sim
