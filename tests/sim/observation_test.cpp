// OccupancyGrid, Lidar and Grayscale observations on a hand-made highway
// scene, and their config errors (the live tests against highway-env are
// tests/python/test_observations.py and test_grayscale.py).
#include <gtest/gtest.h>

#include <algorithm>
#include <sstream>

#include "base/binary_io.h"
#include "base/error.h"
#include "sim/highway_env.h"
#include "sim/state_io.h"

namespace sarad::sim {
namespace {

// The ego at x = 100 m on lane 1 (y = 4) at 25 m/s, a car 12 m ahead on lane 2 (y = 8) at 20 m/s.
Scene ego_and_car_ahead(int other_lane) {
  Scene s;
  s.ego.x = 100;
  s.ego.lane = 1;
  s.ego.speed = 25;
  SceneVehicle ahead;
  ahead.x = 112;
  ahead.lane = other_lane;
  ahead.speed = 20;
  s.others = {ahead};
  return s;
}

EnvConfig with_observation(const std::string& json) {
  EnvConfig c = make_preset("highway-v0");
  apply_config_json(&c, R"({"observation": )" + json + "}", "test");
  return c;
}

TEST(OccupancyGridTest, DefaultLayersOfAHandMadeScene) {
  HighwayEnv env(with_observation(R"({"type": "OccupancyGrid"})"));
  ASSERT_EQ(env.observation_shape(), (std::vector<int>{4, 11, 11}));
  const Observation& obs = env.reset(ego_and_car_ahead(2));
  auto at = [&](int layer, int i, int j) { return obs[(layer * 11 + i) * 11 + j]; };
  // the ego in cell (5, 5); the car at (+12, +4) m in (floor(39.5 / 5), floor(31.5 / 5)) = (7, 6)
  EXPECT_EQ(at(0, 5, 5), 1.0f);
  EXPECT_EQ(at(0, 7, 6), 1.0f);
  EXPECT_EQ(at(1, 5, 5), 0.0f);                         // the ego's own relative speed
  EXPECT_FLOAT_EQ(at(1, 7, 6), -1 + 75.0f * 2 / 160);  // vx -5 m/s over +-80 m/s
  int occupied = 0;
  for (int k = 0; k < 121; ++k) occupied += obs[k] != 0;
  EXPECT_EQ(occupied, 2);
  // the four lanes' centres at relative y -4, 0, 4, 8 m: columns 4 to 7, along the whole grid
  for (int i = 0; i < 11; ++i) {
    for (int j = 0; j < 11; ++j) EXPECT_EQ(at(3, i, j), j >= 4 && j <= 7 ? 1.0f : 0.0f) << i << " " << j;
  }
}

TEST(OccupancyGridTest, ImageAlignedAndRangedOptions) {
  HighwayEnv env(with_observation(
      R"({"type": "OccupancyGrid", "features": ["presence", "x"], "as_image": true,
          "features_range": {"x": [-24, 24]}, "grid_size": [[-20, 20], [-10, 10]], "grid_step": [4, 4]})"));
  ASSERT_EQ(env.observation_shape(), (std::vector<int>{2, 10, 5}));
  const Observation& obs = env.reset(ego_and_car_ahead(2));
  auto at = [&](int layer, int i, int j) { return obs[(layer * 10 + i) * 5 + j]; };
  EXPECT_EQ(at(0, 5, 2), 255.0f);  // presence 1 -> 255
  EXPECT_EQ(at(0, 8, 3), 255.0f);  // (12, 4) m: (floor(32 / 4), floor(14 / 4))
  EXPECT_EQ(at(1, 5, 2), 127.0f);  // x 0 -> (0 + 1) / 2 * 255 truncated
  EXPECT_EQ(at(1, 8, 3), 191.0f);  // x 12 of +-24 -> 0.5 -> 191.25
  EXPECT_EQ(at(1, 0, 0), 0.0f);    // empty
}

TEST(LidarTest, TheRayOfACarAheadAndTheEmptyOnes) {
  HighwayEnv env(with_observation(R"({"type": "LidarObservation", "cells": 8, "normalize": false})"));
  ASSERT_EQ(env.observation_shape(), (std::vector<int>{8, 2}));
  const Observation& obs = env.reset(ego_and_car_ahead(1));
  // ray 0 (+x) enters the car's rear at 12 - 2.5 m, closing at -5 m/s; the others see nothing
  EXPECT_NEAR(obs[0], 9.5, 1e-5);
  EXPECT_FLOAT_EQ(obs[1], -5);
  for (int k = 1; k < 8; ++k) {
    EXPECT_EQ(obs[2 * k], 60.0f) << k;
    EXPECT_EQ(obs[2 * k + 1], 60.0f) << k;
  }
  HighwayEnv normalised(with_observation(R"({"type": "LidarObservation", "cells": 8, "maximum_range": 40})"));
  const Observation& n = normalised.reset(ego_and_car_ahead(1));
  EXPECT_NEAR(n[0], 9.5 / 40, 1e-6);
  EXPECT_EQ(n[2], 1.0f);
}

constexpr const char* kGrayscale =
    R"({"type": "GrayscaleObservation", "observation_shape": [128, 64], "stack_size": 4, "weights": [0.2989, 0.587, 0.114]})";

TEST(ObservationConfigTest, BadOptionsAreErrorsNamingThem) {
  auto error_of = [](const std::string& json) {
    try {
      with_observation(json);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error_of(R"({"type": "OccupancyGrid", "see_behind": true})").find("observation.see_behind: unknown key"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"type": "OccupancyGrid", "absolute": true})").find("observation.absolute: only false"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"type": "OccupancyGrid", "grid_step": [5, -1]})").find("observation.grid_step"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"type": "Kinematics", "features": ["on_road"]})").find("an OccupancyGrid layer"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"type": "LidarObservation", "cells": 0})").find("observation.cells"), std::string::npos);
  EXPECT_NE(error_of(R"({"type": "Grayscale"})").find("observation.type"), std::string::npos);
  const std::string grey = R"("type": "GrayscaleObservation", )";
  const std::string shape = R"("observation_shape": [128, 64], )", stack = R"("stack_size": 4, )",
                    weights = R"("weights": [0.2989, 0.587, 0.114])";
  EXPECT_NE(error_of("{" + grey + stack + weights + "}").find("observation.observation_shape: GrayscaleObservation needs it"),
            std::string::npos);
  EXPECT_NE(error_of("{" + grey + shape + weights + "}").find("observation.stack_size: GrayscaleObservation needs it"),
            std::string::npos);
  EXPECT_NE(error_of("{" + grey + shape + stack.substr(0, stack.size() - 2) + "}").find("observation.weights: GrayscaleObservation needs it"),
            std::string::npos);
  EXPECT_NE(error_of("{" + grey + R"("observation_shape": [0, 64], )" + stack + weights + "}").find("observation.observation_shape: must be in"),
            std::string::npos);
  EXPECT_NE(error_of("{" + grey + shape + R"("stack_size": 0, )" + weights + "}").find("observation.stack_size: must be in"),
            std::string::npos);
  EXPECT_NE(error_of("{" + grey + shape + stack + R"("weights": [1, 2]})").find("observation.weights: expected a list of 3"),
            std::string::npos);
  EXPECT_NE(error_of("{" + grey + shape + stack + weights + R"(, "scaling": -1})").find("observation.scaling: must be"),
            std::string::npos);
  EXPECT_NE(error_of("{" + grey + shape + stack + weights + R"(, "features": ["x"]})").find("observation.features: unknown key"),
            std::string::npos);
  EXPECT_NE(error_of("{" + grey + R"("observation_shape": [4096, 4096], "stack_size": 64, )" + weights + "}")
                .find("the stack holds at most 10^8"),
            std::string::npos);
}

