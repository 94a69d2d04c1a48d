#include "sim/traffic.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>

namespace sarad::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kMaxSteering = kPi / 3;  // [rad]
constexpr double kKpA = 1 / 0.6;          // 1 / TAU_ACC
constexpr double kKpHeading = 1 / 0.2;    // 1 / TAU_HEADING
constexpr double kKpLateral = 1 / 0.6;    // 1 / TAU_LATERAL
constexpr double kTauPursuit = 0.5 * 0.2;  // [s] 0.5 TAU_HEADING

double clip(double x, double lo, double hi) { return std::min(std::max(x, lo), hi); }

// IDMVehicle.desired_gap with projected relative speed, with class K's constants.
template <DriverConstants K = kIdmVehicle>
double desired_gap(const Vehicle& ego, const Vehicle& front) {
  constexpr double ab = -K.comfort_acc_max * K.comfort_acc_min;
  const double dv = (ego.vx() - front.vx()) * ego.cos_heading + (ego.vy() - front.vy()) * ego.sin_heading;
  return K.distance_wanted + ego.speed * K.time_wanted + ego.speed * dv / (2 * std::sqrt(ab));
}

// 3 (1 - (max(v, 0) / |v0|)^delta), v0 the target speed clipped to the speed
// limit of ego's lane [m/s^2].
template <DriverConstants K = kIdmVehicle>
double idm_free_term(const RoadNetwork& road, const Vehicle& caller, const Vehicle& ego) {
  const double v0 = clip(ego.target_speed, 0, road.lane(ego.lane).speed_limit());
  const double ratio = std::max(ego.speed, 0.0) / std::fabs(not_zero(v0));
  const double power = ratio == 1 ? 1 : std::pow(ratio, caller.delta);
  return K.comfort_acc_max * (1 - power);
}

// 3 (d* / d)^2 with d* the desired gap and d the lane distance [m/s^2].
// Inline: every NPC's IDM asks it for its leader at every sub-step.
template <DriverConstants K = kIdmVehicle>
[[gnu::always_inline]] inline double idm_interaction_term(const RoadNetwork& road, const Vehicle& ego,
                                                          const Vehicle& front) {
  const double d = lane_distance(road, ego, front);
  const double ratio = desired_gap<K>(ego, front) / not_zero(d);
  return K.comfort_acc_max * (ratio * ratio);
}

// LinearVehicle.acceleration(ego, front) with caller's parameters:
// theta . [vt, dv, dp] summed left to right (np.dot), vt = target speed -
// speed (not clipped to the speed limit), dv = min(v_front - v, 0), dp =
// min(d - d_safe, 0) with d_safe = DISTANCE_WANTED + max(v, 0) TIME_WANTED;
// 0 without ego. A road object as ego counts (its target speed is its speed, 0).
template <DriverConstants K>
double linear_acceleration(const RoadNetwork& road, const Vehicle& caller, const Vehicle* ego, const Vehicle* front) {
  double vt = 0, dv = 0, dp = 0;
  if (ego != nullptr) {
    vt = ego->target_speed - ego->speed;
    const double d_safe = K.distance_wanted + std::max(ego->speed, 0.0) * K.time_wanted;
    if (front != nullptr) {
      const double d = lane_distance(road, *ego, *front);
      dv = std::min(front->speed - ego->speed, 0.0);
      dp = std::min(d - d_safe, 0.0);
    }
  }
  const double* theta = caller.linear->acceleration;
  return theta[0] * vt + theta[1] * dv + theta[2] * dp;
}

// Class K's acceleration(ego, front) as `caller` computes it (IDM's or the linear law).
template <DriverConstants K>
double class_acceleration(const RoadNetwork& road, const Vehicle& caller, const Vehicle* ego, const Vehicle* front) {
  if constexpr (K.linear) {
    return linear_acceleration<K>(road, caller, ego, front);
  } else {
    if (ego == nullptr || ego->is_obstacle) return 0;  // (isinstance(ego_vehicle, Vehicle))
    const double free = idm_free_term<K>(road, caller, *ego);
    return front ? free - idm_interaction_term<K>(road, *ego, *front) : free;
  }
}

// x ** 2 as Python computes it for a float: libm's pow, which is not always
// x * x rounded (the compiler folds pow(x, 2.0) into x * x, so the exponent is
// hidden from it).
double python_square(double x) {
  static volatile double two = 2;
  return std::pow(x, two);
}

// steering_control off the centre line or misaligned: the full law, with r
// the lateral offset from the target lane and lane_heading its heading ahead.
[[gnu::noinline]] double steering_towards(const Vehicle& v, double r, double lane_heading) {
  const double lateral_speed_command = -kKpLateral * r;
  const double heading_command = std::asin(clip(lateral_speed_command / not_zero(v.speed), -1, 1));
  const double heading_ref = lane_heading + clip(heading_command, -kPi / 4, kPi / 4);
  const double heading_rate_command = kKpHeading * wrap_to_pi(heading_ref - v.heading);
  const double slip_angle =
      std::asin(clip(Road::kVehicleLength / 2 / not_zero(v.speed) * heading_rate_command, -1, 1));
  const double steering = std::atan(2 * std::tan(slip_angle));
  return clip(steering, -kMaxSteering, kMaxSteering);
}

