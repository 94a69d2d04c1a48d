#include "sim/roundabout.h"

#include <algorithm>
#include <cmath>

#include "sim/action.h"
#include "sim/traffic.h"

namespace sarad::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kAlpha = 24;  // [deg] half the angle of an entry or exit arc

// np.deg2rad
double deg2rad(double degrees) { return degrees * (kPi / 180.0); }

constexpr const char* kDestinations[kRoundaboutGenericDestinations] = {"exr", "sxr", "nxr", "wxr"};

constexpr LineType n = LineType::kNone, c = LineType::kContinuous, s = LineType::kStriped;

LaneProperties lines(LineType left, LineType right) {
  LaneProperties p;
  p.line_types = {left, right};
  return p;
}

// The ring: `lanes` lanes of radius `radius` + 4 i [m], each lane's eight
// arcs in turn in highway-env's order, continuous outer lines, striped
// between lanes.
void add_ring(double radius, int lanes, RoadNetwork* net) {
  struct Arc {
    const char *from, *to;
    double start, end;  // [deg]
  };
  const Arc arcs[8] = {{"se", "ex", 90 - kAlpha, kAlpha},          {"ex", "ee", kAlpha, -kAlpha},
                       {"ee", "nx", -kAlpha, -90 + kAlpha},        {"nx", "ne", -90 + kAlpha, -90 - kAlpha},
                       {"ne", "wx", -90 - kAlpha, -180 + kAlpha},  {"wx", "we", -180 + kAlpha, -180 - kAlpha},
                       {"we", "sx", 180 - kAlpha, 90 + kAlpha},    {"sx", "se", 90 + kAlpha, 90 - kAlpha}};
  for (int lane = 0; lane < lanes; ++lane) {
    const LaneProperties ring = lines(lane == 0 ? c : n, lane == lanes - 1 ? c : s);
    for (const Arc& arc : arcs) {
      net->add_lane(arc.from, arc.to,
                    Lane::circular({0, 0}, radius + 4 * lane, deg2rad(arc.start), deg2rad(arc.end), false, ring));
    }
  }
}

// A vehicle of class `driver` `s` along `lane` at `speed`, routed to exit
// `exit` (an index into kDestinations), its behaviour drawn (randomize_behavior).
Vehicle routed_vehicle(const RoadNetwork& road, LaneId lane, double s, double speed, int exit, DriverClass driver,
                       NumpyGenerator* rng) {
  Vehicle v = make_on_lane(road, lane, s, speed);
  v.route = road.plan_route(v.lane, kDestinations[exit]);
  randomize_behavior(driver, rng, &v);
  return v;
}

// The ego, an MDPVehicle of `target_speeds` at `s` along (ser, ses, 0),
// heading as the lane at `heading_s`, 8 m/s, routed to nxs.
Vehicle roundabout_ego(const RoadNetwork& road, double s, double heading_s, const std::vector<double>& target_speeds) {
  const Lane& lane = road.lane(road.lane_id("ser", "ses", 0));
  Vehicle ego = make_vehicle(road, lane.position(s, 0.0), lane.heading_at(heading_s), 8.0);
  make_ego(target_speeds, &ego);
  ego.route = road.plan_route(ego.lane, "nxs");
  return ego;
}

}  // namespace

