#include "sim/road_network.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace sarad::sim {

RoadNetwork RoadNetwork::straight_road(int lanes, double start, double length, double speed_limit,
                                       std::string_view from, std::string_view to) {
  RoadNetwork network;
  network.add_straight_road(lanes, start, length, speed_limit, 0, from, to);
  return network;
}

void RoadNetwork::add_straight_road(int lanes, double start, double length, double speed_limit,
                                    double speed_limit_drop, std::string_view from, std::string_view to) {
  for (int i = 0; i < lanes; ++i) {
    LaneProperties p;
    p.line_types = {i == 0 ? LineType::kContinuousLine : LineType::kStriped,
                    i == lanes - 1 ? LineType::kContinuousLine : LineType::kNone};
    p.speed_limit = speed_limit - speed_limit_drop * i;
    const double y = i * 4.0;  // StraightLane.DEFAULT_WIDTH
    add_lane(from, to, Lane::straight({start, y}, {start + length, y}, p));
  }
}

int RoadNetwork::node(std::string_view name) const {
  for (size_t k = 0; k < nodes_.size(); ++k) {
    if (nodes_[k] == name) return static_cast<int>(k);
  }
  return -1;
}

LaneId RoadNetwork::add_lane(std::string_view from, std::string_view to, const Lane& lane) {
  auto intern = [&](std::string_view name) {
    const int known = node(name);
    if (known >= 0) return known;
    nodes_.emplace_back(name);
    node_rank_.push_back(-1);
    return static_cast<int>(nodes_.size()) - 1;
  };
  const int f = intern(from), t = intern(to);
  if (node_rank_[f] < 0) {
    int rank = 0;
    for (int r : node_rank_) rank += r >= 0;
    node_rank_[f] = rank;
  }
  // roads_ stays in graph order: a new road goes after the last road of its
  // from-node, or at the end for a new from-node
  size_t at = roads_.size();
  for (size_t k = 0; k < roads_.size(); ++k) {
    if (roads_[k].from == f && roads_[k].to == t) {
      at = k;
      break;
    }
  }
  if (at == roads_.size()) {
    size_t insert = roads_.size();
    for (size_t k = 0; k < roads_.size(); ++k) {
      if (roads_[k].from == f) insert = k + 1;
    }
    at = insert;
    roads_.insert(roads_.begin() + static_cast<std::ptrdiff_t>(at), Edge{f, t, {}});
  }
  roads_[at].lanes.push_back(lane);
  renumber();
  return lane_id({f, t, static_cast<int>(roads_[at].lanes.size()) - 1});
}