// Steering command towards the centre of `target_lane` (ControlledVehicle.steering_control).
[[gnu::always_inline]] inline double steering_control(const RoadNetwork& road, const Vehicle& v, LaneId target_lane) {
  const Lane& lane = road.lane(target_lane);
  const LaneCoordinates c = target_lane == v.lane ? v.coordinates : lane.local_coordinates(v.position());
  const double lane_heading = lane.heading_at(c.s + v.speed * kTauPursuit);
  if (c.r == 0 && v.heading == lane_heading) return 0;  // on the centre line, aligned: every term is 0
  return steering_towards(v, c.r, lane_heading);
}

// LinearVehicle.steering_control: theta_s . [wrap_to_pi(psi_lane(s + v 0.1) - psi) LENGTH / v,
// -r LENGTH / v^2] (v kept off zero), unclipped.
double linear_steering(const RoadNetwork& road, const Vehicle& v, LaneId target_lane) {
  const Lane& lane = road.lane(target_lane);
  const LaneCoordinates c = target_lane == v.lane ? v.coordinates : lane.local_coordinates(v.position());
  const double lane_future_heading = lane.heading_at(c.s + v.speed * kTauPursuit);
  const double speed = not_zero(v.speed);
  const double heading_feature = wrap_to_pi(lane_future_heading - v.heading) * Road::kVehicleLength / speed;
  const double lateral_feature = -c.r * Road::kVehicleLength / python_square(speed);
  const double* theta = v.linear->steering;
  return theta[0] * heading_feature + theta[1] * lateral_feature;
}

// Acceleration command towards the target speed (ControlledVehicle.speed_control).
double speed_control(const Vehicle& v) { return kKpA * (v.target_speed - v.speed); }

// One NPC's view of the road during its act(): positions do not change while
// vehicles act, so neighbours per lane and the NPC's own free-road IDM term
// are computed once and reused by MOBIL and IDM. kConnected: the search of
// neighbour_vehicles_connected_lanes (a template argument, so that the
// plain search pays nothing for it); K: the NPC's class (the free-road term
// is IDM's only).
template <bool kConnected, DriverConstants K>
class DriverView {
 public:
  DriverView(const RoadNetwork& road, const std::vector<Vehicle>& vehicles, const RoadOrder& occupancy, int self)
      : road_(road),
        vehicles_(vehicles),
        occupancy_(occupancy),
        self_(self),
        me_(vehicles[self]),
        free_term_(K.linear ? 0 : idm_free_term<K>(road, me_, me_)) {}

  const RoadNetwork& road() const { return road_; }
  const Vehicle& me() const { return me_; }
  Neighbours neighbours(LaneId lane) {
    const int slot = lane - me_.lane + 1;  // lanes lane-1, lane, lane+1 are cached
    if (slot < 0 || slot > 2) return search(lane);
    if (!known_[slot]) {
      cache_[slot].value = search(lane);
      known_[slot] = true;
    }
    return cache_[slot].value;
  }
  // class_acceleration<K>(road, me, &me, front)
  double own_acceleration(const Vehicle* front) const {
    if constexpr (K.linear) return linear_acceleration<K>(road_, me_, &me_, front);
    return front ? free_term_ - idm_interaction_term<K>(road_, me_, *front) : free_term_;
  }

 private:
  const RoadNetwork& road_;
  const std::vector<Vehicle>& vehicles_;
  const RoadOrder& occupancy_;
  const int self_;
  const Vehicle& me_;
  Neighbours search(LaneId lane) const {
    if constexpr (kConnected) return occupancy_.connected_neighbours(road_, vehicles_, self_, lane);
    return occupancy_.neighbours(road_, vehicles_, self_, lane);
  }

  const double free_term_;
  // cache_[slot] is set once known_[slot] (left uninitialised until then:
  // every NPC makes a view at every sub-step and asks one or two lanes)
  union CachedNeighbours {
    CachedNeighbours() {}
    Neighbours value;
  };
  CachedNeighbours cache_[3];
  bool known_[3] = {false, false, false};
};

// IDMVehicle.mobil: does moving to `lane` gain enough without hurting the new follower?
template <bool kConnected, DriverConstants K>
bool mobil(DriverView<kConnected, K>* view, LaneId lane) {
  const Vehicle& me = view->me();
  const RoadNetwork& road = view->road();
  const Neighbours target = view->neighbours(lane);
  const double new_following_pred_a = class_acceleration<K>(road, me, target.rear, &me);
  if (new_following_pred_a < -K.lane_change_max_braking_imposed) return false;
  const double self_pred_a = view->own_acceleration(target.front);
  if (!me.route.empty() && me.route.front().id != LaneIndex::kAnyLane) {
    // a route still on the lane it was planned from: only towards that lane, and safely
    const int target_id = road.index(me.target_lane).id;
    const auto sign = [](int x) { return (x > 0) - (x < 0); };
    if (sign(road.index(lane).id - target_id) != sign(me.route.front().id - target_id)) return false;
    return !(self_pred_a < -K.lane_change_max_braking_imposed);
  }
  const Neighbours current = view->neighbours(me.lane);
  const double self_a = view->own_acceleration(current.front);
  double courtesy = 0;
  if constexpr (K.politeness != 0) {
    const double new_following_a = class_acceleration<K>(road, me, target.rear, target.front);
    const double old_following_a = class_acceleration<K>(road, me, current.rear, &me);
    const double old_following_pred_a = class_acceleration<K>(road, me, current.rear, current.front);
    courtesy = K.politeness *
               (new_following_pred_a - new_following_a + old_following_pred_a - old_following_a);
  }
  const double jerk = self_pred_a - self_a + courtesy;
  return !(jerk < K.lane_change_min_acc_gain);
}

