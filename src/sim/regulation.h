// highway-env's RegulatedRoad (road/regulation.py; docs/spec/road-network.md
// s.8): right of way where lanes cross. Every REGULATION_FREQUENCY-th of a
// second the vehicles yielding since the last enforcement are released and
// every pair whose constant-speed predictions conflict makes the one of
// lower lane priority (or, on equal priorities, the one behind) yield.
#pragma once

#include <cstdint>
#include <vector>

#include "sim/road_network.h"
#include "sim/traffic.h"
#include "sim/vehicle.h"

namespace sarad::sim {

// Whether RegulatedRoad.step enforces at the road's `road_step`-th sub-step
// (counted from 1 since the road was built) at `simulation_frequency` [Hz]:
// road_step mod int(1 / dt / 2) == 0. REQUIRES: simulation_frequency >= 2.
bool regulation_due(int64_t road_step, int simulation_frequency);

// How a plain ego (Vehicle::controlled false: the ego of ContinuousAction and
// DiscreteAction) moves in its own predictions: within `speeds`, a
// BicycleVehicle of state `*bicycle` when not null.
struct PlainEgoMotion {
  SpeedBounds speeds;
  const BicycleState* bicycle = nullptr;
};

// RegulatedRoad.enforce_road_rules on the vehicles in road order: each
// yielding vehicle is released (target speed: its lane's speed limit); then
// for each pair i < j with a possible conflict the yielding one, unless an
// ego, gets target speed 0 and is_yielding. A driven vehicle predicts its
// route (predict_constant_speed); a plain ego, moving as `plain_ego`, predicts
// itself (predict_plain_vehicle).
void enforce_road_rules(const RoadNetwork& road, const PlainEgoMotion& plain_ego, std::vector<Vehicle>* vehicles);

// ControlledVehicle.predict_trajectory_constant_speed at one time: where `v`
// is `t` [s] ahead at its speed along its route (its lane without one), s
// measured from its s on its current lane: position and heading [rad].
struct Pose {
  Vec2 position;
  double heading = 0;
};
Pose predict_constant_speed(const RoadNetwork& road, const Vehicle& v, double t);

// Vehicle.predict_trajectory_constant_speed (its prediction_type
// "constant_steering") at 0.25, 0.5, .., 2.75 s: a copy of `v` holding its
// steering at acceleration 0, stepped 0.25 s at a time as `motion` says (a
// pending impact applied, a crashed copy braking; a BicycleVehicle's RK4
// from its state); its position and heading after each step into `out`.
void predict_plain_vehicle(const Vehicle& v, const PlainEgoMotion& motion, std::vector<Pose>* out);

// RegulatedRoad.is_conflict_possible of two vehicles' predictions at
// 0.25, 0.5, .., 2.75 s: some time at which they are within 5 m and their
// 7.5 x 1.8 m rectangles (utils.rotated_rectangles_intersect, highway-env's
// +angle rotation kept) intersect.
bool conflict_possible(const std::vector<Pose>& a, const std::vector<Pose>& b);

}  // namespace sarad::sim