void RoadNetwork::renumber() {
  lanes_.clear();
  indices_.clear();
  road_size_.clear();
  road_of_.clear();
  const size_t nodes = nodes_.size();
  road_first_.assign(nodes * nodes, -1);
  for (size_t k = 0; k < roads_.size(); ++k) {
    const Edge& road = roads_[k];
    if (!road.lanes.empty()) road_first_[static_cast<size_t>(road.from) * nodes + road.to] = static_cast<LaneId>(lanes_.size());
    for (size_t i = 0; i < road.lanes.size(); ++i) {
      lanes_.push_back(road.lanes[i]);
      indices_.push_back({road.from, road.to, static_cast<int>(i)});
      road_size_.push_back(static_cast<int>(road.lanes.size()));
      road_of_.push_back(static_cast<int>(k));
    }
  }
  // Two straight lanes with the same unit direction d (to the bit) have the
  // same lateral vector, so r_b = r_a - (start_b - start_a)·d⊥ up to the
  // rounding of either computation: a few ulps of the coordinates, far below
  // the allowance for |coordinates| < 1e8 m.
  constexpr double kRoundingAllowance = 1e-6;  // [m]
  const int n = lane_count();
  lanes_near_.assign(n, {});
  max_lane_width_ = 0;
  for (LaneId a = 0; a < n; ++a) {
    const Lane& la = lanes_[a];
    max_lane_width_ = std::max(max_lane_width_, la.width_at(0));
    for (LaneId b = 0; b < n; ++b) {
      const Lane& lb = lanes_[b];
      double gap = 0;
      const Vec2 d = la.direction();
      if (a != b && la.shape() == Lane::Shape::kStraight && lb.shape() == Lane::Shape::kStraight &&
          d.x == lb.direction().x && d.y == lb.direction().y) {
        const double offset = (lb.start().x - la.start().x) * -d.y + (lb.start().y - la.start().y) * d.x;
        gap = std::max(std::fabs(offset) - kRoundingAllowance, 0.0);
      }
      lanes_near_[a].push_back({b, gap});
    }
    std::stable_sort(lanes_near_[a].begin(), lanes_near_[a].end(), [a](const NearbyLane& x, const NearbyLane& y) {
      if ((x.id == a) != (y.id == a)) return x.id == a;
      return x.gap < y.gap;
    });
  }
  constexpr double kPi = 3.14159265358979323846;
  // Bounding disks. A straight segment lies in the disk on it as diameter, a
  // sine lane within its amplitude of its segment; a minor arc lies in the
  // disk on its chord as diameter (its points see the chord at an angle of
  // at least 90 degrees), a longer arc in its circle. distance(p) is at
  // least the Euclidean distance from p to the centre line (it adds |r| and
  // the overrun along the lane, an arc length on arcs), so at least the
  // distance to the disk.
  constexpr double kDiskAllowance = 1e-6;  // [m] rounding, for |coordinates| < 1e8 m
  disks_.assign(n, Disk{});
  for (LaneId a = 0; a < n; ++a) {
    const Lane& lane = lanes_[a];
    Vec2 from, to;
    double widen = 0;
    if (lane.shape() == Lane::Shape::kCircular) {
      const double span = std::fabs(lane.end_phase() - lane.start_phase());
      const Vec2 c = lane.center();
      if (span > kPi) {
        disks_[a] = {c, lane.radius() + kDiskAllowance};
        continue;
      }
      from = {c.x + lane.radius() * std::cos(lane.start_phase()), c.y + lane.radius() * std::sin(lane.start_phase())};
      to = {c.x + lane.radius() * std::cos(lane.end_phase()), c.y + lane.radius() * std::sin(lane.end_phase())};
    } else {
      from = lane.start();
      to = lane.end();
      if (lane.shape() == Lane::Shape::kSine) widen = std::fabs(lane.amplitude());
    }
    const double dx = to.x - from.x, dy = to.y - from.y;
    disks_[a] = {{(from.x + to.x) / 2, (from.y + to.y) / 2}, std::sqrt(dx * dx + dy * dy) / 2 + widen + kDiskAllowance};
  }
  connected_lanes_.assign(n, {});
  for (LaneId a = 0; a < n; ++a) {
    const LaneIndex& at = indices_[a];
    // the lane of a's index on `road`, its first one if it has fewer
    auto lane_on = [&](const Edge& road) {
      return lane_id({road.from, road.to, at.id < static_cast<int>(road.lanes.size()) ? at.id : 0});
    };
    for (const Edge& road : roads_) {
      if (road.from == at.to && !road.lanes.empty()) connected_lanes_[a].push_back({lane_on(road), lanes_[a].length()});
    }
    for (const Edge& road : roads_) {
      if (road.to != at.from || road.lanes.empty()) continue;
      const LaneId prev = lane_on(road);
      connected_lanes_[a].push_back({prev, -lanes_[prev].length()});
    }
  }
  stretches_ = std::make_shared<LazyStretches>();
  sole_lane_radius_.assign(n, 0);
  for (LaneId a = 0; a < n; ++a) {
    const double own_reach = lanes_[a].width_at(0) / 2 + kNeighbourMargin;
    if (lanes_near_[a].size() < 2) {
      sole_lane_radius_[a] = own_reach;
      continue;
    }
    const double gap = lanes_near_[a][1].gap;
    const double reach = max_lane_width_ / 2 + kNeighbourMargin;
    // a's distance_with_heading is below another lane's when |r| + its
    // heading term is below gap - |r| + that lane's. The terms are at most pi
    // each; on lanes of one heading (to the bit) they are equal, and a is
    // the closer lane for any |r| below gap / 2 (less the allowance: the
    // two distances then differ by far more than their rounding).
    bool one_heading = true;
    for (const NearbyLane& near : lanes_near_[a]) one_heading &= lanes_[near.id].heading_at(0) == lanes_[a].heading_at(0);
    const double closer = one_heading ? gap / 2 - kRoundingAllowance : (gap - kPi) / 2;
    sole_lane_radius_[a] = std::max(std::min({closer, gap - reach, own_reach}), 0.0);
  }
}

