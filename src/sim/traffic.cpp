#include "sim/traffic.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sarad::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kMaxSteering = kPi / 3;  // [rad]
constexpr double kKpA = 1 / 0.6;          // 1 / TAU_ACC
constexpr double kKpHeading = 1 / 0.2;    // 1 / TAU_HEADING
constexpr double kKpLateral = 1 / 0.6;    // 1 / TAU_LATERAL

// utils.not_zero
double not_zero(double x) {
  constexpr double eps = 1e-2;
  if (std::fabs(x) > eps) return x;
  return x >= 0 ? eps : -eps;
}

// Python's float modulo: the result takes the divisor's sign.
double python_mod(double a, double b) {
  if (0 <= a && a < b) return a;  // what fmod returns, without the call
  double m = std::fmod(a, b);
  if (m != 0) {
    if ((b < 0) != (m < 0)) m += b;
  } else {
    m = std::copysign(0.0, b);
  }
  return m;
}

double clip(double x, double lo, double hi) { return std::min(std::max(x, lo), hi); }

// IDMVehicle.desired_gap with projected relative speed.
double desired_gap(const Vehicle& ego, const Vehicle& front) {
  constexpr double ab = -IdmParams::kComfortAccMax * IdmParams::kComfortAccMin;
  const double dv = (ego.vx() - front.vx()) * ego.cos_heading + (ego.vy() - front.vy()) * ego.sin_heading;
  return IdmParams::kDistanceWanted + ego.speed * IdmParams::kTimeWanted +
         ego.speed * dv / (2 * std::sqrt(ab));
}

// One NPC's view of the road during its act(): positions do not change while
// vehicles act, so neighbours per lane and the NPC's own free-road IDM term
// are computed once and reused by MOBIL and IDM.
class DriverView {
 public:
  DriverView(const std::vector<Vehicle>& vehicles, const RoadOrder& occupancy, int self)
      : vehicles_(vehicles),
        occupancy_(occupancy),
        self_(self),
        me_(vehicles[self]),
        free_term_(idm_free_term(me_, me_)) {}

  const Vehicle& me() const { return me_; }
  const Neighbours& neighbours(int lane) {
    const int slot = lane - me_.lane + 1;  // lanes lane-1, lane, lane+1 are cached
    if (slot < 0 || slot > 2) {
      extra_ = occupancy_.neighbours(vehicles_, self_, lane);
      return extra_;
    }
    if (!known_[slot]) {
      cache_[slot] = occupancy_.neighbours(vehicles_, self_, lane);
      known_[slot] = true;
    }
    return cache_[slot];
  }
  // idm_acceleration(me, &me, front)
  double own_acceleration(const Vehicle* front) const {
    return front ? free_term_ - idm_interaction_term(me_, *front) : free_term_;
  }

 private:
  const std::vector<Vehicle>& vehicles_;
  const RoadOrder& occupancy_;
  const int self_;
  const Vehicle& me_;
  const double free_term_;
  Neighbours cache_[3];
  bool known_[3] = {false, false, false};
  Neighbours extra_;
};

// IDMVehicle.mobil: does moving to `lane` gain enough without hurting the new follower?
bool mobil(DriverView* view, int lane) {
  const Vehicle& me = view->me();
  const Neighbours target = view->neighbours(lane);
  const double new_following_pred_a = idm_acceleration(me, target.rear, &me);
  if (new_following_pred_a < -IdmParams::kLaneChangeMaxBrakingImposed) return false;
  const Neighbours current = view->neighbours(me.lane);
  const double self_pred_a = view->own_acceleration(target.front);
  const double self_a = view->own_acceleration(current.front);
  double courtesy = 0;
  if (IdmParams::kPoliteness != 0) {
    const double new_following_a = idm_acceleration(me, target.rear, target.front);
    const double old_following_a = idm_acceleration(me, current.rear, &me);
    const double old_following_pred_a = idm_acceleration(me, current.rear, current.front);
    courtesy = IdmParams::kPoliteness *
               (new_following_pred_a - new_following_a + old_following_pred_a - old_following_a);
  }
  const double jerk = self_pred_a - self_a + courtesy;
  return !(jerk < IdmParams::kLaneChangeMinAccGain);
}

// IDMVehicle.change_lane_policy.
void change_lane_policy(const Road& road, std::vector<Vehicle>* vehicles, int self, DriverView* view) {
  Vehicle& me = (*vehicles)[self];
  if (me.lane != me.target_lane) {
    // abort if another vehicle is already changing into the same lane close ahead
    for (size_t k = 0; k < vehicles->size(); ++k) {
      const Vehicle& v = (*vehicles)[k];
      if (static_cast<int>(k) == self || v.lane == me.target_lane || v.target_lane != me.target_lane) continue;
      const double d = v.x - me.x;
      const double d_star = desired_gap(me, v);
      if (0 < d && d < d_star) {
        me.target_lane = me.lane;
        break;
      }
    }
    return;
  }
  if (!(IdmParams::kLaneChangeDelay < me.timer)) return;
  me.timer = 0;
  for (int side : {me.lane - 1, me.lane + 1}) {
    if (side < 0 || side >= road.lanes) continue;
    if (!Road::reachable(me.x, me.y - Road::lane_centre(side))) continue;
    if (std::fabs(me.speed) < 1) continue;
    if (mobil(view, side)) me.target_lane = side;  // no break: right wins
  }
}