// IDMVehicle.change_lane_policy, run only with enable_lane_change (tested
// on the two rare paths below, so that the common one stays as cheap).
template <bool kConnected, DriverConstants K>
void change_lane_policy(const RoadNetwork& road, std::vector<Vehicle>* vehicles, int self,
                        DriverView<kConnected, K>* view) {
  Vehicle& me = (*vehicles)[self];
  if (me.lane != me.target_lane) {
    if (!me.enable_lane_change) return;
    // abort if another vehicle is already changing into the same lane close ahead
    if (road.index(me.lane).same_road(road.index(me.target_lane))) {
      for (size_t k = 0; k < vehicles->size(); ++k) {
        const Vehicle& v = (*vehicles)[k];
        if (static_cast<int>(k) == self || !v.controlled || v.lane == me.target_lane ||
            v.target_lane != me.target_lane)
          continue;
        const double d = lane_distance(road, me, v);
        const double d_star = desired_gap<K>(me, v);
        if (0 < d && d < d_star) {
          me.target_lane = me.lane;
          break;
        }
      }
    }
    return;
  }
  if (!(K.lane_change_delay < me.timer) || !me.enable_lane_change) return;
  me.timer = 0;
  const RoadNetwork::SideLanes sides = road.side_lanes(me.lane);
  for (int k = 0; k < sides.count; ++k) {
    const LaneId side = sides.ids[k];
    if (!road.lane(side).is_reachable_from(me.position())) continue;
    if (std::fabs(me.speed) < 1) continue;
    if (mobil(view, side)) me.target_lane = side;  // no break: right wins
  }
}

// IDMVehicle.act of an NPC of class K (LinearVehicle.act's regression data
// changes no state and is not kept).
template <bool kConnected, DriverConstants K>
void act_other(const RoadNetwork& road, const RoadOrder& occupancy, std::vector<Vehicle>* vehicles, int self) {
  Vehicle& me = (*vehicles)[self];
  if (me.crashed) return;
  follow_road(road, &me);
  DriverView<kConnected, K> view(road, *vehicles, occupancy, self);
  change_lane_policy(road, vehicles, self, &view);
  const double steering =
      K.linear ? linear_steering(road, me, me.target_lane) : steering_control(road, me, me.target_lane);
  me.steering = clip(steering, -kMaxSteering, kMaxSteering);
  double a = view.own_acceleration(view.neighbours(me.lane).front);
  if (me.lane != me.target_lane) a = std::min(a, view.own_acceleration(view.neighbours(me.target_lane).front));
  me.acceleration = clip(a, -K.acc_max, K.acc_max);
}

// act_other of a LinearVehicle-family class, kept out of line so that the
// IDM path inlined into act_all stays as it was.
template <bool kConnected, DriverConstants K>
[[gnu::noinline]] void act_other_out_of_line(const RoadNetwork& road, const RoadOrder& occupancy,
                                             std::vector<Vehicle>* vehicles, int self) {
  act_other<kConnected, K>(road, occupancy, vehicles, self);
}

// act_other with the constants of `me`'s class, kIdm's being `kIdm`.
template <bool kConnected, DriverConstants kIdm>
void act_other_of_class(const RoadNetwork& road, const RoadOrder& occupancy, std::vector<Vehicle>* vehicles,
                        int self) {
  switch ((*vehicles)[self].driver) {
    case DriverClass::kIdm:
      return act_other<kConnected, kIdm>(road, occupancy, vehicles, self);
    case DriverClass::kLinear:
      return act_other_out_of_line<kConnected, kLinearVehicle>(road, occupancy, vehicles, self);
    case DriverClass::kAggressive:
    case DriverClass::kDefensive:
      return act_other_out_of_line<kConnected, kAggressiveOrDefensiveVehicle>(road, occupancy, vehicles, self);
  }
}

// Vehicle.clip_actions: a crashed vehicle brakes to a stop, the speed held within `speeds`.
[[gnu::always_inline]] inline void clip_actions(SpeedBounds speeds, Vehicle* v) {
  if (v->crashed) {
    v->steering = 0;
    v->acceleration = -1.0 * v->speed;
  }
  if (v->speed > speeds.max) {
    v->acceleration = std::min(v->acceleration, 1.0 * (speeds.max - v->speed));
  } else if (v->speed < speeds.min) {
    v->acceleration = std::max(v->acceleration, 1.0 * (speeds.min - v->speed));
  }
}

// Vehicle.step(dt).
// Inline: Vehicle's own bounds are then constants.
[[gnu::always_inline]] inline void integrate(double dt, SpeedBounds speeds, Vehicle* v) {
  if (!v->is_ego) v->timer += dt;
  clip_actions(speeds, v);
  if (v->steering == 0) {
    // beta = 0 exactly: cos/sin(heading + beta) are the cached ones, heading is unchanged
    v->x += v->speed * v->cos_heading * dt;
    v->y += v->speed * v->sin_heading * dt;
  } else {
    const double beta = std::atan(0.5 * std::tan(v->steering));
    v->x += v->speed * std::cos(v->heading + beta) * dt;
    v->y += v->speed * std::sin(v->heading + beta) * dt;
    v->heading += v->speed * std::sin(beta) / (Road::kVehicleLength / 2) * dt;
    v->cos_heading = std::cos(v->heading);
    v->sin_heading = std::sin(v->heading);
  }
  if (v->has_impact) {
    v->x += v->impact_x;
    v->y += v->impact_y;
    v->crashed = true;
    v->has_impact = false;
  }
  v->speed += v->acceleration * dt;
}


}  // namespace