namespace {

constexpr double kPi = 3.14159265358979323846;

// A bound of |d position(s, 0) / ds| on the lane: 1 on straight and
// circular lanes (s is their arc length), sqrt(1 + (amplitude pulsation)^2)
// on sine lanes.
double centre_speed_bound(const Lane& lane) {
  if (lane.shape() != Lane::Shape::kSine) return 1;
  const double slope = lane.amplitude() * lane.pulsation();
  return std::sqrt(1 + slope * slope);
}

double norm(double dx, double dy) { return std::sqrt(dx * dx + dy * dy); }

// A lower bound of the Euclidean distance [m] from p to the lane's centre
// line position(s, 0) for s in [-extension, length + extension] (a sine lane:
// its straight segment's, less the amplitude). Not bit-exact: callers allow
// for rounding.
double centre_line_distance(const Lane& lane, Vec2 p, double extension) {
  if (lane.shape() == Lane::Shape::kCircular) {
    const Vec2 c = lane.center();
    const double radius = lane.radius();
    const double span = (lane.length() + 2 * extension) / radius;  // [rad]
    const double from_centre = norm(p.x - c.x, p.y - c.y);
    if (span >= 2 * kPi) return std::fabs(from_centre - radius);
    const double direction = lane.clockwise() ? 1 : -1;
    const double first = lane.start_phase() - direction * extension / radius;
    const double low = std::min(first, first + direction * span);
    double angle = std::fmod(std::atan2(p.y - c.y, p.x - c.x) - low, 2 * kPi);
    if (angle < 0) angle += 2 * kPi;
    if (angle <= span) return std::fabs(from_centre - radius);
    auto to_end = [&](double phase) {
      return norm(p.x - (c.x + radius * std::cos(phase)), p.y - (c.y + radius * std::sin(phase)));
    };
    return std::min(to_end(low), to_end(low + span));
  }
  const Vec2 a = lane.start(), d = lane.direction();
  const double t = std::clamp((p.x - a.x) * d.x + (p.y - a.y) * d.y, -extension, lane.length() + extension);
  const double straight = norm(p.x - (a.x + t * d.x), p.y - (a.y + t * d.y));
  return lane.shape() == Lane::Shape::kSine ? std::max(straight - std::fabs(lane.amplitude()), 0.0) : straight;
}

}  // namespace

