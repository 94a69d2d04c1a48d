#include "sim/racetrack.h"

#include <algorithm>
#include <cmath>

#include "sim/traffic.h"

namespace sarad::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kWidth = 5;            // [m] every racetrack lane
constexpr double kTrackSpeedLimit = 10;  // [m/s] racetrack-v0's and the oval's lanes

// np.deg2rad
double deg2rad(double degrees) { return degrees * (kPi / 180.0); }

constexpr LineType n = LineType::kNone, c = LineType::kContinuous, s = LineType::kStriped;

LaneProperties lines(LineType left, LineType right, double speed_limit) {
  LaneProperties p;
  p.width = kWidth;
  p.line_types = {left, right};
  p.speed_limit = speed_limit;
  return p;
}

Lane straight(Vec2 start, Vec2 end, LineType left, LineType right, double speed_limit) {
  return Lane::straight(start, end, lines(left, right, speed_limit));
}

// A CircularLane of phases in degrees.
Lane arc(Vec2 center, double radius, double start_deg, double end_deg, bool clockwise, LineType left, LineType right,
         double speed_limit) {
  return Lane::circular(center, radius, deg2rad(start_deg), deg2rad(end_deg), clockwise,
                        lines(left, right, speed_limit));
}

// A point of the circle of `radius` around `center` at `degrees`.
Vec2 on_circle(Vec2 center, double radius, double degrees) {
  return {center.x + radius * std::cos(deg2rad(degrees)), center.y + radius * std::sin(deg2rad(degrees))};
}

}  // namespace

RoadNetwork racetrack_road() {
  RoadNetwork net;
  constexpr double v = kTrackSpeedLimit;
  net.add_lane("a", "b", straight({42, 0}, {100, 0}, c, s, v));  // the straight
  net.add_lane("a", "b", straight({42, 5}, {100, 5}, s, c, v));
  net.add_lane("b", "c", arc({100, -20}, 20, 90, -1, false, c, n, v));  // arc 1
  net.add_lane("b", "c", arc({100, -20}, 20 + 5, 90, -1, false, s, c, v));
  net.add_lane("c", "d", straight({120, -20}, {120, -30}, c, n, v));  // the vertical straight
  net.add_lane("c", "d", straight({125, -20}, {125, -30}, s, c, v));
  net.add_lane("d", "e", arc({105, -30}, 15, 0, -181, false, c, n, v));  // arc 2
  net.add_lane("d", "e", arc({105, -30}, 15 + 5, 0, -181, false, s, c, v));
  net.add_lane("e", "f", arc({70, -30}, 15 + 5, 0, 136, true, c, s, v));  // arc 3, outer lane first
  net.add_lane("e", "f", arc({70, -30}, 15, 0, 137, true, n, c, v));
  net.add_lane("f", "g", straight({55.7, -15.7}, {35.7, -35.7}, c, n, v));  // the slant
  net.add_lane("f", "g", straight({59.3934, -19.2}, {39.3934, -39.2}, s, c, v));
  net.add_lane("g", "h", arc({18.1, -18.1}, 25, 315, 170, false, c, n, v));  // arc 4, in two sections
  net.add_lane("g", "h", arc({18.1, -18.1}, 25 + 5, 315, 165, false, s, c, v));
  net.add_lane("h", "i", arc({18.1, -18.1}, 25, 170, 56, false, c, n, v));
  net.add_lane("h", "i", arc({18.1, -18.1}, 25 + 5, 170, 58, false, s, c, v));
  net.add_lane("i", "a", arc({43.2, 23.4}, 18.5 + 5, 240, 270, true, c, s, v));  // arc 5, back to the start
  net.add_lane("i", "a", arc({43.2, 23.4}, 18.5, 238, 268, true, n, c, v));
  return net;
}