Vehicle make_vehicle(const RoadNetwork& road, Vec2 position, double heading, double speed) {
  Vehicle v;
  v.x = position.x;
  v.y = position.y;
  v.heading = heading;
  v.cos_heading = std::cos(heading);
  v.sin_heading = std::sin(heading);
  v.speed = speed;
  v.lane = road.closest_lane(v.position(), heading);
  v.target_lane = v.lane;
  v.target_speed = speed;
  return v;
}

Vehicle make_on_lane(const RoadNetwork& road, LaneId lane, double s, double speed) {
  const Lane& l = road.lane(lane);
  const Vec2 position = l.position(s, 0);
  Vehicle v = make_vehicle(road, position, l.heading_at(s), speed);
  v.timer = initial_timer(position);
  return v;
}

Vehicle make_obstacle(const RoadNetwork& road, Vec2 position) {
  Vehicle v = make_vehicle(road, position, 0, 0);
  v.is_obstacle = true;
  v.length = v.width = kObstacleSize;
  return v;
}

void make_ego(const std::vector<double>& target_speeds, Vehicle* v) {
  v->is_ego = true;
  v->speed_index = speed_to_index(target_speeds, v->target_speed);
  v->target_speed = target_speeds[v->speed_index];
}

void make_plain_vehicle(Vehicle* v) {
  v->controlled = false;
  v->route.clear();
  v->target_speed = 0;
  v->speed_index = 0;
  v->target_lane = v->lane;
  v->steering = 0;
  v->acceleration = 0;
}

namespace {

// LinearVehicle's class attributes (behavior.py): its parameters, and the
// ranges randomize_behavior draws them from (0.5 to 1.5 times its own
// acceleration parameters, +-[0.07, 1.5] about its steering ones), which
// AggressiveVehicle and DefensiveVehicle inherit.
constexpr double kLinearAcceleration[3] = {0.3, 0.3, 2.0};
constexpr double kLinearSteering[2] = {kKpHeading, kKpHeading * kKpLateral};
constexpr double kSteeringSpread[2] = {0.07, 1.5};
// AggressiveVehicle's and DefensiveVehicle's acceleration parameters from
// MERGE_ACC_GAIN (0.8, 1.2), MERGE_VEL_RATIO 0.75 and MERGE_TARGET_VEL 30.
constexpr LinearParameters merge_parameters(double merge_acc_gain, double distance_parameter) {
  return {{merge_acc_gain / ((1 - 0.75) * 30), merge_acc_gain / (0.75 * 30), distance_parameter},
          {kLinearSteering[0], kLinearSteering[1]}};
}
constexpr LinearParameters kLinearDefaults = {{kLinearAcceleration[0], kLinearAcceleration[1], kLinearAcceleration[2]},
                                              {kLinearSteering[0], kLinearSteering[1]}};
constexpr LinearParameters kAggressiveDefaults = merge_parameters(0.8, 0.5);
constexpr LinearParameters kDefensiveDefaults = merge_parameters(1.2, 2.0);

}  // namespace

std::shared_ptr<const LinearParameters> default_linear_parameters(DriverClass driver) {
  const LinearParameters* defaults = nullptr;
  switch (driver) {
    case DriverClass::kIdm:
      return nullptr;
    case DriverClass::kLinear:
      defaults = &kLinearDefaults;
      break;
    case DriverClass::kAggressive:
      defaults = &kAggressiveDefaults;
      break;
    case DriverClass::kDefensive:
      defaults = &kDefensiveDefaults;
      break;
  }
  return std::shared_ptr<const LinearParameters>(std::shared_ptr<const LinearParameters>(), defaults);  // not owned
}

void set_driver_class(DriverClass driver, Vehicle* v) {
  v->driver = driver;
  v->linear = default_linear_parameters(driver);
  v->delta = 4;
}

void randomize_behavior(DriverClass driver, NumpyGenerator* rng, Vehicle* v) {
  set_driver_class(driver, v);
  if (driver != DriverClass::kIdm) {
    LinearParameters drawn;
    for (int i = 0; i < 3; ++i) {
      const double low = 0.5 * kLinearAcceleration[i], high = 1.5 * kLinearAcceleration[i];
      drawn.acceleration[i] = low + rng->uniform(0.0, 1.0) * (high - low);
    }
    for (int i = 0; i < 2; ++i) {
      const double low = kLinearSteering[i] - kSteeringSpread[i], high = kLinearSteering[i] + kSteeringSpread[i];
      drawn.steering[i] = low + rng->uniform(0.0, 1.0) * (high - low);
    }
    v->linear = std::make_shared<const LinearParameters>(drawn);
  }
  v->delta = random_delta(rng);
}

double initial_timer(Vec2 position) {
  const double m = std::fmod((position.x + position.y) * kPi, IdmParams::kLaneChangeDelay);
  return m < 0 ? m + IdmParams::kLaneChangeDelay : m;
}

