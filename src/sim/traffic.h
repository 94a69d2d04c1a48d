// Vehicle dynamics and driver models of highway-env (internal to sim).
//
// Kinematics (s.4), the low-level controller (s.5), the ego's meta-actions
// (s.6) and IDM + MOBIL (s.7) of spec/highway-env.md, on any road network
// (docs/spec/road-network.md s.3-4).
// Every function reproduces the upstream arithmetic in the upstream order.
#pragma once

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>
#include <vector>

#include "sim/action.h"
#include "sim/road.h"
#include "sim/road_network.h"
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
  static constexpr double kDeltaMin = 3.5, kDeltaMax = 4.5;  // DELTA_RANGE of randomize_behavior
};

// A driver class's constants (the class attributes of behavior.py that
// IDMVehicle's act reads); IdmParams are IDMVehicle's, and each other class
// overrides a few. `linear`: the LinearVehicle family's acceleration and
// steering laws instead of IDM's and the steering controller's.
struct DriverConstants {
  double acc_max = IdmParams::kAccMax;
  double comfort_acc_max = IdmParams::kComfortAccMax;
  double comfort_acc_min = IdmParams::kComfortAccMin;
  double distance_wanted = IdmParams::kDistanceWanted;
  double time_wanted = IdmParams::kTimeWanted;
  double politeness = IdmParams::kPoliteness;
  double lane_change_min_acc_gain = IdmParams::kLaneChangeMinAccGain;
  double lane_change_max_braking_imposed = IdmParams::kLaneChangeMaxBrakingImposed;
  double lane_change_delay = IdmParams::kLaneChangeDelay;
  bool linear = false;
};
inline constexpr DriverConstants kIdmVehicle{};
inline constexpr DriverConstants kLinearVehicle{.time_wanted = 2.5, .linear = true};
// AggressiveVehicle and DefensiveVehicle: their constants are the same (their
// default acceleration parameters differ)
inline constexpr DriverConstants kAggressiveOrDefensiveVehicle{
    .time_wanted = 2.5, .lane_change_min_acc_gain = 1, .linear = true};
// The IDMVehicle class constants IntersectionEnv._make_vehicles sets
// (docs/spec/intersection.md s.3), confined here to the intersection envs.
inline constexpr DriverConstants kIntersectionIdmVehicle{
    .comfort_acc_max = 6, .comfort_acc_min = -3, .distance_wanted = 7};

// Which constants the IDMVehicles among the other vehicles drive with.
enum class IdmConstants { kIdmVehicle, kIntersection };

// The class's parameters before randomize_behavior (null for kIdm): shared
// static data, so copies of them count no references.
std::shared_ptr<const LinearParameters> default_linear_parameters(DriverClass driver);
// Makes `v` a vehicle of class `driver` with the class's parameters (delta 4,
// or the LinearVehicle family's defaults); draws nothing.
void set_driver_class(DriverClass driver, Vehicle* v);
// set_driver_class, then randomize_behavior with the env's generator:
// IDMVehicle draws delta (1 double); the LinearVehicle family draws its
// acceleration (3) and steering (2) parameters, then delta (6 doubles).
void randomize_behavior(DriverClass driver, NumpyGenerator* rng, Vehicle* v);

// utils.not_zero: x, or +-0.01 when |x| <= 0.01 (a divisor kept off zero).
inline double not_zero(double x) {
  constexpr double eps = 1e-2;
  if (std::fabs(x) > eps) return x;
  return x >= 0 ? eps : -eps;
}

// MDPVehicle.DEFAULT_TARGET_SPEEDS [m/s].
inline const std::vector<double> kDefaultTargetSpeeds = {20, 25, 30};

// Every function takes the road the vehicles drive on; lanes are LaneIds of it.
// Vehicles must be located (RoadOrder::locate) for their current positions.

// At the end of its target lane a vehicle targets the next one, along its
// route if it has one (ControlledVehicle.follow_road).
// Inline: every vehicle checks it at every sub-step, and it rarely holds.
inline void follow_road(const RoadNetwork& road, Vehicle* v) {
  const Lane& target = road.lane(v->target_lane);
  const double s = v->target_lane == v->lane ? v->coordinates.s : target.longitudinal(v->position());
  if (target.after_end(s)) v->target_lane = road.next_lane(v->target_lane, v->position(), &v->route);
}

