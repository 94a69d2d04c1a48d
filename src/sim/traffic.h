// Vehicle dynamics and driver models of highway-env (internal to sim).
//
// Road geometry (s.2), kinematics (s.4), the low-level controller (s.5), the
// ego's meta-actions (s.6) and IDM + MOBIL (s.7) of spec/highway-env.md.
// Every function reproduces the upstream arithmetic in the upstream order.
#pragma once

#include <vector>

#include "sim/lane.h"
#include "sim/road.h"
#include "sim/vehicle.h"

namespace sarad::sim {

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

// Steering command towards the centre of `target_lane` (ControlledVehicle.steering_control).
double steering_control(const Vehicle& v, int target_lane);
// Acceleration command towards the target speed (ControlledVehicle.speed_control).
double speed_control(const Vehicle& v);

// The ego's meta-action: updates speed index / target speed / target lane.
void apply_meta_action(const Road& road, const std::vector<double>& target_speeds, int action, Vehicle* ego);
// speed_to_index of MDPVehicle (numpy round-half-even).
int speed_to_index(const std::vector<double>& target_speeds, double speed);

// IDM acceleration of `ego` behind `front` (may be null), with `caller`'s
// exponent: free-road term minus interaction term. Returns 0 when ego is null.
double idm_acceleration(const Vehicle& caller, const Vehicle* ego, const Vehicle* front);
// 3 (1 - (max(v, 0) / |v0|)^delta), v0 the target speed clipped to the limit [m/s^2].
double idm_free_term(const Vehicle& caller, const Vehicle& ego);
// 3 (d* / d)^2 with d* the desired gap and d the centre distance [m/s^2].
double idm_interaction_term(const Vehicle& ego, const Vehicle& front);

// Nearest vehicles ahead (s_v >= s) and behind (s_v < s) of vehicles[self] on `lane`.
struct Neighbours {
  const Vehicle* front = nullptr;
  const Vehicle* rear = nullptr;
};
// The plain scan of Road.neighbour_vehicles; RoadOrder::neighbours is the
// fast path the step uses, and tests check it against this.
Neighbours neighbour_vehicles(const std::vector<Vehicle>& vehicles, int self, int lane);

// The vehicles sorted by (x, road order), kept up to date by insertion sort
// (the order barely changes between sub-steps), and each lane's share of
// them (on_lane with margin 1, in the same order). Serves neighbour queries
// and the collision sweep; valid until positions change.
class RoadOrder {
 public:
  // Re-sorts by x; then index_lanes() for neighbour queries.
  void sort(const std::vector<Vehicle>& vehicles);
  void index_lanes(const Road& road, const std::vector<Vehicle>& vehicles);
  const std::vector<int>& order() const { return order_; }  // [rank] -> vehicle id
  // Same answer as neighbour_vehicles(vehicles, self, lane).
  Neighbours neighbours(const std::vector<Vehicle>& vehicles, int self, int lane) const;

 private:
  std::vector<int> order_;
  int capacity_ = 0;            // room per lane list
  std::vector<int> lane_size_;  // [lane]
  std::vector<int> lane_ids_;   // [lane * capacity_ + k]: vehicle ids by (x, road order)
  std::vector<int> lane_slot_;  // [lane * capacity_ + vehicle id]: its position in that list, -1 if absent
};

// road.act(): every vehicle computes its command from the current state.
// REQUIRES: `order` sorted for the current positions (it is then re-indexed).
void act_all(const Road& road, std::vector<Vehicle>* vehicles, RoadOrder* order);

// Vehicle.step(dt) for every vehicle (timer first for the others).
void integrate_all(const Road& road, double dt, std::vector<Vehicle>* vehicles);

}  // namespace sarad::sim