int speed_to_index(const std::vector<double>& target_speeds, double speed) {
  const double lo = target_speeds.front(), hi = target_speeds.back();
  const double x = (speed - lo) / (hi - lo);
  const double index = std::nearbyint(x * static_cast<double>(target_speeds.size() - 1));
  return static_cast<int>(clip(index, 0, static_cast<double>(target_speeds.size() - 1)));
}

void apply_meta_action(const RoadNetwork& road, const std::vector<double>& target_speeds, int action, Vehicle* ego) {
  follow_road(road, ego);
  const int top = static_cast<int>(target_speeds.size()) - 1;
  switch (action) {
    case 3:  // FASTER
    case 4:  // SLOWER
      ego->speed_index = std::clamp(speed_to_index(target_speeds, ego->speed) + (action == 3 ? 1 : -1), 0, top);
      ego->target_speed = target_speeds[ego->speed_index];
      break;
    case 0:  // LANE_LEFT
    case 2: {  // LANE_RIGHT
      const LaneId first = road.first_on_road(ego->target_lane);
      const int id = road.index(ego->target_lane).id + (action == 2 ? 1 : -1);
      const LaneId candidate = first + std::clamp(id, 0, road.lanes_on_road(ego->target_lane) - 1);
      if (road.lane(candidate).is_reachable_from(ego->position())) ego->target_lane = candidate;
      break;
    }
    default:  // IDLE
      break;
  }
}



double idm_acceleration(const RoadNetwork& road, const Vehicle& caller, const Vehicle* ego, const Vehicle* front) {
  return class_acceleration<kIdmVehicle>(road, caller, ego, front);
}

Neighbours neighbour_vehicles(const RoadNetwork& road, const std::vector<Vehicle>& vehicles, int self, LaneId lane,
                              bool connected) {
  const Lane& l = road.lane(lane);
  const double s = l.local_coordinates(vehicles[self].position()).s;
  std::vector<RoadNetwork::ConnectedLane> search = {{lane, 0}};
  if (connected) {
    const std::vector<RoadNetwork::ConnectedLane>& more = road.connected_lanes(lane);
    search.insert(search.end(), more.begin(), more.end());
  }
  Neighbours n;
  double s_front = 0, s_rear = 0;
  for (size_t k = 0; k < vehicles.size(); ++k) {
    if (static_cast<int>(k) == self) continue;
    const Vehicle& v = vehicles[k];
    for (const RoadNetwork::ConnectedLane& at : search) {
      const Lane& on = road.lane(at.id);
      const LaneCoordinates c = on.local_coordinates(v.position());
      if (!on.on_lane(c, RoadNetwork::kNeighbourMargin)) continue;
      const double s_v = c.s + at.offset;
      if (s <= s_v && (n.front == nullptr || s_v <= s_front)) {  // ties: the later vehicle
        s_front = s_v;
        n.front = &v;
      }
      if (s_v < s && (n.rear == nullptr || s_v > s_rear)) {  // ties: the earlier vehicle
        s_rear = s_v;
        n.rear = &v;
      }
      break;  // the first lane holding it
    }
  }
  return n;
}

Neighbours RoadOrder::connected_neighbours(const RoadNetwork& road, const std::vector<Vehicle>& vehicles, int self,
                                           LaneId lane) const {
  const Vehicle& me = vehicles[self];
  const double s = me.lane == lane ? me.coordinates.s : road.lane(lane).longitudinal(me.position());
  const std::vector<RoadNetwork::ConnectedLane>& connected = road.connected_lanes(lane);
  const int searched = 1 + static_cast<int>(connected.size());
  auto search_lane = [&](int k) { return k == 0 ? lane : connected[k - 1].id; };
  // vehicle id counts on an earlier search lane than k (which then holds it)
  auto held_before = [&](int k, int id) {
    const Vec2 p = vehicles[id].position();
    for (int j = 0; j < k; ++j) {
      const Lane& on = road.lane(search_lane(j));
      if (on.on_lane(on.local_coordinates(p), RoadNetwork::kNeighbourMargin)) return true;
    }
    return false;
  };
  Neighbours n;
  double s_front = 0, s_rear = 0;
  int front_id = -1, rear_id = -1;
  for (int k = 0; k < searched; ++k) {
    const LaneId at = search_lane(k);
    const double offset = k == 0 ? 0 : connected[k - 1].offset;
    const Entry* list = &lane_list_[static_cast<size_t>(at) * capacity_];
    const int size = lane_tally_[at].size;
    // s_v + offset is monotone in s_v: the entries with s_v + offset >= s follow the others
    const int first_ahead = static_cast<int>(
        std::lower_bound(list, list + size, s, [&](const Entry& e, double value) { return e.s + offset < value; }) -
        list);
    // front: the smallest s_v >= s, the latest vehicle among equals
    for (int i = first_ahead; i < size; ++i) {
      const double s_v = list[i].s + offset;
      const int id = list[i].id;
      if (front_id >= 0 && s_v > s_front) break;
      if (id == self || (k > 0 && held_before(k, id))) continue;
      if (front_id < 0 || s_v < s_front || id > front_id) {
        s_front = s_v;
        front_id = id;
      }
    }
    // rear: the largest s_v < s, the earliest vehicle among equals
    for (int i = first_ahead - 1; i >= 0; --i) {
      const double s_v = list[i].s + offset;
      const int id = list[i].id;
      if (rear_id >= 0 && s_v < s_rear) break;
      if (id == self || (k > 0 && held_before(k, id))) continue;
      if (rear_id < 0 || s_v > s_rear || id < rear_id) {
        s_rear = s_v;
        rear_id = id;
      }
    }
  }
  if (front_id >= 0) n.front = &vehicles[front_id];
  if (rear_id >= 0) n.rear = &vehicles[rear_id];
  return n;
}

