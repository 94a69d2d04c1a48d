// highway-env's parking-v0, parking-ActionRepeat-v0 and parking-parked-v0
// (envs/parking_env.py: ParkingEnv, ParkingEnvActionRepeat,
// ParkingEnvParkedVehicles; docs/spec/parking.md): a lot of 2 x 14 spots
// walled in by a 70 x 42 m rectangle; the ego starts at the centre at rest,
// heading drawn, and must reach a goal (a landmark) in a drawn free spot.
#pragma once

#include <array>
#include <memory>
#include <vector>

#include "sim/numpy_random.h"
#include "sim/road_network.h"
#include "sim/scenario.h"
#include "sim/vehicle.h"

namespace sarad::sim {

// The parking lot (docs/spec/parking.md s.2): 14 spots a -> b, spot k the
// straight lane from (4 k - 26, 10) to (4 k - 26, 18), and 14 spots b -> c
// from (4 k - 26, -10) to (4 k - 26, -18); 4 m wide, continuous lines.
RoadNetwork parking_road();

// ParkingEnv._create_vehicles (docs/spec/parking.md s.3), in this order:
// the ego at (0, 0), at rest, heading 2 pi uniform(); the goal landmark at
// the middle of a spot drawn among the free ones (choice); `vehicles_count`
// parked vehicles at 4 m along further drawn free spots (while any is
// left); with add_walls the four walls (road objects 70 x 1 m at y = -+21,
// 42 x 1 m at x = -+35 heading pi / 2).
std::vector<Vehicle> parking_scene(const RoadNetwork& road, const EnvConfig& config, NumpyGenerator* rng);

// The goal features of PARKING_OBS, which the reward, success and
// termination read whatever the observation: x, y, vx, vy, cos_h, sin_h
// over the scales 100, 100, 5, 5, 1, 1.
inline constexpr int kParkingGoalFeatures = 6;
using ParkingGoal = std::array<double, kParkingGoalFeatures>;
// The ego's (achieved) or the goal landmark's (desired) PARKING_OBS features.
ParkingGoal parking_goal_features(const Vehicle& v, const RoadNetwork& road);

// ParkingEnv.compute_reward(achieved, desired, info, p = 0.5):
// -(sum_i weights_i |achieved_i - desired_i|)^p.
double parking_goal_reward(const ParkingGoal& achieved, const ParkingGoal& desired,
                           const std::vector<double>& reward_weights);

// The goal landmark of a parking scene (the road's first landmark).
// REQUIRES: the scene has one.
const Vehicle& parking_goal(const std::vector<Vehicle>& vehicles);

// ParkingEnv's rules (docs/spec/parking.md s.5-6).
std::unique_ptr<const ScenarioRules> make_parking_rules(const EnvConfig& config);

}  // namespace sarad::sim