RoadNetwork roundabout_road() {
  RoadNetwork net;
  add_ring(20, 2, &net);
  // access roads: (r)oad / (s)ine
  constexpr double access = 170, dev = 85, a = 5;  // [m]
  constexpr double delta_st = 0.2 * dev, delta_en = dev - delta_st;
  const double w = 2 * kPi / dev;
  const LaneProperties entry = lines(s, c), exit = lines(n, c), sine = lines(c, c);
  net.add_lane("ser", "ses", Lane::straight({2, access}, {2, dev / 2}, entry));
  net.add_lane("ses", "se", Lane::sine({2 + a, dev / 2}, {2 + a, dev / 2 - delta_st}, a, w, -kPi / 2, sine));
  net.add_lane("sx", "sxs", Lane::sine({-2 - a, -dev / 2 + delta_en}, {-2 - a, dev / 2}, a, w, -kPi / 2 + w * delta_en, sine));
  net.add_lane("sxs", "sxr", Lane::straight({-2, dev / 2}, {-2, access}, exit));
  net.add_lane("eer", "ees", Lane::straight({access, -2}, {dev / 2, -2}, entry));
  net.add_lane("ees", "ee", Lane::sine({dev / 2, -2 - a}, {dev / 2 - delta_st, -2 - a}, a, w, -kPi / 2, sine));
  net.add_lane("ex", "exs", Lane::sine({-dev / 2 + delta_en, 2 + a}, {dev / 2, 2 + a}, a, w, -kPi / 2 + w * delta_en, sine));
  net.add_lane("exs", "exr", Lane::straight({dev / 2, 2}, {access, 2}, exit));
  net.add_lane("ner", "nes", Lane::straight({-2, -access}, {-2, -dev / 2}, entry));
  net.add_lane("nes", "ne", Lane::sine({-2 - a, -dev / 2}, {-2 - a, -dev / 2 + delta_st}, a, w, -kPi / 2, sine));
  net.add_lane("nx", "nxs", Lane::sine({2 + a, dev / 2 - delta_en}, {2 + a, -dev / 2}, a, w, -kPi / 2 + w * delta_en, sine));
  net.add_lane("nxs", "nxr", Lane::straight({2, -dev / 2}, {2, -access}, exit));
  net.add_lane("wer", "wes", Lane::straight({-access, 2}, {-dev / 2, 2}, entry));
  net.add_lane("wes", "we", Lane::sine({-dev / 2, 2 + a}, {-dev / 2 + delta_st, 2 + a}, a, w, -kPi / 2, sine));
  net.add_lane("wx", "wxs", Lane::sine({dev / 2 - delta_en, -2 - a}, {-dev / 2, -2 - a}, a, w, -kPi / 2 + w * delta_en, sine));
  net.add_lane("wxs", "wxr", Lane::straight({-dev / 2, -2}, {-access, -2}, exit));
  return net;
}

RoadNetwork roundabout_generic_road(double radius, int lanes) {
  RoadNetwork net;
  add_ring(radius, lanes, &net);
  const double outer = radius + 4 * (lanes - 1);
  // the outer lane's point at `degrees`
  auto pt = [outer](double degrees) {
    const double rad = deg2rad(degrees);
    return Vec2{outer * std::cos(rad), outer * std::sin(rad)};
  };
  const Vec2 p_se = pt(90 - kAlpha), p_ex = pt(kAlpha), p_ee = pt(-kAlpha), p_nx = pt(-90 + kAlpha);
  const Vec2 p_ne = pt(-90 - kAlpha), p_wx = pt(-180 + kAlpha), p_we = pt(180 - kAlpha), p_sx = pt(90 + kAlpha);
  const double dev = std::max(100.0, 2 * outer + 40.0), access = dev + 40.0;  // [m]
  const LaneProperties entry = lines(s, c), exit = lines(n, c), sine = lines(c, c);
  // each sine lane: half a period between the approach (x or y = +-2) and the ring point
  auto sine_lane = [&sine](Vec2 start, Vec2 end, double amplitude, double half_period) {
    return Lane::sine(start, end, amplitude, kPi / half_period, -kPi / 2, sine);
  };
  double a;
  a = (p_se.x - 2) / 2;  // south entry
  net.add_lane("ser", "ses", Lane::straight({2, access}, {2, dev / 2}, entry));
  net.add_lane("ses", "se", sine_lane({2 + a, dev / 2}, {2 + a, p_se.y}, a, dev / 2 - p_se.y));
  a = (p_sx.x + 2) / 2;  // south exit
  net.add_lane("sx", "sxs", sine_lane({p_sx.x - a, p_sx.y}, {p_sx.x - a, dev / 2}, a, dev / 2 - p_sx.y));
  net.add_lane("sxs", "sxr", Lane::straight({-2, dev / 2}, {-2, access}, exit));
  a = (-2 - p_ee.y) / 2;  // east entry
  net.add_lane("eer", "ees", Lane::straight({access, -2}, {dev / 2, -2}, entry));
  net.add_lane("ees", "ee", sine_lane({dev / 2, -2 - a}, {p_ee.x, -2 - a}, a, dev / 2 - p_ee.x));
  a = (2 - p_ex.y) / 2;  // east exit
  net.add_lane("ex", "exs", sine_lane({p_ex.x, p_ex.y + a}, {dev / 2, p_ex.y + a}, a, dev / 2 - p_ex.x));
  net.add_lane("exs", "exr", Lane::straight({dev / 2, 2}, {access, 2}, exit));
  a = (-2 - p_ne.x) / 2;  // north entry
  net.add_lane("ner", "nes", Lane::straight({-2, -access}, {-2, -dev / 2}, entry));
  net.add_lane("nes", "ne", sine_lane({-2 - a, -dev / 2}, {-2 - a, p_ne.y}, a, p_ne.y - (-dev / 2)));
  a = (2 - p_nx.x) / 2;  // north exit
  net.add_lane("nx", "nxs", sine_lane({p_nx.x + a, p_nx.y}, {p_nx.x + a, -dev / 2}, a, p_nx.y - (-dev / 2)));
  net.add_lane("nxs", "nxr", Lane::straight({2, -dev / 2}, {2, -access}, exit));
  a = (p_we.y - 2) / 2;  // west entry
  net.add_lane("wer", "wes", Lane::straight({-access, 2}, {-dev / 2, 2}, entry));
  net.add_lane("wes", "we", sine_lane({-dev / 2, 2 + a}, {p_we.x, 2 + a}, a, p_we.x - (-dev / 2)));
  a = (p_wx.y + 2) / 2;  // west exit
  net.add_lane("wx", "wxs", sine_lane({p_wx.x, p_wx.y - a}, {-dev / 2, p_wx.y - a}, a, p_wx.x - (-dev / 2)));
  net.add_lane("wxs", "wxr", Lane::straight({-dev / 2, -2}, {-access, -2}, exit));
  return net;
}