void RoadOrder::sort(const std::vector<Vehicle>& vehicles) {
  auto before = [&](int a, int b) { return vehicles[a].x < vehicles[b].x || (vehicles[a].x == vehicles[b].x && a < b); };
  for (int k = 1; k < static_cast<int>(order_.size()); ++k) {
    const int item = order_[k];
    int at = k;
    for (; at > 0 && before(item, order_[at - 1]); --at) order_[at] = order_[at - 1];
    order_[at] = item;
  }
}

void RoadOrder::locate_off_centre(const RoadNetwork& road, int k, LaneCoordinates home, Vehicle* v) {
  if (v->is_obstacle && replay_object(k, v)) return;
  // The lane before the move is usually still the closest: its distance
  // bounds the search, which stops at the lanes provably farther away than
  // it and out of on_lane's reach (|r| <= width/2 + 1).
  const LaneId before_move = v->lane;
  const Lane& home_lane = road.lane(before_move);
  const bool within_home = 0 <= home.s && home.s <= home_lane.length();
  const double on_lane_reach = road.max_lane_width() / 2 + RoadNetwork::kNeighbourMargin;
  const Vec2 p = v->position();
  const double home_distance = home_lane.distance_with_heading(home, v->heading);
  // home first: the first minimum in graph order, as RoadNetwork::closest_lane
  double closest = home_distance;
  LaneId closest_id = before_move;
  LaneCoordinates closest_coordinates = home;
  home_slot_[k] = home_lane.on_lane(home, RoadNetwork::kNeighbourMargin) ? append(before_move, home.s, k) : -1;
  // lane `id` (not home): listed if it holds the vehicle, the closest if it is
  auto consider = [&](LaneId id) {
    const Lane& lane = road.lane(id);
    // a circular lane's |r| (a lower bound of its distance) beyond on_lane's reach and the closest so far
    if (lane.shape() == Lane::Shape::kCircular) {
      const double offset = lane.circular_offset(p);
      if (offset > on_lane_reach && offset > closest) return;
    }
    const LaneCoordinates c = lane.local_coordinates(p);
    const double d = lane.distance_with_heading(c, v->heading);
    const int slot = lane.on_lane(c, RoadNetwork::kNeighbourMargin) ? append(id, c.s, k) : -1;
    if (d < closest || (d == closest && id < closest_id)) {
      closest = d;
      closest_id = id;
      closest_coordinates = c;
      home_slot_[k] = slot;
    }
  };
  const RoadNetwork::StretchLane *near_begin, *near_end;
  const double abs_r = std::fabs(home.r);
  if (within_home && road.lane_stretches().near(before_move, home.s, abs_r, &near_begin, &near_end)) {
    // near its lane's centre line: the lanes near this stretch that may matter
    for (const RoadNetwork::StretchLane* near = near_begin; near != near_end; ++near) {
      if (near->may_matter(abs_r, home_distance)) consider(near->id);
    }
  } else {
    const std::vector<RoadNetwork::NearbyLane>& nearby = road.lanes_near(before_move);  // home first
    const double reach = std::max(home_distance, on_lane_reach) + abs_r;
    // a lane farther than this is neither closer than home nor holds the
    // vehicle within on_lane's margin (|r| <= width/2 + 1, 5 m past either end)
    const double distance_reach = std::max(home_distance, on_lane_reach + Lane::kVehicleLength);
    for (size_t i = 1; i < nearby.size(); ++i) {
      const RoadNetwork::NearbyLane& near = nearby[i];
      if (near.gap > reach) break;
      // lanes not parallel to home (gap 0): bounded by their disks
      if (near.gap == 0 && road.distance_lower_bound(near.id, p) > distance_reach) continue;
      consider(near.id);
    }
  }
  v->lane = closest_id;
  v->coordinates = closest_coordinates;
  if (v->is_obstacle) remember_object(k, *v);
}

bool RoadOrder::replay_object(int k, Vehicle* v) {
  if (k >= static_cast<int>(placed_.size())) return false;
  const PlacedObject& placed = placed_[k];
  if (placed.lane != v->lane || placed.x != v->x || placed.y != v->y || placed.heading != v->heading) return false;
  v->coordinates = placed.coordinates;
  home_slot_[k] = -1;
  for (const PlacedObject::Held& held : placed.held) {
    const int slot = append(held.lane, held.s, k);
    if (held.lane == v->lane) home_slot_[k] = slot;
  }
  return true;
}

void RoadOrder::remember_object(int k, const Vehicle& v) {
  if (k >= static_cast<int>(placed_.size())) placed_.resize(k + 1);
  PlacedObject& placed = placed_[k];
  placed.x = v.x;
  placed.y = v.y;
  placed.heading = v.heading;
  placed.lane = v.lane;
  placed.coordinates = v.coordinates;
  placed.held.clear();
  for (LaneId id = 0; id < static_cast<LaneId>(lane_tally_.size()); ++id) {
    const Entry* list = &lane_list_[static_cast<size_t>(id) * capacity_];
    for (int i = 0; i < lane_tally_[id].size; ++i) {
      if (list[i].id == k) placed.held.push_back({id, list[i].s});
    }
  }
}