// For each lane a, stretches of at most kStretchLength: with m the middle of
// a stretch's centre line and `slack` the farthest its centre line gets from
// m, a point q at |r| on the stretch is within |r| of a centre-line point, so
// at least e_b - |r| from lane b's centre line, e_b = centre_line_distance(b,
// m) - slack. distance_with_heading on b is at least that over b's
// centre_speed_bound (|r_b| plus the overrun along b, which is at least the
// chord on b's centre line over its speed bound), and b holds q within the
// margin only if q is within b's width / 2 + margin of b's centre line
// extended by 5 m at either end. A point at |r| below a's reach has
// distance_with_heading on a below reach + pi: lanes that can neither hold
// it nor come that close are left out.
void RoadNetwork::compute_stretches(LaneStretches* out) const {
  constexpr double kStretchLength = 1;   // [m]
  constexpr int kMostStretches = 128;    // per lane: longer lanes get longer stretches, up to
  constexpr double kLongestStretch = 4;  // [m]
  constexpr double kAllowance = 1e-6;    // [m] rounding, for |coordinates| < 1e8 m
  const int n = lane_count();
  out->spans_.assign(n, {});
  out->stretches_.clear();
  out->lanes_.clear();
  for (LaneId a = 0; a < n; ++a) {
    const Lane& lane = lanes_[a];
    if (!(lane.length() > 0)) continue;
    const int count = static_cast<int>(std::clamp(std::ceil(lane.length() / kStretchLength), 1.0,
                                                  static_cast<double>(kMostStretches)));
    const double stretch = lane.length() / count;
    if (stretch > kLongestStretch) continue;
    const double slack = centre_speed_bound(lane) * stretch / 2 + kAllowance;
    const double reach = lane.width_at(0) / 2 + kNeighbourMargin;
    const double farthest_a = reach + kPi + kAllowance;  // a's distance_with_heading is below it
    out->spans_[a] = {static_cast<int>(out->stretches_.size()), count, count / lane.length(), reach};
    for (int j = 0; j < count; ++j) {
      const Vec2 m = lane.position((j + 0.5) * stretch, 0);
      const int first = static_cast<int>(out->lanes_.size());
      for (LaneId b = 0; b < n; ++b) {
        const Lane& other = lanes_[b];
        const double speed = centre_speed_bound(other);
        const double b_reach = other.width_at(0) / 2 + kNeighbourMargin;
        // the disk holds b's centre line: a lane beyond it by more than these matters nowhere on the stretch
        const double beyond = distance_lower_bound(b, m) - Lane::kVehicleLength - slack - reach;
        if (b == a || (beyond > b_reach && beyond > farthest_a * speed)) continue;
        const StretchLane near{b, centre_line_distance(other, m, Lane::kVehicleLength) - slack - b_reach - kAllowance,
                               centre_line_distance(other, m, 0) - slack - kAllowance, speed};
        if (near.hold_radius >= reach && near.centre - reach > farthest_a * speed) continue;
        out->lanes_.push_back(near);
      }
      out->stretches_.push_back({first, static_cast<int>(out->lanes_.size()) - first});
    }
  }
}

LaneId RoadNetwork::lane_id(const LaneIndex& index) const {
  const int nodes = static_cast<int>(nodes_.size());
  if (0 <= index.from && index.from < nodes && 0 <= index.to && index.to < nodes) {
    const LaneId first = road_first_[static_cast<size_t>(index.from) * nodes + index.to];
    if (first >= 0 && 0 <= index.id && index.id < road_size_[first]) return first + index.id;
  }
  throw std::out_of_range("no lane " + std::to_string(index.id) + " on a road " + std::to_string(index.from) +
                          " -> " + std::to_string(index.to));
}

LaneId RoadNetwork::lane_id(std::string_view from, std::string_view to, int id) const {
  const int f = node(from), t = node(to);
  if (f < 0 || t < 0) throw std::out_of_range("no road " + std::string(from) + " -> " + std::string(to));
  return lane_id(LaneIndex{f, t, id});
}

LaneId RoadNetwork::closest_lane(Vec2 p, double heading) const {
  LaneId best = 0;
  double best_distance = std::numeric_limits<double>::infinity();
  for (LaneId id = 0; id < lane_count(); ++id) {
    if (distance_lower_bound(id, p) > best_distance) continue;  // cannot be a smaller minimum
    const double d = lanes_[id].distance_with_heading(p, heading);
    if (d < best_distance) {
      best_distance = d;
      best = id;
    }
  }
  return best;
}

std::pair<LaneId, double> RoadNetwork::continuation(LaneId current, const Edge& next, int next_id,
                                                    Vec2 projected) const {
  const LaneId first = lane_id({next.from, next.to, 0});
  const int n = static_cast<int>(next.lanes.size());
  LaneId chosen = first;
  if (road_size_[current] == n) {
    chosen = first + (next_id == LaneIndex::kAnyLane ? indices_[current].id : next_id);
  } else {
    double best = std::numeric_limits<double>::infinity();
    for (int i = 0; i < n; ++i) {
      const double d = next.lanes[i].distance(projected);
      if (d < best) {
        best = d;
        chosen = first + i;
      }
    }
  }
  return {chosen, lanes_[chosen].distance(projected)};
}

