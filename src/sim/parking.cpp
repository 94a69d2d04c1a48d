#include "sim/parking.h"

#include <algorithm>
#include <cmath>

#include "sim/observation.h"
#include "sim/traffic.h"

namespace sarad::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kSpots = 14;                 // per row
constexpr double kSpotWidth = 4;           // [m]
constexpr double kSpotOffset = 10;         // [m] |y| where a row's spots start
constexpr double kSpotLength = 8;          // [m]
constexpr double kParkedLongitudinal = 4;  // [m] along its spot
constexpr double kWallsWidth = 70, kWallsHeight = 42, kWallThickness = 1;  // [m]
// PARKING_OBS's features and scales
constexpr Feature kGoalFeatures[kParkingGoalFeatures] = {Feature::kX,  Feature::kY,   Feature::kVx,
                                                         Feature::kVy, Feature::kCosH, Feature::kSinH};
constexpr ParkingGoal kGoalScales = {100, 100, 5, 5, 1, 1};

Vehicle make_wall(const RoadNetwork& road, Vec2 position, double heading, double length) {
  Vehicle wall = make_obstacle(road, position);
  wall.heading = heading;
  wall.cos_heading = std::cos(heading);
  wall.sin_heading = std::sin(heading);
  wall.lane = wall.target_lane = road.closest_lane(position, heading);
  wall.length = length;
  wall.width = kWallThickness;
  return wall;
}

}  // namespace

RoadNetwork parking_road() {
  RoadNetwork net;
  LaneProperties spot;
  spot.width = kSpotWidth;
  spot.line_types = {LineType::kContinuous, LineType::kContinuous};
  for (int k = 0; k < kSpots; ++k) {
    const double x = (k + 1 - kSpots / 2) * (kSpotWidth + 0) - kSpotWidth / 2;
    net.add_lane("a", "b", Lane::straight({x, kSpotOffset}, {x, kSpotOffset + kSpotLength}, spot));
    net.add_lane("b", "c", Lane::straight({x, -kSpotOffset}, {x, -kSpotOffset - kSpotLength}, spot));
  }
  return net;
}

std::vector<Vehicle> parking_scene(const RoadNetwork& road, const EnvConfig& config, NumpyGenerator* rng) {
  // empty_spots: every lane in graph order (lanes_dict)
  std::vector<LaneId> empty_spots;
  for (LaneId id = 0; id < road.lane_count(); ++id) empty_spots.push_back(id);
  auto take = [&](size_t at) {
    const LaneId spot = empty_spots[at];
    empty_spots.erase(empty_spots.begin() + static_cast<std::ptrdiff_t>(at));
    return spot;
  };
  std::vector<Vehicle> vehicles;
  // the ego: controlled_vehicles = 1, so x0 = (0 - 1 // 2) * 10 = 0
  Vehicle ego = make_vehicle(road, {0.0, 0.0}, 2.0 * kPi * rng->uniform(0, 1), 0.0);
  ego.is_ego = true;
  vehicles.push_back(ego);
  take(static_cast<size_t>(std::find(empty_spots.begin(), empty_spots.end(), ego.lane) - empty_spots.begin()));
  // the goal
  const Lane& goal_lane = road.lane(take(static_cast<size_t>(rng->choice(static_cast<int64_t>(empty_spots.size())))));
  Vehicle goal = make_obstacle(road, goal_lane.position(goal_lane.length() / 2, 0));
  goal.heading = goal_lane.heading_at(goal_lane.length() / 2);
  goal.cos_heading = std::cos(goal.heading);
  goal.sin_heading = std::sin(goal.heading);
  goal.lane = goal.target_lane = road.closest_lane(goal.position(), goal.heading);
  goal.is_landmark = true;
  // the parked vehicles, before the goal in the list (road.vehicles come before road.objects)
  for (int k = 0; k < config.vehicles_count && !empty_spots.empty(); ++k) {
    const LaneId spot = take(static_cast<size_t>(rng->choice(static_cast<int64_t>(empty_spots.size()))));
    Vehicle parked = make_on_lane(road, spot, kParkedLongitudinal, 0.0);
    make_plain_vehicle(&parked);  // highway-env's Vehicle: it never acts

    vehicles.push_back(parked);
  }
  vehicles.push_back(goal);
  if (config.add_walls) {
    for (const double y : {-kWallsHeight / 2, kWallsHeight / 2})
      vehicles.push_back(make_wall(road, {0, y}, 0, kWallsWidth));
    for (const double x : {-kWallsWidth / 2, kWallsWidth / 2})
      vehicles.push_back(make_wall(road, {x, 0}, kPi / 2, kWallsHeight));
  }
  return vehicles;
}

ParkingGoal parking_goal_features(const Vehicle& v, const RoadNetwork& road) {
  ParkingGoal out;
  for (int k = 0; k < kParkingGoalFeatures; ++k) out[k] = vehicle_feature(kGoalFeatures[k], v, v, false, road) / kGoalScales[k];
  return out;
}

double parking_goal_reward(const ParkingGoal& achieved, const ParkingGoal& desired,
                           const std::vector<double>& reward_weights) {
  double weighted = 0;
  for (int k = 0; k < kParkingGoalFeatures; ++k) weighted += std::fabs(achieved[k] - desired[k]) * reward_weights[k];
  return -std::pow(weighted, 0.5);
}

const Vehicle& parking_goal(const std::vector<Vehicle>& vehicles) {
  return *std::find_if(vehicles.begin(), vehicles.end(), [](const Vehicle& v) { return v.is_landmark; });
}

namespace {

class ParkingRules final : public ScenarioRules {
 public:
  ParkingRules() : ScenarioRules(std::make_shared<const RoadNetwork>(parking_road())) {}

  // ParkingEnv has no _rewards: its info has no "rewards"
  const std::vector<RewardTermName>& reward_term_names() const override {
    static const std::vector<RewardTermName> names;
    return names;
  }

  std::vector<Vehicle> make_scene(const EnvConfig& config, NumpyGenerator* rng) const override {
    return parking_scene(*road(), config, rng);
  }

  RewardTerms reward_terms(const EnvState& state, const EnvConfig& c, const TakenAction& /*action*/) const override {
    const Vehicle& ego = state.vehicles.front();
    RewardTerms terms;
    terms.collision = ego.crashed ? 1.0 : 0.0;
    terms.goal_proximity = parking_goal_reward(parking_goal_features(ego, *state.road),
                                               parking_goal_features(parking_goal(state.vehicles), *state.road),
                                               c.reward_weights);
    return terms;
  }

  // _reward: compute_reward + collision_reward x crashed; _is_success:
  // compute_reward > -success_goal_reward; terminated on a crash or success.
  StepOutcome outcome(const EnvState& state, const EnvConfig& c, const RewardTerms& terms) const override {
    const bool success = terms.goal_proximity > -c.success_goal_reward;
    StepOutcome out{terms.goal_proximity + c.collision_reward * terms.collision,
                    state.vehicles.front().crashed || success, state.time >= c.duration};
    out.is_success = success;
    return out;
  }

  bool success_in_reset_info() const override { return true; }  // ParkingEnv._info adds it
};

}  // namespace

std::unique_ptr<const ScenarioRules> make_parking_rules(const EnvConfig& /*config*/) {
  return std::make_unique<const ParkingRules>();
}

}  // namespace sarad::sim