void RoadOrder::locate(const RoadNetwork& road, std::vector<Vehicle>* vehicles) {
  const int n = static_cast<int>(vehicles->size());
  if (static_cast<int>(order_.size()) != n) {
    order_.resize(n);
    for (int k = 0; k < n; ++k) order_[k] = k;
  }
  const int lanes = road.lane_count();
  if (capacity_ < n || static_cast<int>(lane_tally_.size()) != lanes) {
    capacity_ = n;
    lane_list_.assign(static_cast<size_t>(lanes) * n, Entry{0, 0});
    lane_tally_.resize(lanes);
  }
  for (LaneTally& tally : lane_tally_) tally = LaneTally{};
  home_slot_.resize(n);  // every vehicle's is set below
  // Vehicles in the last pass's x order, which barely changes: on lanes
  // along +x (the highway's) the lists come out sorted by s already and only
  // the others need the insertion sort below, and order_ needs sorting only
  // when this pass finds it out of order.
  bool in_order = true;
  double x_last = -std::numeric_limits<double>::infinity();
  int k_last = -1;
  for (const int k : order_) {
    Vehicle& v = (*vehicles)[k];
    if (v.x < x_last || (v.x == x_last && k < k_last)) in_order = false;
    x_last = v.x;
    k_last = k;
    const Lane& home_lane = road.lane(v.lane);
    const LaneCoordinates home = home_lane.local_coordinates(v.position());
    // Alone on its lane (the lane before the move): that lane stays the
    // closest and holds it (on_lane with the margin), no other lane does.
    if (std::fabs(home.r) < road.sole_lane_radius(v.lane) && 0 <= home.s && home.s <= home_lane.length()) {
      v.coordinates = home;
      home_slot_[k] = append(v.lane, home.s, k);
    } else {
      locate_off_centre(road, k, home, &v);
    }
  }
  for (LaneId id = 0; id < lanes; ++id) {
    const LaneTally& tally = lane_tally_[id];
    if (tally.sorted) continue;
    Entry* list = &lane_list_[static_cast<size_t>(id) * capacity_];
    for (int k = 1; k < tally.size; ++k) {
      const Entry item = list[k];
      int at = k;
      for (; at > 0 && before(item, list[at - 1]); --at) list[at] = list[at - 1];
      list[at] = item;
    }
    for (int k = 0; k < tally.size; ++k) {
      if ((*vehicles)[list[k].id].lane == id) home_slot_[list[k].id] = k;
    }
  }
  if (!in_order) sort(*vehicles);
}

namespace {

// kIdm: the constants of the IDMVehicles among the other vehicles.
template <bool kConnected, DriverConstants kIdm>
void act_all_with(const RoadNetwork& road, std::vector<Vehicle>* vehicles, const RoadOrder& order) {
  const int n = static_cast<int>(vehicles->size());  // acting adds or removes none
  for (int k = 0; k < n; ++k) {
    Vehicle& v = (*vehicles)[k];
    if (v.is_obstacle) break;  // objects come last and never act
    if (!v.controlled) continue;  // Vehicle.act(None): the command its action set (or none: 0, 0) stays
    if (v.is_ego) {
      follow_road(road, &v);
      v.steering = clip(steering_control(road, v, v.target_lane), -kMaxSteering, kMaxSteering);
      v.acceleration = speed_control(v);
    } else {
      act_other_of_class<kConnected, kIdm>(road, order, vehicles, static_cast<int>(k));
    }
  }
}

}  // namespace

void act_all(const RoadNetwork& road, std::vector<Vehicle>* vehicles, const RoadOrder& order, bool connected_lanes,
             IdmConstants idm) {
  if (idm == IdmConstants::kIntersection) {
    if (connected_lanes) {
      act_all_with<true, kIntersectionIdmVehicle>(road, vehicles, order);
    } else {
      act_all_with<false, kIntersectionIdmVehicle>(road, vehicles, order);
    }
  } else if (connected_lanes) {
    act_all_with<true, kIdmVehicle>(road, vehicles, order);
  } else {
    act_all_with<false, kIdmVehicle>(road, vehicles, order);
  }
}

namespace {

// kEgoBounds: the ego has speed bounds of its own (a template argument, so
// that the usual case pays nothing for them).
template <bool kEgoOwnRules>
void integrate_all_with(double dt, SpeedBounds ego_speeds, BicycleState* bicycle, std::vector<Vehicle>* vehicles) {
  const size_t n = vehicles->size();
  for (size_t k = 0; k < n; ++k) {
    Vehicle& v = (*vehicles)[k];
    if (v.is_obstacle) break;  // objects come last and never move
    if (kEgoOwnRules && v.is_ego && bicycle) {
      bicycle_step(dt, ego_speeds, &v, bicycle);
    } else {
      integrate(dt, kEgoOwnRules && v.is_ego ? ego_speeds : SpeedBounds{}, &v);
    }
  }
}

}  // namespace