RoadNetwork racetrack_large_road(double v) {
  RoadNetwork net;
  constexpr double w = kWidth, w2 = 2 * kWidth;
  net.add_lane("a", "b", straight({42, 0}, {200, 0}, c, s, v));  // the straight
  net.add_lane("a", "b", straight({42, w}, {200, w}, s, s, v));
  net.add_lane("a", "b", straight({42, w2}, {200, w2}, n, c, v));
  const Vec2 center1 = {200, -20};  // arc 1
  net.add_lane("b", "c", arc(center1, 20, 90, -1, false, c, n, v));
  net.add_lane("b", "c", arc(center1, 20 + w, 90, -1, false, s, s, v));
  net.add_lane("b", "c", arc(center1, 20 + w2, 90, -1, false, n, c, v));
  constexpr double delta_extension = -1.0;  // the vertical straight
  net.add_lane("c", "d", straight({220, -20}, {220, -60 + delta_extension}, c, n, v));
  net.add_lane("c", "d", straight({220 + w, -20}, {220 + w, -60 + delta_extension}, s, s, v));
  net.add_lane("c", "d", straight({220 + w2, -20}, {220 + w2, -60 + delta_extension}, n, c, v));
  const Vec2 center4 = {205, -60};  // arc 2
  net.add_lane("d", "e", arc(center4, 15, 0, -181, false, c, n, v));
  net.add_lane("d", "e", arc(center4, 15 + w, 0, -181, false, s, s, v));
  net.add_lane("d", "e", arc(center4, 15 + w2, 0, -181, false, n, c, v));
  const Vec2 center5 = {170, -60};  // arc 3, outer lane first
  net.add_lane("e", "f", arc(center5, 15 + 5, 0, 136, true, c, n, v));
  net.add_lane("e", "f", arc(center5, 15, 0, 137, true, s, s, v));
  net.add_lane("e", "f", arc(center5, 15 - w, 0, 137, true, n, c, v));
  // the slant, extended by (-30, -30); its third lane mirrors the first about the second
  const Vec2 extend = {-30, -30};
  const Vec2 start6 = {155.7, -45.7}, end6 = {135.7 + extend.x, -65.7 + extend.y};
  const Vec2 start6_2 = {159.3934, -49.2}, end6_2 = {139.3934 + extend.x, -69.2 + extend.y};
  const Vec2 start6_3 = {start6.x + 2 * (start6_2.x - start6.x), start6.y + 2 * (start6_2.y - start6.y)};
  const Vec2 end6_3 = {end6.x + 2 * (end6_2.x - end6.x), end6.y + 2 * (end6_2.y - end6.y)};
  net.add_lane("f", "g", straight(start6, end6, c, n, v));
  net.add_lane("f", "g", straight(start6_2, end6_2, s, s, v));
  net.add_lane("f", "g", straight(start6_3, end6_3, n, c, v));
  const Vec2 center7 = {118.1 + extend.x, -48.1 + extend.y};  // arc 4
  constexpr double radii7 = 25, theta7 = 317, theta7_end = 205;
  net.add_lane("g", "h", arc(center7, radii7, theta7, theta7_end - 3, false, c, n, v));
  net.add_lane("g", "h", arc(center7, radii7 + 5, theta7, theta7_end, false, s, s, v));
  net.add_lane("g", "h", arc(center7, radii7 + w2, theta7, theta7_end, false, n, c, v));
  // the next slant: from arc 4's end to arc 5's start
  constexpr double radii9 = 15, rad_deg = 30;
  const double rad = deg2rad(rad_deg);
  auto end8 = [rad](double radius) { return Vec2{42 - radius * std::cos(rad), -radii9 - radius * std::sin(rad)}; };
  net.add_lane("h", "i", straight(on_circle(center7, radii7, theta7_end), end8(radii9), c, n, v));
  net.add_lane("h", "i", straight(on_circle(center7, radii7 + w, theta7_end), end8(radii9 + w), s, s, v));
  net.add_lane("h", "i", straight(on_circle(center7, radii7 + w2, theta7_end), end8(radii9 + w2), n, c, v));
  const Vec2 center9 = {42, -radii9};  // arc 5, back to the start
  net.add_lane("i", "a", arc(center9, radii9, 210, 88, false, c, n, v));
  net.add_lane("i", "a", arc(center9, radii9 + w, 210, 90, false, s, s, v));
  net.add_lane("i", "a", arc(center9, radii9 + w2, 212, 88, false, n, c, v));
  return net;
}

