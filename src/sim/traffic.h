// Vehicle dynamics and driver models of highway-env (internal to sim).
//
// Road geometry (s.2), kinematics (s.4), the low-level controller (s.5), the
// ego's meta-actions (s.6) and IDM + MOBIL (s.7) of spec/highway-env.md.
// Every function reproduces the upstream arithmetic in the upstream order.
#pragma once

#include <vector>

#include "sim/vehicle.h"

namespace sarad::sim {

// A straight road of `lanes` parallel lanes, 4 m wide, 10 km long, 30 m/s limit.
struct Road {
  int lanes = 4;
  static constexpr double kLaneWidth = 4;        // [m]
  static constexpr double kLength = 10000;       // [m]
  static constexpr double kSpeedLimit = 30;      // [m/s]
  static constexpr double kVehicleLength = 5;    // [m]
  static constexpr double kVehicleWidth = 2;     // [m]

  static double lane_centre(int lane) { return lane * kLaneWidth; }
  // The lane with the smallest |y - centre|, ties to the lower id.
  int closest_lane(double y) const;
  // |r| <= 2 + margin and -5 <= x < 10005.
  static bool on_lane(double x, double r, double margin);
  // |r| <= 8 and 0 <= x < 10005.
  static bool reachable(double x, double r);
};

// IDM and MOBIL constants (behavior.py: IDMVehicle).
struct IdmParams {
  static constexpr double kAccMax = 6;            // [m/s^2]
  static constexpr double kComfortAccMax = 3;     // [m/s^2]
  static constexpr double kComfortAccMin = -5;    // [m/s^2]
  static constexpr double kDistanceWanted = 10;   // [m] 5 + LENGTH
  static constexpr double kTimeWanted = 1.5;      // [s]
  static constexpr double kPoliteness = 0;
  static constexpr double kLaneChangeMinAccGain = 0.2;       // [m/s^2]
  static constexpr double kLaneChangeMaxBrakingImposed = 2;  // [m/s^2]
  static constexpr double kLaneChangeDelay = 1;              // [s]
};

// ((x + pi) mod 2 pi) - pi with Python's floor modulo (utils.wrap_to_pi).
double wrap_to_pi(double x);

// Steering command towards the centre of `target_lane` (ControlledVehicle.steering_control).
double steering_control(const Vehicle& v, int target_lane);
// Acceleration command towards the target speed (ControlledVehicle.speed_control).
double speed_control(const Vehicle& v);

// The ego's meta-action: updates speed index / target speed / target lane.
void apply_meta_action(const Road& road, const std::vector<double>& target_speeds, int action, Vehicle* ego);
// speed_to_index of MDPVehicle (numpy round-half-even).
int speed_to_index(const std::vector<double>& target_speeds, double speed);

// IDM acceleration of `ego` behind `front` (may be null), with `caller`'s
// exponent. Returns 0 when ego is null.
double idm_acceleration(const Vehicle& caller, const Vehicle* ego, const Vehicle* front);

// Nearest vehicles ahead (s_v >= s) and behind (s_v < s) of vehicles[self] on `lane`.
struct Neighbours {
  const Vehicle* front = nullptr;
  const Vehicle* rear = nullptr;
};
Neighbours neighbour_vehicles(const std::vector<Vehicle>& vehicles, int self, int lane);

// road.act(): every vehicle computes its command from the current state.
void act_all(const Road& road, std::vector<Vehicle>* vehicles);

// Vehicle.step(dt) for every vehicle (timer first for the others).
void integrate_all(const Road& road, double dt, std::vector<Vehicle>* vehicles);

}  // namespace sarad::sim