// Vehicle construction (RoadObject, ControlledVehicle): at `position` with
// `heading` [rad] and `speed` [m/s]; its lane and target lane are its closest
// lane, its target speed its speed.
Vehicle make_vehicle(const RoadNetwork& road, Vec2 position, double heading, double speed);
// Vehicle.make_on_lane (docs/spec/road-network.md s.5): an IDM vehicle at
// `s` [m] along `lane`, heading as the lane there, at `speed` [m/s], with
// its initial timer. Its lane is its closest lane, not necessarily `lane`.
Vehicle make_on_lane(const RoadNetwork& road, LaneId lane, double s, double speed);
// Obstacle construction (docs/spec/road-network.md s.9): a road object of
// 2 x 2 m at `position`, heading 0, speed 0, on its closest lane.
Vehicle make_obstacle(const RoadNetwork& road, Vec2 position);
// MDPVehicle construction from such a vehicle: the ego, its target speed
// snapped to the nearest of `target_speeds` (speed_to_index).
void make_ego(const std::vector<double>& target_speeds, Vehicle* v);
// highway-env's plain Vehicle (Vehicle::controlled false): the ego of
// ContinuousAction and DiscreteAction, from the ego a scene was made with, or
// parking's parked cars: the same position, heading and speed; no route,
// target speed 0 (what IDM's getattr(v, "target_speed", 0) reads), command 0.
void make_plain_vehicle(Vehicle* v);
// Vehicle.create_random on the road `lane` belongs to: `speed` (drawn from
// the lane's speed limit when empty), placed `spacing`-scaled ahead of the
// foremost of `vehicles` (along the lane) with one uniform draw
// (spec/highway-env.md s.3).
Vehicle create_random(const RoadNetwork& road, LaneId lane, std::optional<double> speed, double spacing,
                      const std::vector<Vehicle>& vehicles, NumpyGenerator* rng);
// IDMVehicle.randomize_behavior: an IDM exponent drawn uniform in DELTA_RANGE.
inline double random_delta(NumpyGenerator* rng) { return rng->uniform(IdmParams::kDeltaMin, IdmParams::kDeltaMax); }
// IDMVehicle's initial lane-change timer: ((x + y) pi) mod LANE_CHANGE_DELAY [s].
double initial_timer(Vec2 position);

// The ego's meta-action: updates speed index / target speed / target lane.
void apply_meta_action(const RoadNetwork& road, const std::vector<double>& target_speeds, int action, Vehicle* ego);
// speed_to_index of MDPVehicle (numpy round-half-even).
int speed_to_index(const std::vector<double>& target_speeds, double speed);

// s of `to` minus s of `from`, both on from's lane [m] (lane_distance_to).
// REQUIRES: both located (Vehicle::coordinates current).
inline double lane_distance(const RoadNetwork& road, const Vehicle& from, const Vehicle& to) {
  const double s_to = to.lane == from.lane ? to.coordinates.s : road.lane(from.lane).longitudinal(to.position());
  return s_to - from.coordinates.s;
}

// IDM acceleration of `ego` behind `front` (may be null), with `caller`'s
// exponent: free-road term minus interaction term. Returns 0 when ego is null
// or a road object.
double idm_acceleration(const RoadNetwork& road, const Vehicle& caller, const Vehicle* ego, const Vehicle* front);

// Nearest vehicles ahead (s_v >= s) and behind (s_v < s) of vehicles[self]
// on `lane`, s measured on that lane, among the vehicles on it with margin 1.
// With neighbour_vehicles_connected_lanes (`connected`), also among those on
// its connected lanes (RoadNetwork::connected_lanes), s_v then that lane's s
// plus its offset; each vehicle counts on the first of [lane, connected...]
// that holds it. Ties: the later vehicle in front, the earlier behind.
struct Neighbours {
  const Vehicle* front = nullptr;
  const Vehicle* rear = nullptr;
};
// The plain scan of Road.neighbour_vehicles; RoadOrder::neighbours and
// RoadOrder::connected_neighbours are the fast paths the step uses, and
// tests check them against this.
Neighbours neighbour_vehicles(const RoadNetwork& road, const std::vector<Vehicle>& vehicles, int self, LaneId lane,
                              bool connected = false);