std::vector<Vehicle> roundabout_scene(const RoadNetwork& road, const std::vector<double>& target_speeds,
                                      std::optional<int> incoming_destination, NumpyGenerator* rng,
                                      DriverClass drivers) {
  constexpr double kPositionDeviation = 2, kSpeedDeviation = 2;  // [m], [m/s]
  std::vector<Vehicle> vehicles = {roundabout_ego(road, 125.0, 140.0, target_speeds)};
  // an other vehicle near `s` along `lane`, routed to `destination` (drawn when empty)
  auto add = [&](LaneId lane, double s, std::optional<int> destination) {
    const double at = s + rng->normal() * kPositionDeviation;
    const double speed = 16.0 + rng->normal() * kSpeedDeviation;
    const int exit = destination ? *destination : static_cast<int>(rng->choice(kRoundaboutDestinations));
    vehicles.push_back(routed_vehicle(road, lane, at, speed, exit, drivers, rng));
  };
  add(road.lane_id("we", "sx", 1), 5.0, incoming_destination);
  for (const int i : {1, -1}) add(road.lane_id("we", "sx", 0), 20.0 * i, std::nullopt);
  add(road.lane_id("eer", "ees", 0), 50.0, std::nullopt);
  return vehicles;
}

std::vector<Vehicle> roundabout_generic_scene(const RoadNetwork& road, int vehicles_count,
                                              const std::vector<double>& target_speeds,
                                              std::optional<int> destination, NumpyGenerator* rng,
                                              DriverClass drivers) {
  constexpr double kSpeedDeviation = 2;  // [m/s]
  constexpr double kSafeDistance = 7;    // [m] between the points of placed vehicles
  constexpr int kTries = 10;
  struct Road {
    const char *from, *to;
  };
  constexpr Road kSpawnRoads[] = {{"we", "sx"},   {"sx", "se"},   {"ee", "nx"},  {"nx", "ne"},
                                  {"eer", "ees"}, {"ner", "nes"}, {"wer", "wes"}};
  constexpr int kSpawnRoadCount = sizeof(kSpawnRoads) / sizeof(kSpawnRoads[0]);
  const Lane& ego_lane = road.lane(road.lane_id("ser", "ses", 0));
  const double ego_s = ego_lane.length() - 2.5;
  std::vector<Vehicle> vehicles = {roundabout_ego(road, ego_s, ego_s, target_speeds)};
  std::vector<Vec2> placed = {ego_lane.position(ego_s, 0.0)};
  for (int k = 0; k < vehicles_count; ++k) {
    for (int attempt = 0; attempt < kTries; ++attempt) {
      const Road spawn = kSpawnRoads[rng->choice(kSpawnRoadCount)];
      const LaneId first = road.lane_id(spawn.from, spawn.to, 0);
      const LaneId lane = first + static_cast<int>(rng->choice(road.lanes_on_road(first)));
      const Lane& l = road.lane(lane);
      const double s = rng->uniform(5.0, std::max(5.0, l.length() - 5.0));
      const Vec2 p = l.position(s, 0.0);
      // np.linalg.norm(p - q) < 7: too close
      const bool clear = std::none_of(placed.begin(), placed.end(), [p](Vec2 q) {
        const double dx = p.x - q.x, dy = p.y - q.y;
        return std::sqrt(dx * dx + dy * dy) < kSafeDistance;
      });
      if (!clear) continue;
      const double speed = 14.0 + rng->normal() * kSpeedDeviation;
      const int exit = destination ? *destination : static_cast<int>(rng->choice(kRoundaboutGenericDestinations));
      vehicles.push_back(routed_vehicle(road, lane, s, speed, exit, drivers, rng));
      placed.push_back(p);
      break;
    }
  }
  return vehicles;
}

