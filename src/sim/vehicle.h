// Vehicle and environment state: plain, copyable data.
//
// The state is everything a step reads or writes, so a copy of EnvState is a
// complete snapshot: restoring it makes the env continue exactly as before.
// Units: m, s, m/s, rad, in the world frame of the road network (on the
// highway x runs along the road, y grows towards the right-hand lanes and
// lane i is centred on y = 4 i: spec/highway-env.md s.2).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "sim/driver_class.h"
#include "sim/numpy_random.h"
#include "sim/road.h"
#include "sim/road_network.h"

namespace sarad::sim {

// RoadObject.LENGTH = WIDTH [m]: a road object is a 2 m square unless its
// scenario sizes it (parking's walls).
inline constexpr double kObstacleSize = 2;

// highway-env's Vehicle.MAX_SPEED and MIN_SPEED: the controllers never drive
// past them, so no state a step produced holds a speed outside (but the
// ContinuousAction ego's, whose speed_range may replace them).
inline constexpr double kMaxSpeed = 40;   // [m/s]
inline constexpr double kMinSpeed = -40;  // [m/s]

// A LinearVehicle's parameter vectors: its acceleration is
// acceleration . [vt, dv, dp] [m/s^2], its steering steering . [heading
// feature, lateral feature] [rad] (ACCELERATION_PARAMETERS, STEERING_PARAMETERS).
struct LinearParameters {
  double acceleration[3];
  double steering[2];
  bool operator==(const LinearParameters&) const = default;
};

// Aligned so that sizeof is 192 = 3 x 64 bytes: vehicles[k] is one lea and
// one shift (176 took three instructions at every indexed access).
struct alignas(32) Vehicle {
  // kinematic state
  double x = 0, y = 0;  // [m] centre
  double heading = 0;   // [rad], never wrapped
  double speed = 0;     // [m/s]
  double cos_heading = 1, sin_heading = 0;  // cached cos/sin of heading
  // low-level command of the last act, as clipped and used by the last step
  double steering = 0;      // [rad]
  double acceleration = 0;  // [m/s^2]
  // lanes and targets
  LaneId lane = 0;         // closest lane (RoadNetwork::closest_lane of position and heading)
  LaneId target_lane = 0;  // lane the controller steers to
  // local_coordinates of the position on `lane`, kept with it by
  // RoadOrder::locate (after every sub-step, reset and restore)
  LaneCoordinates coordinates;
  double target_speed = 0;  // [m/s]
  // The rectangle [m] (RoadObject.LENGTH, WIDTH): a vehicle's 5 x 2, an
  // object's 2 x 2 unless its scenario sizes it (parking's walls). Floats,
  // so that sizeof stays 192: every size a scenario sets is whole metres, exact.
  float length = Road::kVehicleLength, width = Road::kVehicleWidth;
  // the planned route (ControlledVehicle.route), consumed by follow_road; empty: none
  Route route;
  // collisions
  bool crashed = false;
  bool check_collisions = true;
  bool has_impact = false;  // push applied (and crash set) at the next step
  int speed_index = 0;      // ego only: index into the target speeds
  double impact_x = 0, impact_y = 0;  // [m]
  // IDM / MOBIL parameters and state (other vehicles only)
  double delta = 4;  // IDM acceleration exponent
  double timer = 0;  // [s] since the last lane-change decision
  // The LinearVehicle family's parameters (null for kIdm): shared and
  // immutable, so that the IDM vehicles' copies stay as cheap and
  // sizeof(Vehicle) stays 192.
  std::shared_ptr<const LinearParameters> linear;
  DriverClass driver = DriverClass::kIdm;
  bool is_ego = false;
  // A static road object (highway-env's Obstacle or Landmark, in road.objects):
  // speed 0; it never acts or moves. Objects follow every vehicle in the list.
  bool is_obstacle = false;
  // MOBIL runs (IDMVehicle.enable_lane_change; two-way's vehicles: false)
  bool enable_lane_change = true;
  // RegulatedRoad (intersection): made to give way (target speed 0) at the
  // last enforcement, released at the next
  bool is_yielding = false;
  // A ControlledVehicle (the MDPVehicle ego, IDM vehicles): it steers to
  // target_lane and tracks target_speed. False: the plain Vehicle ego of
  // ContinuousAction and DiscreteAction, driven by steering and acceleration
  // as its action set them; no route, target_speed 0, target_lane unused;
  // also parking's parked cars (no action: steering and acceleration 0).
  bool controlled = true;
  // A road object that is not solid (highway-env's Landmark: parking's goal):
  // it takes part in no collision (upstream it only sets its own `hit` flag)
  bool is_landmark = false;

  Vec2 position() const { return {x, y}; }
  // highway-env's `target_lane_index if isinstance(v, ControlledVehicle) else lane_index`
  LaneId reward_lane() const { return controlled ? target_lane : lane; }
  double vx() const { return speed * cos_heading; }
  double vy() const { return speed * sin_heading; }
};
static_assert(sizeof(Vehicle) == 192, "three cache lines: see above");

// The state a BicycleVehicle (vehicle/dynamics.py) has beyond a Vehicle's:
// the ego's under an action type with `dynamical` (ActionConfig::dynamical).
struct BicycleState {
  double lateral_speed = 0;  // [m/s] v_y, the body-frame speed along heading + pi/2
  double yaw_rate = 0;       // [rad/s] r, the heading's rate
  bool operator==(const BicycleState&) const = default;
};

// AttributesObservation's values (lane-keeping's; observation.h): 4 per
// attribute, at most 3 attributes. Part of the state: they carry noise drawn
// when they were taken, before the step moved the ego, so no later state
// reproduces them.
inline constexpr int kAttributeRows = 4;  // an attribute's (4, 1) entries
using AttributeValues = std::array<double, 3 * kAttributeRows>;

struct EnvState {
  std::shared_ptr<const RoadNetwork> road;  // the lanes the vehicles drive on (immutable, shared by copies)
  std::vector<Vehicle> vehicles;  // highway-env's road order (the ego first but in intersection), then road objects
  double time = 0;                // [s] policy time since reset
  int64_t steps = 0;              // simulation sub-steps since reset
  NumpyGenerator rng{0};          // the scene generator (env.np_random)
  // the ego's BicycleVehicle state (ActionConfig::dynamical); zero otherwise
  BicycleState bicycle;
  AttributeValues attribute_observation{};  // the current AttributesObservation; zero for the other types
  // LaneKeepingEnv.lane: the lane its reward and reference_state follow; -1 on the other roads
  LaneId reference_lane = -1;
  // GrayscaleObservation's frame stack (sim/observation.h: observe_grayscale),
  // stack_size x W x H grey levels, the oldest first; empty for the other observation types.
  std::vector<uint8_t> frames;

  // The first controlled vehicle (the observer, highway-env's env.vehicle):
  // vehicles[0], except in intersection, where the egos follow the other
  // vehicles in road order. REQUIRES: one vehicle is_ego.
  int ego_index() const {
    int k = 0;
    while (!vehicles[k].is_ego) ++k;
    return k;
  }
  const Vehicle& ego() const { return vehicles[ego_index()]; }
  Vehicle& ego() { return vehicles[ego_index()]; }
  // The `agent`-th controlled vehicle (highway-env's controlled_vehicles[agent]):
  // the egos keep their road order. REQUIRES: that many vehicles is_ego.
  int ego_index(int agent) const {
    int k = 0;
    for (int seen = -1;; ++k) {
      if (vehicles[k].is_ego && ++seen == agent) return k;
    }
  }
};

}  // namespace sarad::sim
