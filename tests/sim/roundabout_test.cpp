// roundabout-v0's and roundabout-generic-v0's scenes, reward and keys
// (docs/spec/roundabout.md); their recordings are replayed by
// scenario_recording_test.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "base/error.h"
#include "sim/config.h"
#include "sim/highway_env.h"
#include "sim/recording.h"
#include "sim/roundabout.h"
#include "sim/state_io.h"

namespace sarad::sim {
namespace {

using json = nlohmann::json;

// reset(seed) draws highway-env's scene through roundabout_scene alone:
// 2 normals, a destination, a uniform per other vehicle.
TEST(RoundaboutSceneTest, DrawsTheRecordedScene) {
  const std::vector<json> lines = recording::read_recording("scn_roundabout-v0_seed0.jsonl");
  const auto road = std::make_shared<const RoadNetwork>(roundabout_road());
  NumpyGenerator rng(0);
  EnvState state;
  state.road = road;
  state.vehicles = roundabout_scene(*road, {0, 8, 16}, std::nullopt, &rng);
  recording::expect_vehicles(lines[0], lines[1], state, "scene");
  // make_on_lane keeps the closest lane: the vehicle placed 20 m back along
  // (we, sx, 0) starts on (ne, wx, 0)
  EXPECT_EQ(state.vehicles[3].lane, road->lane_id("ne", "wx", 0));
}

// incoming_vehicle_destination fixes the incoming vehicle's exit and draws
// no destination for it (the other vehicles' draws shift accordingly).
TEST(RoundaboutSceneTest, IncomingDestinationIsNotDrawn) {
  const RoadNetwork road = roundabout_road();
  for (int exit = 0; exit < kRoundaboutDestinations; ++exit) {
    NumpyGenerator rng(3);
    const std::vector<Vehicle> vehicles = roundabout_scene(road, {0, 8, 16}, exit, &rng);
    const char* names[] = {"exr", "sxr", "nxr"};
    EXPECT_EQ(road.node_name(vehicles[1].route.back().to), names[exit]);
  }
}

TEST(RoundaboutEnvTest, RewardIsTheNormalisedSpeedIndexOnTheRoad) {
  HighwayEnv env(make_preset("roundabout-v0"));
  env.reset(uint64_t{4});
  const StepResult& r = env.step(kFaster);  // index 1 -> 2
  ASSERT_FALSE(r.crashed);
  EXPECT_EQ(r.rewards.high_speed, 1.0);
  EXPECT_EQ(r.rewards.lane_change, 0.0);
  EXPECT_EQ(r.rewards.on_road, 1.0);
  EXPECT_NEAR(r.reward, (0.2 + 1) / 1.2, 1e-15);
  const StepResult& left = env.step(kLaneLeft);
  if (!left.crashed) {
    EXPECT_NEAR(left.reward, (0.2 * left.rewards.high_speed - 0.05 + 1) / 1.2, 1e-15);
  }
}

// A snapshot carries the routes: the restored env drives on as the original.
TEST(RoundaboutEnvTest, RestoredEnvContinuesExactly) {
  HighwayEnv env(make_preset("roundabout-v0"));
  env.reset(uint64_t{2});
  env.step(kIdle);
  std::ostringstream out;
  write_state(out, env.snapshot());
  std::istringstream in(out.str());
  HighwayEnv copy(make_preset("roundabout-v0"));
  copy.restore(read_state(in));
  for (int k = 0; k < 6; ++k) {
    const int action = k % kNumActions;
    const Observation a = *env.step(action).observation;
    const Observation b = *copy.step(action).observation;
    ASSERT_EQ(a, b) << "step " << k;
    for (size_t v = 0; v < env.state().vehicles.size(); ++v)
      EXPECT_EQ(env.state().vehicles[v].route, copy.state().vehicles[v].route);
    if (env.last_step().terminated || env.last_step().truncated) break;
  }
}

TEST(RoundaboutConfigTest, KeysRoundaboutEnvDoesNotReadAreErrors) {
  EnvConfig config = make_preset("roundabout-v0");
  try {
    apply_config_json(&config, R"({"vehicles_count": 3})", "--config");
    FAIL() << "vehicles_count accepted";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "--config: vehicles_count: not read by roundabout-v0");
  }
  EXPECT_THROW(apply_config_json(&config, R"({"incoming_vehicle_destination": 3})", "c"), InputError);
  EXPECT_THROW(apply_config_json(&config, R"({"observation": {"features_range": {"z": [0, 1]}}})", "c"), InputError);
  EXPECT_THROW(apply_config_json(&config, R"({"observation": {"features_range": {"x": [1, 0]}}})", "c"), InputError);
  apply_config_json(&config, R"({"incoming_vehicle_destination": -1, "duration": 5})", "c");
  EXPECT_EQ(config.incoming_vehicle_destination, 2);
  EXPECT_EQ(config.duration, 5);
  EnvConfig highway = make_preset("highway-v0");
  EXPECT_THROW(apply_config_json(&highway, R"({"incoming_vehicle_destination": 0})", "c"), InputError);
  // the preset's config written out reads back as the preset
  EnvConfig again = make_preset("roundabout-v0");
  apply_config_json(&again, config_to_json(make_preset("roundabout-v0")), "json");
  EXPECT_EQ(again, make_preset("roundabout-v0"));
}

TEST(RoundaboutGenericConfigTest, KeysAndValuesAreCheckedAndTheDestinationIndexedAsPythonDoes) {
  auto error = [](const std::string& json) {
    EnvConfig config = make_preset("roundabout-generic-v0");
    try {
      apply_config_json(&config, json, "--config");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(error(R"({"roundabout_radius": -5})"), "--config: roundabout_radius: must be a finite number > 0, got -5");
  EXPECT_EQ(error(R"({"roundabout_lanes": 0})"), "--config: roundabout_lanes: must be in [1, 100], got 0");
  EXPECT_EQ(error(R"({"lanes_count": 2})"), "--config: lanes_count: not read by roundabout-generic-v0");
  EXPECT_NE(error(R"({"incoming_vehicle_destination": -5})").find("incoming_vehicle_destination: must be in [-4, "),
            std::string::npos);
  // destinations[min(value, 3)], Python's negative indices included
  for (const auto& [given, index] : std::vector<std::pair<int, int>>{{0, 0}, {3, 3}, {7, 3}, {-1, 3}, {-4, 0}}) {
    EnvConfig config = make_preset("roundabout-generic-v0");
    apply_config_json(&config, R"({"incoming_vehicle_destination": )" + std::to_string(given) + "}", "c");
    EXPECT_EQ(config.incoming_vehicle_destination, index) << given;
  }
  EnvConfig v0 = make_preset("roundabout-v0");
  EXPECT_THROW(apply_config_json(&v0, R"({"roundabout_lanes": 3})", "c"), InputError);
  EnvConfig config = make_preset("roundabout-generic-v0");
  apply_config_json(&config, R"({"roundabout_radius": 31.5, "roundabout_lanes": 3, "vehicles_count": 9})", "c");
  EnvConfig again = make_preset("roundabout-generic-v0");
  apply_config_json(&again, config_to_json(config), "json");
  EXPECT_EQ(again, config);
}

// RoundaboutGenericEnv's scene: every vehicle at least 7 m from the others,
// each routed to the configured exit, on a ring of three lanes.
TEST(RoundaboutGenericSceneTest, PlacesTheVehiclesApartAndRoutesThemToTheExit) {
  const RoadNetwork road = roundabout_generic_road(25, 3);
  EXPECT_EQ(road.lanes_on_road(road.lane_id("se", "ex", 0)), 3);
  EXPECT_EQ(road.lane(road.lane_id("se", "ex", 2)).radius(), 33);
  NumpyGenerator rng(4);
  const std::vector<Vehicle> vehicles = roundabout_generic_scene(road, 12, {0, 8, 16}, 3, &rng);
  ASSERT_GE(vehicles.size(), 6u);
  EXPECT_LE(vehicles.size(), 13u);
  EXPECT_EQ(road.node_name(vehicles.front().route.back().to), "nxs");
  for (size_t i = 1; i < vehicles.size(); ++i) {
    EXPECT_EQ(road.node_name(vehicles[i].route.back().to), "wxr") << i;
    EXPECT_GE(vehicles[i].delta, 3.5);
    EXPECT_LT(vehicles[i].delta, 4.5);
    for (size_t j = 0; j < i; ++j) {
      const double dx = vehicles[i].x - vehicles[j].x, dy = vehicles[i].y - vehicles[j].y;
      EXPECT_GE(std::sqrt(dx * dx + dy * dy), 7) << i << " " << j;
    }
  }
}

}  // namespace
}  // namespace sarad::sim