TEST(GrayscaleTest, TheStackRollsTowardTheFrontAndStartsAsZerosAtEveryReset) {
  HighwayEnv env(with_observation(kGrayscale));
  ASSERT_EQ(env.observation_shape(), (std::vector<int>{4, 128, 64}));
  const size_t frame = 128 * 64;
  auto frame_of = [&](const Observation& obs, int k) {
    return std::vector<float>(obs.begin() + k * frame, obs.begin() + (k + 1) * frame);
  };
  Observation obs = env.reset(3);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(frame_of(obs, k), std::vector<float>(frame, 0.0f)) << "frame " << k;
  // mostly the road's grey (100, 100, 100) . weights = 99.99 -> 99; the ego's green at its pixel (x-major)
  const std::vector<float> first = frame_of(obs, 3);
  EXPECT_GT(std::count(first.begin(), first.end(), 99.0f), static_cast<long>(frame / 2));
  EXPECT_EQ(first[static_cast<size_t>(0.3 * 128 + 1) * 64 + 32], 132.0f);  // (50, 200, 0) . weights = 132.3
  std::vector<Observation> seen = {obs};
  for (int step = 0; step < 5; ++step) {
    obs = *env.step(kIdle).observation;
    const Observation& before = seen.back();
    for (int k = 0; k < 3; ++k) EXPECT_EQ(frame_of(obs, k), frame_of(before, k + 1)) << "step " << step << " frame " << k;
    EXPECT_NE(frame_of(obs, 3), frame_of(before, 3)) << "the traffic moved in the newest frame, step " << step;
    seen.push_back(obs);
  }
  obs = env.reset(3);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(frame_of(obs, k), std::vector<float>(frame, 0.0f)) << "after reset, frame " << k;
  EXPECT_EQ(frame_of(obs, 3), first) << "the same seed draws the same first frame";
}

