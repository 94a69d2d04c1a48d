// The action types beyond DiscreteMetaAction (sim/action.h): ContinuousAction's
// mapping and space, DiscreteAction's grid, their configs and errors, and the
// plain Vehicle ego they drive (docs/spec/continuous-actions.md). Step for step
// against highway-env: scenario_recording_test.cpp and tests/python/test_continuous_actions.py.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <sstream>

#include "base/binary_io.h"
#include "base/error.h"
#include "sim/highway_env.h"
#include "sim/state_io.h"
#include "sim/vec_env.h"

namespace sarad::sim {
namespace {

EnvConfig config_with(const std::string& preset, const std::string& json) {
  EnvConfig c = make_preset(preset);
  apply_config_json(&c, json, "test");
  return c;
}

ContinuousValues values(std::initializer_list<double> v) {
  ContinuousValues out;
  for (double x : v) out.values.at(out.size++) = x;
  return out;
}

std::string input_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ContinuousActionTest, MapsEachAxisOntoItsRange) {
  ActionConfig c;
  c.type = ActionType::kContinuous;
  const Command both = continuous_command(c, values({0.5, -1}));
  EXPECT_EQ(both.acceleration, 2.5);
  EXPECT_EQ(both.steering, -M_PI / 4);
  c.longitudinal = false;
  c.steering_range[0] = -0.2, c.steering_range[1] = 0.6;
  const Command steer = continuous_command(c, values({0.5}));
  EXPECT_EQ(steer.acceleration, 0);
  EXPECT_DOUBLE_EQ(steer.steering, 0.4);
}

TEST(ContinuousActionTest, OnlyActionsInTheSpaceAreAccepted) {
  ActionConfig c;
  c.type = ActionType::kContinuous;
  EXPECT_EQ(continuous_action_problem(c, values({1, -1})), "");
  EXPECT_EQ(continuous_action_problem(c, values({NAN, 0})), "action[0] is NaN");
  EXPECT_EQ(continuous_action_problem(c, values({0, 1.25})), "action[1] 1.25 is outside [-1, 1]");
  EXPECT_EQ(continuous_action_problem(c, values({0, INFINITY})), "action[1] inf is outside [-1, 1]");
  EXPECT_EQ(continuous_action_problem(c, values({0})), "a ContinuousAction of this config has 2 values, got 1");
}

TEST(DiscreteActionTest, IsNumpysFloat32GridAccelerationMajor) {
  ActionConfig c;
  c.type = ActionType::kDiscrete;
  c.actions_per_axis = 7;
  EXPECT_EQ(discrete_action_count(c), 49);
  // numpy.linspace(float32 -1, float32 1, 7): -1, -0.6666666, -0.3333333, 0, 0.33333337, 0.66666675, 1
  const float grid[7] = {-1.0f, -0.6666666f, -0.3333333f, 0.0f, 0.33333337f, 0.66666675f, 1.0f};
  for (int k = 0; k < 49; ++k) {
    const ContinuousValues v = discrete_action_values(c, k);
    ASSERT_EQ(v.size, 2);
    EXPECT_EQ(v.values[0], grid[k / 7]) << k;
    EXPECT_EQ(v.values[1], grid[k % 7]) << k;
  }
  c.lateral = false;
  c.actions_per_axis = 1;
  EXPECT_EQ(discrete_action_count(c), 1);
  EXPECT_EQ(discrete_action_values(c, 0).values[0], -1.0);
}

TEST(ActionConfigTest, EachTypeReadsItsOwnKeysAndRoundTrips) {
  const EnvConfig c = config_with("highway-v0", R"({"action": {"type": "ContinuousAction", "acceleration_range": [-2, 3],
      "steering_range": [-0.1, 0.2], "speed_range": [0, 33], "lateral": false, "clip": false}})");
  EXPECT_EQ(c.action.type, ActionType::kContinuous);
  EXPECT_EQ(c.action.speed_range, (std::array<double, 2>{0, 33}));
  EXPECT_EQ(c.action.acceleration_range[1], 3);
  EXPECT_EQ(continuous_size(c.action), 1);
  EnvConfig back = make_preset("highway-v0");
  apply_config_json(&back, config_to_json(c), "round trip");
  EXPECT_EQ(back, c);
  const EnvConfig d = config_with("exit-v0", R"({"action": {"type": "DiscreteAction", "actions_per_axis": 5}})");
  EXPECT_EQ(discrete_action_count(d.action), 25);
  EnvConfig d_back = make_preset("exit-v0");
  apply_config_json(&d_back, config_to_json(d), "round trip");
  EXPECT_EQ(d_back, d);
  EXPECT_EQ(d.target_speeds, (std::vector<double>{20, 25, 30})) << "a new action sub-config: MDPVehicle's speeds";
}