RoadNetwork racetrack_oval_road(double length, int lanes) {
  RoadNetwork net;
  constexpr double v = kTrackSpeedLimit;
  // One section: lane i = 0 (inner; lines continuous and `inner_right`),
  // 1 .. lanes - 2 (striped and `middle_right`), lanes - 1 (outer; striped and continuous).
  auto section = [&](const char* from, const char* to, auto&& lane_at, LineType inner_right, LineType middle_right) {
    net.add_lane(from, to, lane_at(0, c, inner_right));
    for (int i = 1; i < lanes - 1; ++i) net.add_lane(from, to, lane_at(i, s, middle_right));
    net.add_lane(from, to, lane_at(lanes - 1, s, c));
  };
  // the two long straights are length + 1 [m] long
  section("a", "b", [&](int i, LineType l, LineType r) { return straight({0, i * 5.0}, {length + 1, i * 5.0}, l, r, v); },
          s, n);
  section("b", "c", [&](int i, LineType l, LineType r) { return arc({length, -20}, 20 + i * 5, 90, 0, false, l, r, v); },
          n, n);
  section("c", "d", [&](int i, LineType l, LineType r) {
    return straight({length + 20 + i * 5, -20}, {length + 20 + i * 5, -50}, l, r, v);
  }, n, n);
  section("d", "e", [&](int i, LineType l, LineType r) {
    return arc({length + 5, -50}, 15 + i * 5, 0, -90, false, l, r, v);
  }, n, n);
  section("e", "f", [&](int i, LineType l, LineType r) {
    return straight({length + 5, -(65.0 + i * 5)}, {-5, -(65.0 + i * 5)}, l, r, v);
  }, n, n);
  section("f", "g", [&](int i, LineType l, LineType r) { return arc({-5, -50}, 15 + i * 5, -90, -180, false, l, r, v); },
          n, n);
  section("g", "h", [&](int i, LineType l, LineType r) {
    return straight({-20.0 - i * 5, -50}, {-20.0 - i * 5, -20}, l, r, v);
  }, n, n);
  // the last turn's middle lanes have a continuous right line in highway-env
  section("h", "a", [&](int i, LineType l, LineType r) { return arc({0, -20}, 20 + i * 5, 180, 90, false, l, r, v); },
          n, c);
  return net;
}

std::vector<Vehicle> racetrack_oval_objects(const RoadNetwork& road, double length, bool block_lane,
                                            bool force_decision) {
  std::vector<Vehicle> objects;
  if (block_lane) {
    for (const double i : {40.0, 43.0, 46.0, 49.0}) {
      objects.push_back(make_obstacle(road, {length - i, 3.75}));
      objects.push_back(make_obstacle(road, {length - i, 6.25}));
    }
  }
  if (force_decision) {
    for (const double y : {-1.25, 1.25, 8.85, 11.25}) objects.push_back(make_obstacle(road, {length - 90.0, y}));
  }
  return objects;
}

std::vector<Vehicle> racetrack_scene(const RoadNetwork& road, int ego_lanes, int other_vehicles,
                                     NumpyGenerator* rng) {
  constexpr double kClearance = 20;  // [m] "prevent early collisions"
  const int ego_id = static_cast<int>(rng->choice(ego_lanes));
  const LaneId ego_lane = road.lane_id("a", "b", ego_id);
  const double ego_s = rng->uniform(20, 50);
  Vehicle ego = make_on_lane(road, ego_lane, ego_s, road.lane(ego_lane).speed_limit());
  ego.is_ego = true;
  make_plain_vehicle(&ego);
  std::vector<Vehicle> vehicles = {ego};
  if (other_vehicles <= 0) return vehicles;
  // an IDMVehicle `s` along `lane` at 6 + uniform(0, 3) m/s
  auto idm_vehicle = [&](LaneId lane, double s) { return make_on_lane(road, lane, s, 6.0 + rng->uniform(0.0, 3.0)); };
  const LaneId front_lane = road.lane_id("b", "c", ego_id);
  const double front_s = rng->uniform(0.0, road.lane(road.lane_id("b", "c", 0)).length());
  vehicles.push_back(idm_vehicle(front_lane, front_s));
  const int64_t tries = rng->choice(other_vehicles);
  for (int64_t k = 0; k < tries; ++k) {
    const LaneId lane = road.random_lane(rng);
    const double s = rng->uniform(0.0, road.lane(lane).length());
    const Vehicle v = idm_vehicle(lane, s);
    const bool clear = std::none_of(vehicles.begin(), vehicles.end(), [&v](const Vehicle& placed) {
      const double dx = v.x - placed.x, dy = v.y - placed.y;
      return std::sqrt(dx * dx + dy * dy) < kClearance;
    });
    if (clear) vehicles.push_back(v);
  }
  return vehicles;
}