BicycleDerivative bicycle_derivative(double heading, double speed, const BicycleState& bicycle, double steering,
                                     double acceleration) {
  // BicycleVehicle's constants, as the class computes them
  constexpr double kMass = 1;                                      // [kg]
  constexpr double kLengthA = 5.0 / 2, kLengthB = 5.0 / 2;         // [m] Vehicle.LENGTH / 2
  constexpr double kInertiaZ = 1.0 / 12 * kMass * (5.0 * 5.0 + 2.0 * 2.0);  // [kg m^2]
  constexpr double kFrictionFront = 15.0 * kMass, kFrictionRear = 15.0 * kMass;  // [N]
  const double lateral_speed = bicycle.lateral_speed, yaw_rate = bicycle.yaw_rate;
  const double delta_f = steering, delta_r = 0;
  const double theta_vf = std::atan2(lateral_speed + kLengthA * yaw_rate, speed);
  const double theta_vr = std::atan2(lateral_speed - kLengthB * yaw_rate, speed);
  double f_yf = 2 * kFrictionFront * (delta_f - theta_vf);
  double f_yr = 2 * kFrictionRear * (delta_r - theta_vr);
  if (std::fabs(speed) < 1) {  // low speed: damping of the lateral speed and yaw rate
    f_yf = -kMass * lateral_speed - kInertiaZ / kLengthA * yaw_rate;
    f_yr = -kMass * lateral_speed + kInertiaZ / kLengthA * yaw_rate;
  }
  const double d_lateral_speed = 1 / kMass * (f_yf + f_yr) - yaw_rate * speed;
  const double d_yaw_rate = 1 / kInertiaZ * (kLengthA * f_yf - kLengthB * f_yr);
  const double c = std::cos(heading), s = std::sin(heading);
  return {std::fma(c, speed, -s * lateral_speed), std::fma(s, speed, c * lateral_speed), yaw_rate, acceleration,
          d_lateral_speed, d_yaw_rate};
}

void bicycle_step(double dt, SpeedBounds speeds, Vehicle* v, BicycleState* bicycle) {
  constexpr double kPi = 3.14159265358979323846;
  constexpr double kMaxAngularSpeed = 2 * kPi;  // [rad/s]
  // clip_actions: Vehicle's, then the linearisation's bounds
  clip_actions(speeds, v);
  v->steering = std::min(std::max(v->steering, -kPi / 2), kPi / 2);
  bicycle->yaw_rate = std::min(std::max(bicycle->yaw_rate, -kMaxAngularSpeed), kMaxAngularSpeed);
  // rk4 over the state column [x, y, heading, speed, lateral_speed, yaw_rate], numpy's elementwise order
  using State = std::array<double, 6>;
  const State s0 = {v->x, v->y, v->heading, v->speed, bicycle->lateral_speed, bicycle->yaw_rate};
  auto f = [&](const State& s) {
    const BicycleDerivative d = bicycle_derivative(s[2], s[3], {s[4], s[5]}, v->steering, v->acceleration);
    return State{d.x, d.y, d.heading, d.speed, d.lateral_speed, d.yaw_rate};
  };
  auto along = [&](const State& d, double h) {  // state + d * h
    State out;
    for (int i = 0; i < 6; ++i) out[i] = s0[i] + d[i] * h;
    return out;
  };
  const State f1 = f(s0);
  const State f2 = f(along(f1, dt / 2));
  const State f3 = f(along(f2, dt / 2));
  const State f4 = f(along(f3, dt));
  State s1;
  for (int i = 0; i < 6; ++i) s1[i] = s0[i] + dt / 6 * (f1[i] + 2 * f2[i] + 2 * f3[i] + f4[i]);
  v->x = s1[0], v->y = s1[1], v->heading = s1[2], v->speed = s1[3];
  bicycle->lateral_speed = s1[4], bicycle->yaw_rate = s1[5];
  v->cos_heading = std::cos(v->heading);
  v->sin_heading = std::sin(v->heading);
}

void vehicle_step(double dt, SpeedBounds speeds, Vehicle* v) { integrate(dt, speeds, v); }

void integrate_all(double dt, SpeedBounds ego_speeds, BicycleState* bicycle, std::vector<Vehicle>* vehicles) {
  if (!bicycle && ego_speeds.min == kMinSpeed && ego_speeds.max == kMaxSpeed) {
    integrate_all_with<false>(dt, ego_speeds, bicycle, vehicles);
  } else {
    integrate_all_with<true>(dt, ego_speeds, bicycle, vehicles);
  }
}

Vehicle create_random(const RoadNetwork& road, LaneId lane, std::optional<double> speed, double spacing,
                      const std::vector<Vehicle>& vehicles, NumpyGenerator* rng) {
  const Lane& l = road.lane(lane);
  if (!speed) speed = rng->uniform(0.7 * l.speed_limit(), 0.8 * l.speed_limit());
  const double offset = spacing * (12 + 1.0 * *speed) * std::exp(-5.0 / 40 * road.lanes_on_road(lane));
  double x0 = 3 * offset;
  if (!vehicles.empty()) {
    x0 = l.local_coordinates(vehicles.front().position()).s;
    for (const Vehicle& v : vehicles) x0 = std::max(x0, l.local_coordinates(v.position()).s);
  }
  x0 += offset * rng->uniform(0.9, 1.1);
  const Vec2 p = l.position(x0, 0);
  return make_vehicle(road, p, l.heading_at(x0), *speed);
}

}  // namespace sarad::sim
