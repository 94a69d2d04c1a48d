// One lane of a road network: highway-env's StraightLane, SineLane and
// CircularLane (road/lane.py; docs/spec/road-network.md s.2).
//
// A lane maps world points to lane coordinates (s, r): s [m] along the lane
// from its start, r [m] across it, r > 0 to the right of the direction of
// travel (+y for a lane along +x). Every function reproduces the upstream
// arithmetic in the upstream order, so results are bit-identical.
// Straight lanes are the common case and evaluate inline.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

namespace sarad::sim {

struct Vec2 {
  double x = 0, y = 0;
};

// LaneCoordinates of a world point on a lane.
struct LaneCoordinates {
  double s = 0;  // [m] longitudinal, from the lane's start
  double r = 0;  // [m] lateral, > 0 to the right
};

// How a lane side is drawn (road/lane.py: LineType). Rendering only.
enum class LineType { kNone = 0, kStriped = 1, kContinuous = 2, kContinuousLine = 3 };

// Lane attributes that are not geometry, with highway-env's defaults.
struct LaneProperties {
  double width = 4;  // [m]
  std::array<LineType, 2> line_types = {LineType::kStriped, LineType::kStriped};  // left, right
  bool forbidden = false;   // no voluntary lane change onto it
  double speed_limit = 20;  // [m/s]
  int priority = 0;         // right of way (intersection)
};

// Python's float modulo a % b: the result takes the divisor's sign.
double python_mod(double a, double b);

// ((x + pi) mod 2 pi) - pi with Python's floor modulo (utils.wrap_to_pi).
inline double wrap_to_pi(double x) {
  constexpr double kPi = 3.14159265358979323846;
  const double a = x + kPi;
  return (0 <= a && a < 2 * kPi ? a : python_mod(a, 2 * kPi)) - kPi;
}

class Lane {
 public:
  enum class Shape { kStraight, kSine, kCircular };

  static constexpr double kVehicleLength = 5;  // [m] AbstractLane.VEHICLE_LENGTH

  // From `start` to `end`.
  static Lane straight(Vec2 start, Vec2 end, const LaneProperties& properties = {});
  // The straight lane start -> end offset sideways by amplitude sin(pulsation s + phase) [m, rad/m, rad].
  static Lane sine(Vec2 start, Vec2 end, double amplitude, double pulsation, double phase,
                   const LaneProperties& properties = {});
  // The arc of `radius` [m] around `center` from start_phase to end_phase [rad]
  // (angles grow clockwise on screen, y pointing down).
  static Lane circular(Vec2 center, double radius, double start_phase, double end_phase, bool clockwise,
                       const LaneProperties& properties = {});

  Shape shape() const { return shape_; }
  double length() const { return length_; }  // [m] (a sine lane's straight length, not its arc length)
  const LaneProperties& properties() const { return properties_; }
  double speed_limit() const { return properties_.speed_limit; }
  bool forbidden() const { return properties_.forbidden; }

  LaneCoordinates local_coordinates(Vec2 p) const {
    return shape_ == Shape::kStraight ? straight_coordinates(p) : curved_coordinates(p);
  }
  Vec2 position(double s, double r) const;
  // [rad]; a circular lane extrapolates beyond its ends.
  double heading_at(double s) const { return shape_ == Shape::kStraight ? heading_ : curved_heading_at(s); }
  double width_at(double /*s*/) const { return properties_.width; }