LaneId RoadNetwork::random_lane(NumpyGenerator* rng) const {
  // roads_ is in graph order: the roads of one from-node are contiguous
  std::vector<size_t> firsts;  // the first road of each from-node
  for (size_t k = 0; k < roads_.size(); ++k) {
    if (k == 0 || roads_[k].from != roads_[k - 1].from) firsts.push_back(k);
  }
  const size_t from = static_cast<size_t>(rng->choice(static_cast<int64_t>(firsts.size())));
  const size_t end = from + 1 < firsts.size() ? firsts[from + 1] : roads_.size();
  const size_t road = firsts[from] + static_cast<size_t>(rng->choice(static_cast<int64_t>(end - firsts[from])));
  const int id = static_cast<int>(rng->choice(static_cast<int64_t>(roads_[road].lanes.size())));
  LaneId first = 0;
  for (size_t k = 0; k < road; ++k) first += static_cast<LaneId>(roads_[k].lanes.size());
  return first + id;
}

LaneId RoadNetwork::next_lane(LaneId current, Vec2 p, Route* route) const {
  const LaneIndex& at = indices_[current];
  const int t = at.to;
  const LaneIndex* step = nullptr;  // the route's next road, starting at t
  if (route != nullptr && !route->empty()) {
    if (route->front().same_road(at)) route->erase(route->begin());
    if (!route->empty() && route->front().from == t) step = &route->front();
  }
  const Lane& lane = lanes_[current];
  const Vec2 projected = lane.position(lane.local_coordinates(p).s, 0);
  LaneId best = current;
  double best_distance = std::numeric_limits<double>::infinity();
  for (const Edge& road : roads_) {
    if (road.from != t) continue;
    if (step != nullptr) {
      if (road.to == step->to) return continuation(current, road, step->id, projected).first;
      continue;
    }
    const auto [id, distance] = continuation(current, road, LaneIndex::kAnyLane, projected);
    if (distance < best_distance) {
      best_distance = distance;
      best = id;
    }
  }
  if (step != nullptr) throw std::out_of_range("route step to node " + node_name(step->to) + ": no such road");
  return best;
}

std::vector<int> RoadNetwork::shortest_path(int start, int goal) const {
  // bfs_paths: a FIFO of paths; the goal test is made on each successor as it
  // is generated, successors in sorted name order, none already on the path;
  // only nodes with roads out are enqueued
  std::vector<std::vector<int>> queue = {{start}};
  std::vector<int> successors;
  for (size_t head = 0; head < queue.size(); ++head) {
    const std::vector<int> path = queue[head];
    const int node = path.back();
    if (node_rank_[node] < 0) return {};  // a dead end: bfs_paths yields []
    successors.clear();
    for (const Edge& road : roads_) {
      if (road.from == node && std::find(path.begin(), path.end(), road.to) == path.end())
        successors.push_back(road.to);
    }
    std::sort(successors.begin(), successors.end(), [&](int a, int b) { return nodes_[a] < nodes_[b]; });
    for (const int next : successors) {
      std::vector<int> longer = path;
      longer.push_back(next);
      if (next == goal) return longer;
      if (node_rank_[next] >= 0) queue.push_back(std::move(longer));
    }
  }
  return {};
}

Route RoadNetwork::plan_route(LaneId current, std::string_view destination) const {
  Route route = {indices_[current]};
  const int goal = node(destination);
  if (goal < 0) return route;
  const std::vector<int> path = shortest_path(indices_[current].to, goal);
  for (size_t k = 0; k + 1 < path.size(); ++k) route.push_back({path[k], path[k + 1], LaneIndex::kAnyLane});
  return route;
}

bool RoadNetwork::roads_connected(int from, int to, const LaneIndex& other, const LaneIndex* step,
                                  const LaneIndex* end, int depth) const {
  if ((other.from == from && other.to == to) || other.to == from) return true;
  if (depth <= 0) return false;
  if (step != end && step->from == from && step->to == to) return roads_connected(from, to, other, step + 1, end, depth);
  if (step != end && step->from == to) return roads_connected(step->from, step->to, other, step + 1, end, depth - 1);
  for (const Edge& road : roads_) {  // the roads out of `to`, in graph order, the route as it is
    if (road.from == to && roads_connected(to, road.to, other, step, end, depth - 1)) return true;
  }
  return false;
}

}  // namespace sarad::sim