TEST(ActionConfigTest, BadKeysAndCombinationsAreOneLineErrors) {
  auto error = [](const std::string& preset, const std::string& json) {
    return input_error([&] { config_with(preset, json); });
  };
  EXPECT_NE(error("highway-v0", R"({"action": {"type": "ContinuousAction", "target_speeds": [1, 2]}})")
                .find("action.target_speeds: unknown key"), std::string::npos);
  EXPECT_NE(error("highway-v0", R"({"action": {"type": "DiscreteAction", "speed_range": [1, 2]}})")
                .find("action.speed_range: unknown key"), std::string::npos);
  EXPECT_NE(error("highway-v0", R"({"action": {"type": "ContinuousAction", "steering_range": [0, "x"]}})")
                .find("action.steering_range"), std::string::npos);
  EXPECT_NE(error("highway-v0", R"({"action": {"type": "ContinuousAction", "lateral": false, "longitudinal": false}})")
                .find("at least one axis"), std::string::npos);
  EXPECT_NE(error("merge-v0", R"({"action": {"type": "ContinuousAction"}})").find("lane_change_reward"),
            std::string::npos);
  EXPECT_EQ(error("merge-v0", R"({"action": {"type": "ContinuousAction", "lateral": false}})"), "");
  EXPECT_NE(error("two-way-v0", R"({"observation": {"type": "Kinematics"}, "action": {"type": "DiscreteAction"}})")
                .find("speed_index"), std::string::npos);
  EXPECT_NE(error("u-turn-v0", R"({"action": {"type": "ContinuousAction"}})").find("TimeToCollision"),
            std::string::npos);
}

TEST(ContinuousEgoTest, IsAPlainVehicleHoldingItsCommand) {
  HighwayEnv env(config_with("highway-v0", R"({"vehicles_count": 3, "action": {"type": "ContinuousAction"}})"));
  env.reset(5);
  const Vehicle& ego = env.state().vehicles.front();
  EXPECT_FALSE(ego.controlled);
  EXPECT_EQ(ego.target_speed, 0);
  EXPECT_TRUE(env.available_actions().count == 0);
  const double speed = ego.speed;
  env.step(values({-0.4, 0}));
  EXPECT_EQ(env.state().vehicles.front().acceleration, -2);
  EXPECT_NEAR(env.state().vehicles.front().speed, speed - 2, 1e-12);
  EXPECT_EQ(env.state().vehicles.front().heading, 0) << "no steering: straight on";
}

TEST(ContinuousEgoTest, SpeedRangeBoundsTheEgo) {
  HighwayEnv env(config_with("highway-v0",
                             R"({"vehicles_count": 0, "action": {"type": "ContinuousAction", "speed_range": [0, 27]}})"));
  env.reset(1);
  for (int k = 0; k < 4; ++k) env.step(values({1, 0}));
  // clip_actions holds the acceleration at MAX_SPEED - speed once past it: speed stays within a frame's overshoot
  EXPECT_LT(env.state().vehicles.front().speed, 27 + 5.0 / 15 + 1e-9);
}

TEST(ContinuousEgoTest, WrongActionsStepNothing) {
  HighwayEnv env(config_with("highway-v0", R"({"vehicles_count": 3, "action": {"type": "ContinuousAction"}})"));
  env.reset(0);
  std::ostringstream before, after;
  write_state(before, env.state());
  EXPECT_EQ(input_error([&] { env.step(values({0.1, NAN})); }), "action[1] is NaN");
  EXPECT_NE(input_error([&] { env.step(1); }), "");
  write_state(after, env.state());
  EXPECT_EQ(before.str(), after.str());
  HighwayEnv meta(make_preset("highway-v0"));
  EXPECT_NE(input_error([&] { meta.step(values({0, 0})); }), "");
  HighwayEnv discrete(config_with("highway-v0", R"({"action": {"type": "DiscreteAction"}})"));
  EXPECT_THROW(discrete.step(9), std::out_of_range);
}

// A VecEnv of ContinuousAction envs steps each as a single env would, and
// refuses a bad action (or action ids) before anything steps.
TEST(ContinuousEgoTest, VecEnvStepsContinuousValuesAsSingleEnvs) {
  const EnvConfig config = config_with("racetrack-v0", R"({"other_vehicles": 4})");
  VecEnv vec(config, 2, 5, 2);
  vec.reset();
  HighwayEnv single0(config), single1(config);
  single0.reset(5);
  single1.reset(6);
  for (int t = 0; t < 3; ++t) {
    const std::vector<ContinuousValues> actions = {values({0.1 * t}), values({-0.2})};
    const VecStep& r = vec.step(actions);
    const StepResult& r0 = single0.step(actions[0]);
    EXPECT_EQ(r.reward[0], r0.reward) << t;
    EXPECT_EQ(r.reward[1], single1.step(actions[1]).reward) << t;
    EXPECT_EQ(vec.env(0).state().ego().y, single0.state().ego().y) << t;
  }
  std::ostringstream before, after;
  write_state(before, vec.env(0).state());
  EXPECT_EQ(input_error([&] { vec.step(std::vector<ContinuousValues>{values({0.5}), values({2})}); }),
            "env 1: action[0] 2 is outside [-1, 1]");
  EXPECT_EQ(input_error([&] { vec.step(std::vector<int>{1, 1}); }),
            "a ContinuousAction env takes its actions as values in [-1, 1], not ids");
  write_state(after, vec.env(0).state());
  EXPECT_EQ(before.str(), after.str());
}

TEST(ContinuousEgoTest, SnapshotsKeepThePlainEgo) {
  const EnvConfig config = config_with("highway-v0", R"({"vehicles_count": 4, "action": {"type": "DiscreteAction"}})");
  HighwayEnv env(config);
  env.reset(7);
  env.step(4);
  std::stringstream bytes;
  write_state(bytes, env.state());
  const EnvState state = read_state(bytes);
  check_state(state, config, env.road());
  HighwayEnv copy(config);
  copy.restore(state);
  EXPECT_FALSE(copy.state().vehicles.front().controlled);
  EXPECT_EQ(copy.step(2).observation->at(3), env.step(2).observation->at(3));
  EXPECT_THROW(check_state(state, make_preset("highway-v0"), env.road()), CorruptData);
}

}  // namespace
}  // namespace sarad::sim