void act_other(const Road& road, const RoadOrder& occupancy, std::vector<Vehicle>* vehicles, int self) {
  Vehicle& me = (*vehicles)[self];
  if (me.crashed) return;
  DriverView view(*vehicles, occupancy, self);
  change_lane_policy(road, vehicles, self, &view);
  me.steering = clip(steering_control(me, me.target_lane), -kMaxSteering, kMaxSteering);
  double a = view.own_acceleration(view.neighbours(me.lane).front);
  if (me.lane != me.target_lane) a = std::min(a, view.own_acceleration(view.neighbours(me.target_lane).front));
  me.acceleration = clip(a, -IdmParams::kAccMax, IdmParams::kAccMax);
}

// Vehicle.step(dt).
void integrate(const Road& road, double dt, Vehicle* v) {
  if (!v->is_ego) v->timer += dt;
  // clip_actions
  if (v->crashed) {
    v->steering = 0;
    v->acceleration = -1.0 * v->speed;
  }
  if (v->speed > kMaxSpeed) {
    v->acceleration = std::min(v->acceleration, 1.0 * (kMaxSpeed - v->speed));
  } else if (v->speed < kMinSpeed) {
    v->acceleration = std::max(v->acceleration, 1.0 * (kMinSpeed - v->speed));
  }
  const double y_before = v->y;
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
  if (v->y != y_before) v->lane = road.closest_lane(v->y);
}

}  // namespace

double wrap_to_pi(double x) { return python_mod(x + kPi, 2 * kPi) - kPi; }

namespace {

// steering_control off the centre line or misaligned: the full law.
[[gnu::noinline]] double steering_towards(const Vehicle& v, double r) {
  const double lateral_speed_command = -kKpLateral * r;
  const double heading_command = std::asin(clip(lateral_speed_command / not_zero(v.speed), -1, 1));
  const double heading_ref = 0 + clip(heading_command, -kPi / 4, kPi / 4);
  const double heading_rate_command = kKpHeading * wrap_to_pi(heading_ref - v.heading);
  const double slip_angle =
      std::asin(clip(Road::kVehicleLength / 2 / not_zero(v.speed) * heading_rate_command, -1, 1));
  const double steering = std::atan(2 * std::tan(slip_angle));
  return clip(steering, -kMaxSteering, kMaxSteering);
}

}  // namespace

double steering_control(const Vehicle& v, int target_lane) {
  const double r = v.y - Road::lane_centre(target_lane);
  if (r == 0 && v.heading == 0) return 0;  // on the centre line, aligned: every term is 0
  return steering_towards(v, r);
}

double speed_control(const Vehicle& v) { return kKpA * (v.target_speed - v.speed); }

int speed_to_index(const std::vector<double>& target_speeds, double speed) {
  const double lo = target_speeds.front(), hi = target_speeds.back();
  const double x = (speed - lo) / (hi - lo);
  const double index = std::nearbyint(x * static_cast<double>(target_speeds.size() - 1));
  return static_cast<int>(clip(index, 0, static_cast<double>(target_speeds.size() - 1)));
}

void apply_meta_action(const Road& road, const std::vector<double>& target_speeds, int action, Vehicle* ego) {
  const int top = static_cast<int>(target_speeds.size()) - 1;
  switch (action) {
    case 3:  // FASTER
    case 4:  // SLOWER
      ego->speed_index = std::clamp(speed_to_index(target_speeds, ego->speed) + (action == 3 ? 1 : -1), 0, top);
      ego->target_speed = target_speeds[ego->speed_index];
      break;
    case 0:  // LANE_LEFT
    case 2: {  // LANE_RIGHT
      const int candidate = std::clamp(ego->target_lane + (action == 2 ? 1 : -1), 0, road.lanes - 1);
      if (Road::reachable(ego->x, ego->y - Road::lane_centre(candidate))) ego->target_lane = candidate;
      break;
    }
    default:  // IDLE
      break;
  }
}

double idm_free_term(const Vehicle& caller, const Vehicle& ego) {
  const double v0 = clip(ego.target_speed, 0, Road::kSpeedLimit);
  const double ratio = std::max(ego.speed, 0.0) / std::fabs(not_zero(v0));
  const double power = ratio == 1 ? 1 : std::pow(ratio, caller.delta);
  return IdmParams::kComfortAccMax * (1 - power);
}

double idm_interaction_term(const Vehicle& ego, const Vehicle& front) {
  const double d = front.x - ego.x;
  const double ratio = desired_gap(ego, front) / not_zero(d);
  return IdmParams::kComfortAccMax * (ratio * ratio);
}

double idm_acceleration(const Vehicle& caller, const Vehicle* ego, const Vehicle* front) {
  if (ego == nullptr) return 0;
  const double free = idm_free_term(caller, *ego);
  return front ? free - idm_interaction_term(*ego, *front) : free;
}