namespace {

// RacetrackEnv's rules; the large and oval tracks differ only in their road
// (and the oval in its objects and the ego's lanes).
class RacetrackRules final : public ScenarioRules {
 public:
  RacetrackRules(std::shared_ptr<const RoadNetwork> road, int ego_lanes, std::vector<Vehicle> objects)
      : ScenarioRules(std::move(road)), ego_lanes_(ego_lanes), objects_(std::move(objects)) {}

  const std::vector<RewardTermName>& reward_term_names() const override {
    static const std::vector<RewardTermName> names = {{"lane_centering_reward", &RewardTerms::lane_centering},
                                                      {"action_reward", &RewardTerms::action},
                                                      {"collision_reward", &RewardTerms::collision},
                                                      {"on_road_reward", &RewardTerms::on_road}};
    return names;
  }

  std::vector<Vehicle> make_scene(const EnvConfig& config, NumpyGenerator* rng) const override {
    std::vector<Vehicle> vehicles = racetrack_scene(*road(), ego_lanes_, config.other_vehicles, rng);
    vehicles.insert(vehicles.end(), objects_.begin(), objects_.end());
    return vehicles;
  }

  // RacetrackEnv._rewards: the ego's lateral coordinate on its lane, the
  // action's norm, crashed, on its lane.
  RewardTerms reward_terms(const EnvState& state, const EnvConfig& c, const TakenAction& action) const override {
    const Vehicle& ego = state.ego();
    const double lateral = ego.coordinates.r;
    RewardTerms terms;
    terms.lane_centering = 1 / (1 + c.lane_centering_cost * (lateral * lateral));
    terms.action = action.norm;
    terms.collision = ego.crashed ? 1.0 : 0.0;
    terms.on_road = road()->lane(ego.lane).on_lane(ego.coordinates) ? 1.0 : 0.0;
    return terms;
  }

  // RacetrackEnv._reward: sum(config.get(name, 0) * term) in the terms'
  // order (on_road_reward has no weight), mapped from [collision_reward, 1]
  // onto [0, 1], times on_road.
  StepOutcome outcome(const EnvState& state, const EnvConfig& c, const RewardTerms& terms) const override {
    double reward = 0;
    reward += c.lane_centering_reward * terms.lane_centering;
    reward += c.action_reward * terms.action;
    reward += c.collision_reward * terms.collision;
    reward += 0 * terms.on_road;
    reward = lmap(reward, c.collision_reward, 1, 0, 1);
    const bool crashed = state.ego().crashed;
    const bool terminated = c.terminate_off_road ? crashed || terms.on_road == 0 : crashed;
    return {reward * terms.on_road, terminated, state.time >= c.duration};
  }

 private:
  int ego_lanes_;              // the lanes of (a, b) the ego's lane is drawn from
  std::vector<Vehicle> objects_;  // the Obstacles, road.objects order
};

}  // namespace

std::unique_ptr<const ScenarioRules> make_racetrack_rules(const EnvConfig& config) {
  if (config.scenario == Scenario::kRacetrackLarge) {
    return std::make_unique<const RacetrackRules>(
        std::make_shared<const RoadNetwork>(racetrack_large_road(config.speed_limit)), 2, std::vector<Vehicle>{});
  }
  if (config.scenario != Scenario::kRacetrackOval)
    return std::make_unique<const RacetrackRules>(std::make_shared<const RoadNetwork>(racetrack_road()), 2,
                                                  std::vector<Vehicle>{});
  auto road = std::make_shared<const RoadNetwork>(racetrack_oval_road(config.oval_length, config.oval_lanes));
  std::vector<Vehicle> objects =
      racetrack_oval_objects(*road, config.oval_length, config.block_lane, config.force_decision);
  return std::make_unique<const RacetrackRules>(std::move(road), config.oval_lanes, std::move(objects));
}

}  // namespace sarad::sim