// Where the vehicles are: sorted by (x, road order), kept up to date by
// insertion sort (the order barely changes between sub-steps), and each
// lane's share of them (on_lane with margin 1) sorted by (s on that lane,
// road order). Serves neighbour queries and the collision sweep; valid until
// positions change.
class RoadOrder {
 public:
  // Re-sorts, sets every vehicle's lane to its closest lane (Vehicle.on_state_update)
  // and indexes the lanes for neighbour queries: one pass over (vehicle, lane).
  void locate(const RoadNetwork& road, std::vector<Vehicle>* vehicles);
  const std::vector<int>& order() const { return order_; }  // [rank] -> vehicle id
  // Same answer as neighbour_vehicles(road, vehicles, self, lane). Inline:
  // every vehicle asks at every sub-step.
  Neighbours neighbours(const RoadNetwork& road, const std::vector<Vehicle>& vehicles, int self, LaneId lane) const;
  // Same answer as neighbour_vehicles(road, vehicles, self, lane, true).
  Neighbours connected_neighbours(const RoadNetwork& road, const std::vector<Vehicle>& vehicles, int self,
                                  LaneId lane) const;

 private:
  // Insertion sort of order_ by (x, road order).
  void sort(const std::vector<Vehicle>& vehicles);
  struct Entry {
    double s;  // [m] on the lane
    int id;    // vehicle
  };
  static bool before(const Entry& a, const Entry& b) { return a.s < b.s || (a.s == b.s && a.id < b.id); }
  // Appends vehicle k at s to the list of `lane`; returns its position there.
  int append(LaneId lane, double s, int k) {
    Entry* list = &lane_list_[static_cast<size_t>(lane) * capacity_];
    LaneTally& tally = lane_tally_[lane];
    const int slot = tally.size++;
    list[slot] = {s, k};
    if (slot > 0 && before(list[slot], list[slot - 1])) tally.sorted = false;
    return slot;
  }
  // locate's search for vehicle k, at `home` on its lane before the move but
  // not alone there: its closest lane and the lists of the lanes that hold it.
  // Out of line: few vehicles need it at a sub-step.
  [[gnu::noinline]] void locate_off_centre(const RoadNetwork& road, int k, LaneCoordinates home, Vehicle* v);
  // A road object never moves, so locate_off_centre finds it where it found
  // it last (parking's walls, which no lane holds alone, cost a search of
  // every lane): replays that answer for object k when its pose and lane are
  // still the ones found (false: search, then remember_object).
  bool replay_object(int k, Vehicle* v);
  void remember_object(int k, const Vehicle& v);
  struct PlacedObject {
    double x = 0, y = 0, heading = 0;  // the pose it was found at
    LaneId lane = -1;                  // and what was found: its closest lane,
    LaneCoordinates coordinates;       // its coordinates there
    struct Held {
      LaneId lane;
      double s;  // [m] on that lane
    };
    std::vector<Held> held;  // the lanes whose lists hold it
  };
  std::vector<int> order_;
  int capacity_ = 0;              // room per lane list
  struct LaneTally {
    int size = 0;        // entries in the lane's list
    bool sorted = true;  // they were appended by (s, road order)
  };
  std::vector<LaneTally> lane_tally_;  // [lane]
  std::vector<Entry> lane_list_;       // [lane * capacity_ + k]: by (s, road order)
  std::vector<int> home_slot_;    // [vehicle]: its position in the list of its own lane, -1 when not on it
  std::vector<PlacedObject> placed_;  // [vehicle]: the objects' last answers (unused for vehicles)
};

inline Neighbours RoadOrder::neighbours(const RoadNetwork& road, const std::vector<Vehicle>& vehicles, int self,
                                        LaneId lane) const {
  const Entry* list = &lane_list_[static_cast<size_t>(lane) * capacity_];
  const int size = lane_tally_[lane].size;
  const Vehicle& me = vehicles[self];
  const double s = me.lane == lane ? me.coordinates.s : road.lane(lane).longitudinal(me.position());
  Neighbours n;
  // at: the first entry with s_v >= s, found from self's own entry on its
  // own lane; ahead: the first such entry after any of self's
  int at = lane == me.lane ? home_slot_[self] : -1;
  int ahead;
  if (at >= 0 && (at == 0 || list[at - 1].s < s)) {
    ahead = at + 1;  // the usual case: self's entry is the first, and tied with none before it
  } else {
    if (at >= 0) {
      while (at > 0 && list[at - 1].s >= s) --at;
    } else {
      at = static_cast<int>(
          std::lower_bound(list, list + size, s, [](const Entry& e, double value) { return e.s < value; }) - list);
    }
    ahead = at;
    while (ahead < size && list[ahead].id == self) ++ahead;
  }
  // rear: the largest s_v < s, the earliest in road order among equals
  if (at > 0) {
    int r = at - 1;
    while (r > 0 && list[r - 1].s == list[r].s) --r;
    n.rear = &vehicles[list[r].id];
  }
  // front: the smallest s_v >= s (self excluded), the latest in road order among equals
  if (ahead < size) {
    const double s_front = list[ahead].s;
    int f = ahead;
    for (int k = ahead + 1; k < size && list[k].s == s_front; ++k) {
      if (list[k].id != self) f = k;
    }
    n.front = &vehicles[list[f].id];
  }
  return n;
}