Neighbours neighbour_vehicles(const std::vector<Vehicle>& vehicles, int self, int lane) {
  const double s = vehicles[self].x;
  const double centre = Road::lane_centre(lane);
  Neighbours n;
  double s_front = 0, s_rear = 0;
  for (size_t k = 0; k < vehicles.size(); ++k) {
    if (static_cast<int>(k) == self) continue;
    const Vehicle& v = vehicles[k];
    const double s_v = v.x;
    if (!Road::on_lane(s_v, v.y - centre, 1)) continue;
    if (s <= s_v && (n.front == nullptr || s_v <= s_front)) {  // ties: the later vehicle
      s_front = s_v;
      n.front = &v;
    }
    if (s_v < s && (n.rear == nullptr || s_v > s_rear)) {  // ties: the earlier vehicle
      s_rear = s_v;
      n.rear = &v;
    }
  }
  return n;
}

void RoadOrder::sort(const std::vector<Vehicle>& vehicles) {
  const int n = static_cast<int>(vehicles.size());
  if (static_cast<int>(order_.size()) != n) {
    order_.resize(n);
    for (int k = 0; k < n; ++k) order_[k] = k;
  }
  auto before = [&](int a, int b) { return vehicles[a].x < vehicles[b].x || (vehicles[a].x == vehicles[b].x && a < b); };
  for (int k = 1; k < n; ++k) {
    const int item = order_[k];
    int at = k;
    for (; at > 0 && before(item, order_[at - 1]); --at) order_[at] = order_[at - 1];
    order_[at] = item;
  }
}

void RoadOrder::index_lanes(const Road& road, const std::vector<Vehicle>& vehicles) {
  const int n = static_cast<int>(vehicles.size());
  if (capacity_ < n || static_cast<int>(lane_size_.size()) != road.lanes) {
    capacity_ = n;
    lane_ids_.assign(static_cast<size_t>(road.lanes) * n, 0);
  }
  lane_size_.assign(road.lanes, 0);
  lane_slot_.assign(static_cast<size_t>(road.lanes) * capacity_, -1);
  auto append = [&](int lane, int k) {
    const size_t base = static_cast<size_t>(lane) * capacity_;
    lane_slot_[base + k] = lane_size_[lane];
    lane_ids_[base + lane_size_[lane]++] = k;
  };
  for (const int k : order_) {
    const Vehicle& v = vehicles[k];
    // on_lane with margin 1 (|r| <= 3) can hold only for the closest lane
    // and, when |r| >= 1 there, the next closest one
    const double r = v.y - Road::lane_centre(v.lane);
    if (Road::on_lane(v.x, r, 1)) append(v.lane, k);
    if (std::fabs(r) < 1) continue;
    const int second = r > 0 ? v.lane + 1 : v.lane - 1;
    if (second >= 0 && second < road.lanes && Road::on_lane(v.x, v.y - Road::lane_centre(second), 1)) append(second, k);
  }
}

Neighbours RoadOrder::neighbours(const std::vector<Vehicle>& vehicles, int self, int lane) const {
  const int* list = &lane_ids_[static_cast<size_t>(lane) * capacity_];
  const int size = lane_size_[lane];
  const double s = vehicles[self].x;
  Neighbours n;
  // rear: the largest x < s, the earliest in road order among equals.
  // Find the first position with x >= s, from self's own position when it is on the lane.
  int at = lane_slot_[static_cast<size_t>(lane) * capacity_ + self];
  if (at >= 0) {
    while (at > 0 && vehicles[list[at - 1]].x >= s) --at;
  } else {
    at = 0;
    while (at < size && vehicles[list[at]].x < s) ++at;
  }
  if (at > 0) {
    int r = at - 1;
    while (r > 0 && vehicles[list[r - 1]].x == vehicles[list[r]].x) --r;
    n.rear = &vehicles[list[r]];
  }
  // front: the smallest x >= s (self excluded), the latest in road order among equals
  while (at < size && list[at] == self) ++at;
  if (at < size) {
    const double x_front = vehicles[list[at]].x;
    int f = at;
    for (int k = at + 1; k < size && vehicles[list[k]].x == x_front; ++k) {
      if (list[k] != self) f = k;
    }
    n.front = &vehicles[list[f]];
  }
  return n;
}

void act_all(const Road& road, std::vector<Vehicle>* vehicles, RoadOrder* order) {
  order->index_lanes(road, *vehicles);
  for (size_t k = 0; k < vehicles->size(); ++k) {
    Vehicle& v = (*vehicles)[k];
    if (v.is_ego) {
      v.steering = clip(steering_control(v, v.target_lane), -kMaxSteering, kMaxSteering);
      v.acceleration = speed_control(v);
    } else {
      act_other(road, *order, vehicles, static_cast<int>(k));
    }
  }
}

void integrate_all(const Road& road, double dt, std::vector<Vehicle>* vehicles) {
  for (Vehicle& v : *vehicles) integrate(road, dt, &v);
}

}  // namespace sarad::sim