namespace {

// RoundaboutEnv's reward and end on `road`, with roundabout-v0's scene.
class RoundaboutRules : public ScenarioRules {
 public:
  explicit RoundaboutRules(RoadNetwork road) : ScenarioRules(std::make_shared<const RoadNetwork>(std::move(road))) {}

  const std::vector<RewardTermName>& reward_term_names() const override {
    static const std::vector<RewardTermName> names = {{"collision_reward", &RewardTerms::collision},
                                                      {"high_speed_reward", &RewardTerms::high_speed},
                                                      {"lane_change_reward", &RewardTerms::lane_change},
                                                      {"on_road_reward", &RewardTerms::on_road}};
    return names;
  }

  std::vector<Vehicle> make_scene(const EnvConfig& config, NumpyGenerator* rng) const override {
    return roundabout_scene(*road(), config.target_speeds, config.incoming_vehicle_destination, rng,
                            config.other_vehicles_type);
  }

  // RoundaboutEnv._rewards.
  RewardTerms reward_terms(const EnvState& state, const EnvConfig& /*config*/, const TakenAction& action) const override {
    const Vehicle& ego = state.vehicles.front();
    RewardTerms terms;
    terms.collision = ego.crashed ? 1.0 : 0.0;
    // MDPVehicle.DEFAULT_TARGET_SPEEDS has 3 speeds, whatever the env's
    // MDPVehicle.get_speed_index: the ego's, or a plain Vehicle's speed on the default target speeds
    terms.high_speed = (ego.controlled ? ego.speed_index : speed_to_index(kDefaultTargetSpeeds, ego.speed)) / 2.0;
    terms.lane_change = action.id == kLaneLeft || action.id == kLaneRight ? 1.0 : 0.0;
    terms.on_road = road()->lane(ego.lane).on_lane(ego.position()) ? 1.0 : 0.0;
    return terms;
  }

  // RoundaboutEnv._reward: weighted, normalised, times on_road.
  StepOutcome outcome(const EnvState& state, const EnvConfig& c, const RewardTerms& terms) const override {
    double reward = c.collision_reward * terms.collision + c.high_speed_reward * terms.high_speed +
                    c.lane_change_reward * terms.lane_change;
    if (c.normalize_reward) reward = lmap(reward, c.collision_reward, c.high_speed_reward, 0, 1);
    return {reward * terms.on_road, state.vehicles.front().crashed, state.time >= c.duration};
  }
};

// RoundaboutGenericEnv(RoundaboutEnv): its own scene.
class RoundaboutGenericRules final : public RoundaboutRules {
 public:
  using RoundaboutRules::RoundaboutRules;

  std::vector<Vehicle> make_scene(const EnvConfig& config, NumpyGenerator* rng) const override {
    return roundabout_generic_scene(*road(), config.vehicles_count, config.target_speeds,
                                    config.incoming_vehicle_destination, rng, config.other_vehicles_type);
  }
};

}  // namespace

std::unique_ptr<const ScenarioRules> make_roundabout_rules(const EnvConfig& config) {
  if (config.scenario != Scenario::kRoundaboutGeneric) return std::make_unique<const RoundaboutRules>(roundabout_road());
  return std::make_unique<const RoundaboutGenericRules>(
      roundabout_generic_road(config.roundabout_radius, config.roundabout_lanes));
}

}  // namespace sarad::sim