// road.act(): every vehicle computes its command from the current state
// (road objects and plain Vehicles, Vehicle::controlled false: a
// ContinuousAction or DiscreteAction ego, parking's parked cars, do not
// act); `connected_lanes`: IDM and MOBIL find their neighbours with
// neighbour_vehicles_connected_lanes; `constants`: the IDM constants of the
// other vehicles.
// REQUIRES: `order` located for the current positions.
void act_all(const RoadNetwork& road, std::vector<Vehicle>* vehicles, const RoadOrder& order, bool connected_lanes,
             IdmConstants idm = IdmConstants::kIdmVehicle);

// The speeds Vehicle.clip_actions holds a vehicle within [m/s]: its
// MIN_SPEED and MAX_SPEED.
struct SpeedBounds {
  double min = kMinSpeed, max = kMaxSpeed;
};
// The ego's under action config `a`: ContinuousAction's speed_range, else Vehicle's.
inline SpeedBounds ego_speed_bounds(const ActionConfig& a) {
  return a.speed_range ? SpeedBounds{(*a.speed_range)[0], (*a.speed_range)[1]} : SpeedBounds{};
}
// Vehicle.step(dt) of one kinematic vehicle within `speeds` (integrate_all's): the
// impact it took applied, the lane left to RoadOrder::locate.
void vehicle_step(double dt, SpeedBounds speeds, Vehicle* v);

// BicycleVehicle (vehicle/dynamics.py): the ego of an action type with
// `dynamical`, its state [x, y, heading, speed, lateral_speed, yaw_rate]
// (Vehicle's x .. speed and BicycleState), a single-track model with tyre
// slip (Rajamani, Vehicle Dynamics and Control, ch. 2): mass 1 kg, both axles
// 2.5 m from the centre, yaw inertia (5^2 + 2^2) / 12 kg m^2, cornering
// friction 15 N per axle; below |speed| 1 m/s the tyre forces only damp the
// lateral speed and yaw rate.
struct BicycleDerivative {
  double x, y;           // [m/s] the world-frame velocity: R(heading) [speed, lateral_speed]
  double heading;        // [rad/s] the yaw rate
  double speed;          // [m/s^2] the command's acceleration
  double lateral_speed;  // [m/s^2]
  double yaw_rate;       // [rad/s^2]
};
// derivative_func at the state (x, y, heading, speed, `bicycle`) with the
// front wheel steered by `steering` [rad] (the rear one straight) and
// `acceleration` [m/s^2]. The world-frame velocity rounds as numpy's R @ v
// (OpenBLAS's dgemv: each row fma(R[i][0], v0, R[i][1] v1)).
BicycleDerivative bicycle_derivative(double heading, double speed, const BicycleState& bicycle, double steering,
                                     double acceleration);
// BicycleVehicle.step(dt): Vehicle.clip_actions within `speeds` (a crashed
// one steers 0 and brakes by its speed), the steering clipped to +-pi/2 and
// the yaw rate to +-2 pi rad/s, then one RK4 step of bicycle_derivative.
// An impact is not applied (BicycleVehicle.step does not); the lane is left
// to RoadOrder::locate.
void bicycle_step(double dt, SpeedBounds speeds, Vehicle* v, BicycleState* bicycle);

// Vehicle.step(dt) for every vehicle (timer first for the others; road
// objects stay), the ego (Vehicle::is_ego) within `ego_speeds`, the others
// within Vehicle's, the ego a BicycleVehicle (bicycle_step) when `bicycle`
// is not null; then RoadOrder::locate updates their lanes.
void integrate_all(double dt, SpeedBounds ego_speeds, BicycleState* bicycle, std::vector<Vehicle>* vehicles);

}  // namespace sarad::sim
