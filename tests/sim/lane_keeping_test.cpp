// lane-keeping-v0 (docs/spec/lane-keeping.md) against highway-env 1.12.1's
// recordings (tests/data/highway-env/scn_lane-keeping-v0_*.jsonl): the
// BicycleVehicle ego, the noisy AttributesObservation, the reference lane,
// the reward and the TimeLimit replayed from the seed bit for bit; and the
// env's keys, snapshots and refusals.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "base/error.h"
#include "sim/config.h"
#include "sim/highway_env.h"
#include "sim/recording.h"

namespace sarad::sim {
namespace {

using namespace recording;

// The recorded ego (its vehicle row and BicycleVehicle row), reference lane and observation, exactly.
void expect_recorded(const json& header, const json& line, const HighwayEnv& env, const std::string& where) {
  const EnvState& state = env.state();
  ASSERT_EQ(state.vehicles.size(), 1u) << where;
  const Vehicle& ego = state.ego();
  const json& row = line["veh"][0];
  EXPECT_EQ(field(header, row, "kind"), "BicycleVehicle") << where;
  for (const auto& [name, value] : {std::pair{"x", ego.x}, std::pair{"y", ego.y}, std::pair{"vx", ego.vx()},
                                    std::pair{"vy", ego.vy()}, std::pair{"heading", ego.heading},
                                    std::pair{"speed", ego.speed}}) {
    EXPECT_EQ(value, field(header, row, name).get<double>()) << where << " " << name;
  }
  EXPECT_EQ(ego.lane, lane_of(*state.road, field(header, row, "lane"))) << where;
  EXPECT_FALSE(ego.controlled) << where;
  const json& bicycle = line["bicycle"][0];  // lateral_speed, yaw_rate, steering, acceleration
  EXPECT_EQ(state.bicycle.lateral_speed, bicycle[0].get<double>()) << where << " lateral_speed";
  EXPECT_EQ(state.bicycle.yaw_rate, bicycle[1].get<double>()) << where << " yaw_rate";
  EXPECT_EQ(ego.steering, bicycle[2].get<double>()) << where << " steering";
  EXPECT_EQ(ego.acceleration, bicycle[3].get<double>()) << where << " acceleration";
  EXPECT_EQ(state.reference_lane, lane_of(*state.road, line["reference_lane"])) << where;
  const std::vector<double>& obs = env.float64_observation();
  const std::vector<Attribute>& attributes = env.config().observation.attributes;
  ASSERT_EQ(obs.size(), attributes.size() * kAttributeRows) << where;
  ASSERT_EQ(line["obs"].size(), attributes.size()) << where;
  for (size_t a = 0; a < attributes.size(); ++a) {
    const json& want = line["obs"][attribute_name(attributes[a])];
    for (int i = 0; i < kAttributeRows; ++i)
      EXPECT_EQ(obs[a * kAttributeRows + i], want[i][0].get<double>()) << where << " " << attribute_name(attributes[a]) << "[" << i << "]";
  }
}

EnvConfig recorded_config(const json& header) {
  EnvConfig config = make_preset(header["env"].get<std::string>());
  apply_config_json(&config, header["config"].dump(), "header");
  return config;
}

class LaneKeepingRecordingTest : public ::testing::TestWithParam<const char*> {};

TEST_P(LaneKeepingRecordingTest, ReplaysTheEpisodeFromTheSeedBitForBit) {
  const std::vector<json> lines = read_recording(GetParam());
  const json& header = lines[0];
  HighwayEnv env(recorded_config(header));
  env.reset(header["seed"].get<uint64_t>());
  expect_recorded(header, lines[1], env, "reset");
  // reset's info: AbstractEnv._info without rewards (LaneKeepingEnv has no _rewards)
  EXPECT_FALSE(lines[1]["info"].contains("rewards"));
  EXPECT_TRUE(env.reward_term_names().empty());
  ASSERT_GT(lines.size(), 2u);
  for (size_t k = 2; k < lines.size(); ++k) {
    const json& line = lines[k];
    const std::string where = "t=" + std::to_string(line["t"].get<int>());
    const StepResult& r = step_recorded(&env, line["action"]);
    expect_recorded(header, line, env, where);
    EXPECT_EQ(r.reward, line["reward"].get<double>()) << where;
    EXPECT_EQ(r.terminated, line["terminated"].get<bool>()) << where;
    EXPECT_EQ(r.truncated, line["truncated"].get<bool>()) << where;
    EXPECT_TRUE(line["info"].empty()) << where;  // LaneKeepingEnv.step's info
    EXPECT_FALSE(env.rules().reports_step_info());
    EXPECT_EQ(env.available_actions().count, 0) << where;
  }
  EXPECT_TRUE(env.last_step().truncated) << "the recordings run to the TimeLimit";
}

INSTANTIATE_TEST_SUITE_P(Recordings, LaneKeepingRecordingTest,
                         ::testing::Values("scn_lane-keeping-v0_seed0.jsonl", "scn_lane-keeping-v0_seed1.jsonl",
                                           // both axes, 20 Hz, other noise and steering range
                                           "scn_lane-keeping-v0_accel_seed2.jsonl"));

TEST(LaneKeepingTest, ARestoredSnapshotContinuesExactlyAndDrawsNothing) {
  HighwayEnv env(make_preset("lane-keeping-v0"));
  env.reset(5);
  ContinuousValues action{{0.3, 0}, 1};
  for (int k = 0; k < 30; ++k) env.step(action);
  const EnvState snapshot = env.snapshot();
  const std::vector<double> observation = env.float64_observation();
  std::vector<std::vector<double>> want;
  for (int k = 0; k < 20; ++k) {
    action.values[0] = -0.5 + 0.05 * k;
    env.step(action);
    want.push_back(env.float64_observation());
  }
  HighwayEnv other(make_preset("lane-keeping-v0"));
  other.restore(snapshot);
  EXPECT_EQ(other.float64_observation(), observation) << "restore reproduces the noisy observation";
  EXPECT_TRUE(other.state().rng.state().state == snapshot.rng.state().state) << "and draws nothing";
  for (int k = 0; k < 20; ++k) {
    action.values[0] = -0.5 + 0.05 * k;
    other.step(action);
    EXPECT_EQ(other.float64_observation(), want[k]) << "step " << k;
  }
}

TEST(LaneKeepingTest, TheReferenceLaneBecomesTheSineLaneOnceTheEgoStartsAStepOffTheApproach) {
  HighwayEnv env(make_preset("lane-keeping-v0"));
  env.reset(0);
  const LaneId approach = env.road().lane_id("c", "d", 0), sine = env.road().lane_id("a", "b", 0);
  EXPECT_EQ(env.state().reference_lane, approach);
  bool switched = false;
  for (int k = 0; k < 200 && !switched; ++k) {
    const bool off = !env.road().lane(approach).on_lane(env.state().ego().position());
    env.step(ContinuousValues{{0, 0}, 1});
    EXPECT_EQ(env.state().reference_lane, off ? sine : approach) << "step " << k;
    switched = off;
  }
  EXPECT_TRUE(switched) << "driving straight leaves the 65 m approach lane";
}

void expect_refused(const std::string& config_json, const std::string& names) {
  EnvConfig config = make_preset("lane-keeping-v0");
  try {
    apply_config_json(&config, config_json, "--config");
    FAIL() << config_json << " was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(names), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << "one line: " << e.what();
  }
}

TEST(LaneKeepingTest, KeysItDoesNotReadAndValuesOutOfRangeAreRefused) {
  expect_refused(R"({"collision_reward": -1})", "collision_reward: not read by lane-keeping-v0");
  expect_refused(R"({"duration": 10})", "duration: not read by lane-keeping-v0");
  expect_refused(R"({"state_noise": -0.1})", "state_noise: must be a finite number >= 0");
  expect_refused(R"({"derivative_noise": "x"})", "derivative_noise: expected a number");
  expect_refused(R"({"observation": {"type": "AttributesObservation", "attributes": ["state", "speed"]}})",
                 "observation.attributes: unknown attribute 'speed'");
  expect_refused(R"({"observation": {"type": "AttributesObservation", "attributes": ["state", "state"]}})",
                 "listed twice");
  expect_refused(R"({"observation": {"type": "AttributesObservation"}})", "needs its list of attributes");
  expect_refused(R"({"action": {"type": "ContinuousAction"}})", "dynamical true");
  expect_refused(R"({"action": {"type": "DiscreteMetaAction"}})", "dynamical true");
  EnvConfig highway = make_preset("highway-v0");
  EXPECT_THROW(apply_config_json(&highway, R"({"state_noise": 0.1})", "--config"), InputError);
  EXPECT_THROW(apply_config_json(&highway, R"({"action": {"type": "ContinuousAction", "dynamical": true}})", "--config"),
               InputError);
  EXPECT_THROW(apply_config_json(&highway, R"({"observation": {"type": "AttributesObservation", "attributes": ["state"]}})",
                                 "--config"),
               InputError);
}

TEST(LaneKeepingTest, TheConfigRoundTripsThroughItsJson) {
  EnvConfig config = make_preset("lane-keeping-v0");
  apply_config_json(&config, R"({"state_noise": 0.2, "observation": {"type": "AttributesObservation",
                                 "attributes": ["reference_state", "derivative"]}})", "--config");
  EnvConfig again = make_preset("lane-keeping-v0");
  apply_config_json(&again, config_to_json(config), "json");
  EXPECT_EQ(again, config);
  // only the noisy attributes draw: 4 for derivative
  HighwayEnv env(config);
  env.reset(1);
  NumpyGenerator rng(1);
  for (int k = 0; k < 3 * 4; ++k) rng.random();
  EXPECT_TRUE(env.state().rng.state().state == rng.state().state) << "2 discarded observations and the returned one";
}

}  // namespace
}  // namespace sarad::sim
