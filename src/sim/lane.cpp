#include "sim/lane.h"

#include <algorithm>

namespace sarad::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

}  // namespace

double python_mod(double a, double b) {
  if (0 <= a && a < b) return a;  // what fmod returns, without the call
  if (b > 0) {  // one period off: fmod is exact, so its result is a - b (exact too) or a itself
    if (b <= a && a < 2 * b) return a - b;
    if (-b <= a && a < 0) return a + b;  // fmod(-b, b) = -0: Python's +0, a + b's too
  }
  double m = std::fmod(a, b);
  if (m != 0) {
    if ((b < 0) != (m < 0)) m += b;
  } else {
    m = std::copysign(0.0, b);
  }
  return m;
}

Lane Lane::straight(Vec2 start, Vec2 end, const LaneProperties& properties) {
  Lane lane(Shape::kStraight, properties);
  lane.start_ = start;
  lane.end_ = end;
  const double dx = end.x - start.x, dy = end.y - start.y;
  lane.heading_ = std::atan2(dy, dx);
  lane.length_ = std::sqrt(dx * dx + dy * dy);
  lane.direction_x_ = dx / lane.length_;
  lane.direction_y_ = dy / lane.length_;
  lane.lateral_x_ = -lane.direction_y_;
  lane.lateral_y_ = lane.direction_x_;
  return lane;
}

Lane Lane::sine(Vec2 start, Vec2 end, double amplitude, double pulsation, double phase,
                const LaneProperties& properties) {
  Lane lane = straight(start, end, properties);
  lane.shape_ = Shape::kSine;
  lane.amplitude_ = amplitude;
  lane.pulsation_ = pulsation;
  lane.phase_ = phase;
  return lane;
}

Lane Lane::circular(Vec2 center, double radius, double start_phase, double end_phase, bool clockwise,
                    const LaneProperties& properties) {
  Lane lane(Shape::kCircular, properties);
  lane.start_ = center;
  lane.radius_ = radius;
  lane.start_phase_ = start_phase;
  lane.end_phase_ = end_phase;
  lane.direction_ = clockwise ? 1 : -1;
  lane.length_ = radius * (end_phase - start_phase) * lane.direction_;
  return lane;
}

Vec2 Lane::position(double s, double r) const {
  switch (shape_) {
    case Shape::kSine:
      r = r + amplitude_ * std::sin(pulsation_ * s + phase_);
      [[fallthrough]];
    case Shape::kStraight:
      return {start_.x + s * direction_x_ + r * lateral_x_, start_.y + s * direction_y_ + r * lateral_y_};
    case Shape::kCircular: {
      const double phi = direction_ * s / radius_ + start_phase_;
      const double distance = radius_ - r * direction_;
      return {start_.x + distance * std::cos(phi), start_.y + distance * std::sin(phi)};
    }
  }
  return {};
}

LaneCoordinates Lane::curved_coordinates(Vec2 p) const {
  if (shape_ == Shape::kSine) {
    const LaneCoordinates c = straight_coordinates(p);
    return {c.s, c.r - amplitude_ * std::sin(pulsation_ * c.s + phase_)};
  }
  const double dx = p.x - start_.x, dy = p.y - start_.y;
  const double phi = start_phase_ + wrap_to_pi(std::atan2(dy, dx) - start_phase_);
  const double distance = std::sqrt(dx * dx + dy * dy);
  return {direction_ * (phi - start_phase_) * radius_, direction_ * (radius_ - distance)};
}

double Lane::curved_heading_at(double s) const {
  if (shape_ == Shape::kSine) return heading_ + std::atan(amplitude_ * pulsation_ * std::cos(pulsation_ * s + phase_));
  const double phi = direction_ * s / radius_ + start_phase_;
  return phi + kPi / 2 * direction_;
}

}  // namespace sarad::sim