  // |r| <= width/2 + margin and -5 <= s < length + 5.
  bool on_lane(LaneCoordinates c, double margin = 0) const {
    return std::fabs(c.r) <= width_at(c.s) / 2 + margin && -kVehicleLength <= c.s && c.s < length_ + kVehicleLength;
  }
  bool on_lane(Vec2 p, double margin = 0) const { return on_lane(local_coordinates(p), margin); }
  // Not forbidden, |r| <= 2 width and 0 <= s < length + 5. Inline: MOBIL
  // asks it for both side lanes at every lane-change decision.
  bool is_reachable_from(Vec2 p) const {
    if (properties_.forbidden) return false;
    const LaneCoordinates c = local_coordinates(p);
    return std::fabs(c.r) <= 2 * width_at(c.s) && 0 <= c.s && c.s < length_ + kVehicleLength;
  }
  // s > length - 2.5: time to pick the next lane.
  bool after_end(Vec2 p) const { return after_end(longitudinal(p)); }
  bool after_end(double s) const { return s > length_ - kVehicleLength / 2; }
  // |r| + (s beyond either end) [m].
  double distance(Vec2 p) const { return distance(local_coordinates(p)); }
  double distance(LaneCoordinates c) const {
    return std::fabs(c.r) + std::max(c.s - length_, 0.0) + std::max(0 - c.s, 0.0);
  }
  // distance(p) + |local_angle(heading, s)|: what the closest-lane search minimises.
  double distance_with_heading(Vec2 p, double heading) const {
    return distance_with_heading(local_coordinates(p), heading);
  }
  // The same from p's coordinates c on this lane.
  double distance_with_heading(LaneCoordinates c, double heading) const {
    const double angle = std::fabs(local_angle(heading, c.s));
    return distance(c) + angle;
  }
  // |local_coordinates(p).r| of a circular lane alone (no angle: no atan2), to the bit.
  double circular_offset(Vec2 p) const {
    const double dx = p.x - start_.x, dy = p.y - start_.y;
    return std::fabs(radius_ - std::sqrt(dx * dx + dy * dy));
  }
  // local_coordinates(p).s alone.
  double longitudinal(Vec2 p) const {
    return shape_ == Shape::kStraight ? (p.x - start_.x) * direction_x_ + (p.y - start_.y) * direction_y_
                                      : curved_coordinates(p).s;
  }
  // wrap_to_pi(heading - heading_at(s)) [rad].
  double local_angle(double heading, double s) const { return wrap_to_pi(heading - heading_at(s)); }

  // Geometry parameters, as given (for rendering and serialisation).
  Vec2 start() const { return start_; }        // straight, sine
  Vec2 end() const { return end_; }            // straight, sine
  Vec2 direction() const { return {direction_x_, direction_y_}; }  // straight, sine: unit, start -> end
  double amplitude() const { return amplitude_; }  // sine [m]
  double pulsation() const { return pulsation_; }  // sine [rad/m]
  double phase() const { return phase_; }          // sine [rad]
  Vec2 center() const { return start_; }           // circular
  double radius() const { return radius_; }        // circular [m]
  double start_phase() const { return start_phase_; }  // circular [rad]
  double end_phase() const { return end_phase_; }      // circular [rad]
  bool clockwise() const { return direction_ > 0; }    // circular

 private:
  Lane(Shape shape, const LaneProperties& properties) : shape_(shape), properties_(properties) {}
  // (p - start)·d and (p - start)·d⊥ as np.dot does them.
  LaneCoordinates straight_coordinates(Vec2 p) const {
    const double dx = p.x - start_.x, dy = p.y - start_.y;
    return {dx * direction_x_ + dy * direction_y_, dx * lateral_x_ + dy * lateral_y_};
  }
  LaneCoordinates curved_coordinates(Vec2 p) const;
  double curved_heading_at(double s) const;

  Shape shape_;
  LaneProperties properties_;
  double length_ = 0;
  // straight and sine: start (circular: the centre), end, unit direction d, d⊥ = (-d_y, d_x), heading
  Vec2 start_, end_;
  double direction_x_ = 1, direction_y_ = 0, lateral_x_ = 0, lateral_y_ = 1;
  double heading_ = 0;
  // sine
  double amplitude_ = 0, pulsation_ = 0, phase_ = 0;
  // circular
  double radius_ = 0, start_phase_ = 0, end_phase_ = 0;
  int direction_ = 1;  // +1 clockwise, -1 counter-clockwise
};

}  // namespace sarad::sim
