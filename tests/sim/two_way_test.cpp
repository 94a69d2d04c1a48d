// two-way-v0's road, scene, config and end (docs/spec/two-way.md; its
// recordings are replayed by scenario_recording_test.cpp), and the
// TimeToCollision observation's rules on their own.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "base/error.h"
#include "sim/config.h"
#include "sim/highway_env.h"
#include "sim/observation.h"
#include "sim/recording.h"
#include "sim/traffic.h"
#include "sim/two_way.h"
#include "test_util.h"

namespace sarad::sim {
namespace {

using namespace recording;

// The road highway-env recorded: (a, b, 0), (a, b, 1), then (b, a, 0) on
// lane 0's line the other way; the heading decides between the two.
TEST(TwoWayRoadTest, OncomingLaneSharesLaneZerosLine) {
  const RoadNetwork road = two_way_road();
  ASSERT_EQ(road.lane_count(), 3);
  const LaneId ab0 = road.lane_id("a", "b", 0), ab1 = road.lane_id("a", "b", 1), ba0 = road.lane_id("b", "a", 0);
  EXPECT_EQ(ab0, 0);
  EXPECT_EQ(ab1, 1);
  EXPECT_EQ(ba0, 2);
  EXPECT_EQ(road.lane(ba0).start().x, 800);
  EXPECT_EQ(road.lane(ba0).end().x, 0);
  EXPECT_EQ(road.lane(ba0).heading_at(0), 3.141592653589793);
  EXPECT_EQ(road.closest_lane({400, 0.5}, 0.1), ab0);
  EXPECT_EQ(road.closest_lane({400, 0.5}, 3.0), ba0);
  EXPECT_EQ(road.lanes_on_road(ba0), 1);
  // is_connected_road: (b, a) leads into (a, b) and back
  EXPECT_TRUE(road.is_connected_road(ab1, ba0, {}, 0));
  EXPECT_TRUE(road.is_connected_road(ba0, ab0, {}, 0));
  EXPECT_TRUE(road.is_connected_road(ab1, ab0, {}, 0));
}

// reset(seed) draws highway-env's scene through two_way_scene alone.
TEST(TwoWaySceneTest, DrawsTheRecordedScene) {
  const std::vector<json> lines = read_recording("scn_two-way-v0_seed0.jsonl");
  const RoadNetwork road = two_way_road();
  NumpyGenerator rng(0);
  EnvState state;
  state.road = std::shared_ptr<const RoadNetwork>(&road, [](const RoadNetwork*) {});
  state.vehicles = two_way_scene(road, {20, 25, 30}, &rng);
  expect_vehicles(lines[0], lines[1], state, "scene");
}

// compute_ttc_grid's rules on a hand-made scene of highway-v0's road: one
// vehicle 30 m ahead on the ego's lane at 20 m/s. At 30 m/s the ego closes
// at 10 m/s: its centre in 3 s (bins 3), its ends in 2.5 and 3.5 s (bins 2,
// 3, 4 at 0.5); at 25 m/s, 6 s (beyond a 5 s horizon) but its near end at
// 5 s neither; at 20 m/s (its speed exactly) nothing. Lanes beyond the
// road read 1; Kinematics keys are errors with this type.
TEST(TimeToCollisionTest, GridOfOneVehicleAhead) {
  EnvConfig config = make_preset("highway-v0");
  apply_config_json(&config, R"({"lanes_count": 2, "observation": {"type": "TimeToCollision", "horizon": 5}})", "c");
  HighwayEnv env(config);
  env.reset(uint64_t{0});
  EnvState state = env.snapshot();
  const RoadNetwork& road = env.road();
  Vehicle ego = make_vehicle(road, {100, 4}, 0, 30);
  make_ego(config.target_speeds, &ego);
  Vehicle ahead = make_vehicle(road, {130, 4}, 0, 20);
  state.vehicles = {ego, ahead};
  env.restore(state);
  const Observation& obs = env.observation();
  ASSERT_EQ(obs.size(), 45u);
  auto at = [&](int speed, int lane, int bin) { return obs[(speed * 3 + lane) * 5 + bin]; };
  for (int bin = 0; bin < 5; ++bin) {
    for (int speed = 0; speed < 3; ++speed) EXPECT_EQ(at(speed, 2, bin), 1.0f) << "beyond the road";
    EXPECT_EQ(at(1, 0, bin), 0.0f) << "lane 0 is empty";
  }
  // rows: speed index 2 (30 m/s) - 1, 2, 2 (repeated)
  const float at_30[5] = {0, 0, 0.5f, 1, 0.5f};
  for (int bin = 0; bin < 5; ++bin) {
    EXPECT_EQ(at(1, 1, bin), at_30[bin]) << bin;
    EXPECT_EQ(at(2, 1, bin), at_30[bin]) << bin;
    EXPECT_EQ(at(0, 1, bin), 0.0f) << "25 m/s: 5 s and more" << bin;
  }
  EXPECT_THROW(apply_config_json(&config, R"({"observation": {"type": "TimeToCollision", "vehicles_count": 5}})", "c"),
               InputError);
  EXPECT_THROW(apply_config_json(&config, R"({"observation": {"type": "TimeToCollision", "horizon": 0.5}})", "c"),
               InputError);
}

TEST(TwoWayConfigTest, KeysTwoWayEnvDoesNotReadAreErrors) {
  EnvConfig config = make_preset("two-way-v0");
  try {
    apply_config_json(&config, R"({"lanes_count": 3})", "--config");
    FAIL() << "lanes_count accepted";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "--config: lanes_count: not read by two-way-v0");
  }
  EXPECT_THROW(apply_config_json(&config, R"({"right_lane_reward": 0.1})", "c"), InputError);
  EXPECT_THROW(apply_config_json(&config, R"({"reward_speed_range": [20, 30]})", "c"), InputError);
  apply_config_json(&config, R"({"left_lane_reward": 0.5, "left_lane_constraint": 2, "collision_reward": -1})", "c");
  EXPECT_EQ(config.left_lane_reward, 0.5);
  EnvConfig highway = make_preset("highway-v0");
  EXPECT_THROW(apply_config_json(&highway, R"({"left_lane_reward": 0.5})", "c"), InputError);
  // the config round-trips through its JSON
  EnvConfig again = make_preset("two-way-v0");
  apply_config_json(&again, config_to_json(config), "c");
  EXPECT_EQ(again, config);
}

// The TimeLimit of 15 steps: an episode without a crash (seed 49 with these
// actions in highway-env too) ends truncated at its 15th step.
TEST(TwoWayEpisodeTest, TruncatedAtTheFifteenthStep) {
  HighwayEnv env(make_preset("two-way-v0"));
  env.reset(uint64_t{49});
  const int actions[15] = {0, 1, 4, 2, 0, 0, 4, 0, 4, 2, 4, 2, 4, 4, 4};
  for (int t = 1; t <= 15; ++t) {
    const StepResult& r = env.step(actions[t - 1]);
    ASSERT_FALSE(r.terminated) << t;
    EXPECT_EQ(r.truncated, t == 15) << t;
  }
}

}  // namespace
}  // namespace sarad::sim
