#include "sim/roundabout.h"

#include "sim/action.h"
#include "sim/traffic.h"

namespace sarad::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// np.deg2rad
double deg2rad(double degrees) { return degrees * (kPi / 180.0); }

constexpr const char* kDestinations[kRoundaboutDestinations] = {"exr", "sxr", "nxr"};

}  // namespace

RoadNetwork roundabout_road() {
  constexpr double kRadius = 20, kAlpha = 24;  // [m], [deg]
  const Vec2 center = {0, 0};
  constexpr LineType n = LineType::kNone, c = LineType::kContinuous, s = LineType::kStriped;
  auto lines = [](LineType left, LineType right) {
    LaneProperties p;
    p.line_types = {left, right};
    return p;
  };
  RoadNetwork net;
  const double radii[2] = {kRadius, kRadius + 4};
  const LaneProperties ring[2] = {lines(c, s), lines(n, c)};
  // the ring's eight arcs, in highway-env's order, each from -> to with its phases [deg]
  struct Arc {
    const char *from, *to;
    double start, end;
  };
  const Arc arcs[8] = {{"se", "ex", 90 - kAlpha, kAlpha},          {"ex", "ee", kAlpha, -kAlpha},
                       {"ee", "nx", -kAlpha, -90 + kAlpha},        {"nx", "ne", -90 + kAlpha, -90 - kAlpha},
                       {"ne", "wx", -90 - kAlpha, -180 + kAlpha},  {"wx", "we", -180 + kAlpha, -180 - kAlpha},
                       {"we", "sx", 180 - kAlpha, 90 + kAlpha},    {"sx", "se", 90 + kAlpha, 90 - kAlpha}};
  for (int lane = 0; lane < 2; ++lane) {
    for (const Arc& arc : arcs) {
      net.add_lane(arc.from, arc.to,
                   Lane::circular(center, radii[lane], deg2rad(arc.start), deg2rad(arc.end), false, ring[lane]));
    }
  }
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

std::vector<Vehicle> roundabout_scene(const RoadNetwork& road, const std::vector<double>& target_speeds,
                                      std::optional<int> incoming_destination, NumpyGenerator* rng) {
  constexpr double kPositionDeviation = 2, kSpeedDeviation = 2;  // [m], [m/s]
  std::vector<Vehicle> vehicles;
  const Lane& ego_lane = road.lane(road.lane_id("ser", "ses", 0));
  Vehicle ego = make_vehicle(road, ego_lane.position(125.0, 0.0), ego_lane.heading_at(140.0), 8.0);
  make_ego(target_speeds, &ego);
  ego.route = road.plan_route(ego.lane, "nxs");
  vehicles.push_back(ego);
  // an other vehicle near `s` along `lane`, routed to `destination` (drawn when empty)
  auto add = [&](LaneId lane, double s, std::optional<int> destination) {
    const double at = s + rng->normal() * kPositionDeviation;
    const double speed = 16.0 + rng->normal() * kSpeedDeviation;
    Vehicle v = make_on_lane(road, lane, at, speed);
    const int exit = destination ? *destination : static_cast<int>(rng->choice(kRoundaboutDestinations));
    v.route = road.plan_route(v.lane, kDestinations[exit]);
    v.delta = rng->uniform(3.5, 4.5);  // randomize_behavior
    vehicles.push_back(v);
  };
  add(road.lane_id("we", "sx", 1), 5.0, incoming_destination);
  for (const int i : {1, -1}) add(road.lane_id("we", "sx", 0), 20.0 * i, std::nullopt);
  add(road.lane_id("eer", "ees", 0), 50.0, std::nullopt);
  return vehicles;
}

namespace {

class RoundaboutRules final : public ScenarioRules {
 public:
  RoundaboutRules() : ScenarioRules(std::make_shared<const RoadNetwork>(roundabout_road())) {}

  const std::vector<RewardTermName>& reward_term_names() const override {
    static const std::vector<RewardTermName> names = {{"collision_reward", &RewardTerms::collision},
                                                      {"high_speed_reward", &RewardTerms::high_speed},
                                                      {"lane_change_reward", &RewardTerms::lane_change},
                                                      {"on_road_reward", &RewardTerms::on_road}};
    return names;
  }

  std::vector<Vehicle> make_scene(const EnvConfig& config, NumpyGenerator* rng) const override {
    return roundabout_scene(*road(), config.target_speeds, config.incoming_vehicle_destination, rng);
  }

  // RoundaboutEnv._rewards.
  RewardTerms reward_terms(const EnvState& state, const EnvConfig& /*config*/, int action) const override {
    const Vehicle& ego = state.vehicles.front();
    RewardTerms terms;
    terms.collision = ego.crashed ? 1.0 : 0.0;
    // MDPVehicle.DEFAULT_TARGET_SPEEDS has 3 speeds, whatever the env's
    terms.high_speed = ego.speed_index / 2.0;
    terms.lane_change = action == kLaneLeft || action == kLaneRight ? 1.0 : 0.0;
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

}  // namespace

std::unique_ptr<const ScenarioRules> make_roundabout_rules(const EnvConfig& /*config*/) {
  return std::make_unique<const RoundaboutRules>();
}

}  // namespace sarad::sim