TEST(GrayscaleTest, SnapshotsAndSavedStatesCarryTheStack) {
  HighwayEnv env(with_observation(kGrayscale));
  env.reset(5);
  for (int step = 0; step < 2; ++step) env.step(kFaster);
  const EnvState snapshot = env.snapshot();
  std::stringstream bytes;
  write_state(bytes, snapshot);
  const Observation at_snapshot = env.observation();
  const Observation next = *env.step(kLaneLeft).observation;

  HighwayEnv other(with_observation(kGrayscale));
  const EnvState saved = read_state(bytes);
  EXPECT_EQ(saved.frames, snapshot.frames);
  check_state(saved, other.config(), other.road());
  other.restore(saved);
  EXPECT_EQ(other.observation(), at_snapshot) << "restored as it was, not rolled";
  EXPECT_EQ(*other.step(kLaneLeft).observation, next);

  EnvState wrong = saved;
  wrong.frames.resize(10);
  EXPECT_THROW(check_state(wrong, other.config(), other.road()), CorruptData);
}

TEST(ObservationConfigTest, TheConfigRoundTripsThroughJson) {
  for (const char* json : {R"({"type": "OccupancyGrid", "features": ["presence", "on_road"], "clip": false,
                               "align_to_vehicle_axes": true, "features_range": {"vx": [-10, 10]}})",
                           R"({"type": "LidarObservation", "cells": 12, "maximum_range": 33.5, "normalize": false})",
                           R"({"type": "GrayscaleObservation", "observation_shape": [84, 84], "stack_size": 2,
                               "weights": [0.3, 0.6, 0.1], "scaling": 3.5, "centering_position": [0.5, 0.5]})",
                           kGrayscale}) {
    const EnvConfig c = with_observation(json);
    EnvConfig back = make_preset("highway-v0");
    apply_config_json(&back, config_to_json(c), "round trip");
    EXPECT_EQ(back, c) << json;
  }
}

}  // namespace
}  // namespace sarad::sim
