#include "sim/state_io.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

#include "base/binary_io.h"
#include "sim/collision.h"

namespace sarad::sim {
namespace {

// v2 writes every field of the vehicles and the generator one by one, so
// equal states are equal bytes (v1 wrote the structs with their padding,
// whatever the padding held); v3 adds is_obstacle, v4 each vehicle's route,
// v5 enable_lane_change, v6 is_yielding, v7 controlled, v8 each vehicle's
// driver class (and a LinearVehicle's parameters), v9 the ego's bicycle
// state, the AttributesObservation and the reference lane (lane-keeping),
// v10 is_landmark and each vehicle's length and width (before: 2 x 2 m
// objects, 5 x 2 m vehicles), v11 GrayscaleObservation's frame stack.
constexpr uint32_t kStateVersion = 11;
constexpr uint32_t kBicycleStateVersion = 9;  // the first with the bicycle state
constexpr uint32_t kFramesStateVersion = 11;  // the first with the frame stack
constexpr uint64_t kMaxFrameBytes = 100'000'000;  // the largest stack a config allows
constexpr uint32_t kRoutesStateVersion = 4;  // the first with routes
constexpr uint32_t kDriverClassStateVersion = 8;  // the first with driver classes
constexpr uint32_t kObjectSizeStateVersion = 10;  // the first with sizes
constexpr uint32_t kNoObjectsStateVersion = 2;
constexpr uint32_t kStructStateVersion = 1;
constexpr uint64_t kMaxVehicles = 1 << 20;
constexpr uint32_t kMaxRouteSteps = 1 << 16;

// Every field of Vehicle in the stream's order (v2's fields, then each
// version's additions), for writing (V = const Vehicle) and reading
// (V = Vehicle): the one list both directions share, as of state `version`
// (2 to 11; the route follows them, from v4, then the driver class, from v8).
template <typename V, typename Doubles, typename Ints, typename Bools>
void each_field(V& v, uint32_t version, Doubles&& doubles, Ints&& ints, Bools&& bools) {
  doubles(v.x), doubles(v.y), doubles(v.heading), doubles(v.speed), doubles(v.cos_heading), doubles(v.sin_heading);
  doubles(v.steering), doubles(v.acceleration);
  ints(v.lane), ints(v.target_lane);
  doubles(v.target_speed);
  ints(v.speed_index);
  bools(v.crashed), bools(v.check_collisions), bools(v.has_impact);
  doubles(v.impact_x), doubles(v.impact_y), doubles(v.delta), doubles(v.timer);
  bools(v.is_ego);
  if (version >= 3) bools(v.is_obstacle);
  if (version >= 5) bools(v.enable_lane_change);
  if (version >= 6) bools(v.is_yielding);
  if (version >= 7) bools(v.controlled);
  // length and width: floats, written as doubles
  if (version >= kObjectSizeStateVersion) bools(v.is_landmark), doubles(v.length), doubles(v.width);
}

// Vehicle as v1 wrote it: the struct of then, before Vehicle held its lane
// coordinates (recomputed by the env on restore).
struct VehicleV1 {
  double x, y, heading, speed, cos_heading, sin_heading, steering, acceleration;
  int lane, target_lane;
  double target_speed;
  int speed_index;
  bool crashed, check_collisions, has_impact;
  double impact_x, impact_y, delta, timer;
  bool is_ego;
};
static_assert(sizeof(VehicleV1) == 128, "v1's layout on x86-64");

Vehicle from_v1(const VehicleV1& old) {
  Vehicle v;
  v.x = old.x, v.y = old.y, v.heading = old.heading, v.speed = old.speed;
  v.cos_heading = old.cos_heading, v.sin_heading = old.sin_heading, v.steering = old.steering;
  v.acceleration = old.acceleration, v.lane = old.lane, v.target_lane = old.target_lane;
  v.target_speed = old.target_speed, v.speed_index = old.speed_index, v.crashed = old.crashed;
  v.check_collisions = old.check_collisions, v.has_impact = old.has_impact, v.impact_x = old.impact_x;
  v.impact_y = old.impact_y, v.delta = old.delta, v.timer = old.timer, v.is_ego = old.is_ego;
  return v;
}

bool read_flag(std::istream& in) {
  const auto byte = read_pod<uint8_t>(in);
  if (byte > 1) throw CorruptData("env state: a flag is neither 0 nor 1");
  return byte == 1;
}

}  // namespace

void write_state(std::ostream& out, const EnvState& state) {
  write_pod(out, kStateVersion);
  write_pod<uint64_t>(out, state.vehicles.size());
  for (const Vehicle& v : state.vehicles) {
    each_field(
        v, kStateVersion, [&](double x) { write_pod(out, x); }, [&](int x) { write_pod<int32_t>(out, x); },
        [&](bool x) { write_pod<uint8_t>(out, x); });
    write_pod<uint32_t>(out, static_cast<uint32_t>(v.route.size()));
    for (const LaneIndex& step : v.route) {
      write_pod<int32_t>(out, step.from);
      write_pod<int32_t>(out, step.to);
      write_pod<int32_t>(out, step.id);
    }
    write_pod<uint8_t>(out, static_cast<uint8_t>(v.driver));
    if (v.driver != DriverClass::kIdm) {
      for (const double x : v.linear->acceleration) write_pod(out, x);
      for (const double x : v.linear->steering) write_pod(out, x);
    }
  }
  write_pod(out, state.time);
  write_pod(out, state.steps);
  const Pcg64State rng = state.rng.state();
  write_pod(out, rng.state);
  write_pod(out, rng.inc);
  write_pod<uint8_t>(out, rng.has_uint32);
  write_pod(out, rng.uinteger);
  write_pod(out, state.bicycle.lateral_speed);
  write_pod(out, state.bicycle.yaw_rate);
  for (const double x : state.attribute_observation) write_pod(out, x);
  write_pod<int32_t>(out, state.reference_lane);
  write_vector(out, state.frames);
}

EnvState read_state(std::istream& in) {
  EnvState state;
  const auto version = read_pod<uint32_t>(in);
  if (version >= kNoObjectsStateVersion && version <= kStateVersion) {
    const auto count = read_pod<uint64_t>(in);
    if (count > kMaxVehicles) throw CorruptData("implausible vehicle count " + std::to_string(count));
    state.vehicles.resize(count);
    for (Vehicle& v : state.vehicles) {
      each_field(
          v, version, [&](auto& x) { x = static_cast<std::remove_reference_t<decltype(x)>>(read_pod<double>(in)); },
          [&](int& x) { x = read_pod<int32_t>(in); }, [&](bool& x) { x = read_flag(in); });
      if (version < kObjectSizeStateVersion && v.is_obstacle) v.length = v.width = kObstacleSize;
      if (version < kRoutesStateVersion) continue;
      const auto steps = read_pod<uint32_t>(in);
      if (steps > kMaxRouteSteps) throw CorruptData("implausible route length " + std::to_string(steps));
      v.route.resize(steps);
      for (LaneIndex& step : v.route) {
        step.from = read_pod<int32_t>(in);
        step.to = read_pod<int32_t>(in);
        step.id = read_pod<int32_t>(in);
      }
      if (version < kDriverClassStateVersion) continue;
      const auto driver = read_pod<uint8_t>(in);
      if (driver > static_cast<uint8_t>(DriverClass::kDefensive)) throw CorruptData("env state: unknown driver class");
      v.driver = static_cast<DriverClass>(driver);
      if (v.driver == DriverClass::kIdm) continue;
      LinearParameters parameters;
      for (double& x : parameters.acceleration) x = read_pod<double>(in);
      for (double& x : parameters.steering) x = read_pod<double>(in);
      v.linear = std::make_shared<const LinearParameters>(parameters);
    }
  } else if (version == kStructStateVersion) {  // checkpoints and datasets written before v2
    if (read_pod<uint32_t>(in) != sizeof(VehicleV1)) throw CorruptData("env state from another build");
    for (const VehicleV1& v : read_vector<VehicleV1>(in, kMaxVehicles)) state.vehicles.push_back(from_v1(v));
  } else {
    throw CorruptData("unknown env state version");
  }
  if (state.vehicles.empty()) throw CorruptData("env state without vehicles");
  state.time = read_pod<double>(in);
  state.steps = read_pod<int64_t>(in);
  if (version == kStructStateVersion) {
    state.rng.set_state(read_pod<Pcg64State>(in));
  } else {
    Pcg64State rng;
    rng.state = read_pod<unsigned __int128>(in);
    rng.inc = read_pod<unsigned __int128>(in);
    rng.has_uint32 = read_flag(in);
    rng.uinteger = read_pod<uint32_t>(in);
    state.rng.set_state(rng);
  }
  if (version >= kBicycleStateVersion) {
    state.bicycle.lateral_speed = read_pod<double>(in);
    state.bicycle.yaw_rate = read_pod<double>(in);
    for (double& x : state.attribute_observation) x = read_pod<double>(in);
    state.reference_lane = read_pod<int32_t>(in);
  }
  if (version >= kFramesStateVersion) state.frames = read_vector<uint8_t>(in, kMaxFrameBytes);
  return state;
}

namespace {

// value in the shortest form a stream gives (5, 0.5, 1e+09), for messages
std::string number(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

}  // namespace

std::string vehicle_problem(const Vehicle& v, const RoadNetwork& road, const VehicleLimits& limits) {
  const std::pair<const char*, double> numbers[] = {
      {"x", v.x},           {"y", v.y},           {"heading", v.heading},         {"speed", v.speed},
      {"cos_heading", v.cos_heading}, {"sin_heading", v.sin_heading}, {"steering", v.steering},
      {"acceleration", v.acceleration}, {"target_speed", v.target_speed}, {"impact_x", v.impact_x},
      {"impact_y", v.impact_y}, {"delta", v.delta},  {"timer", v.timer}};
  for (const auto& [field, value] : numbers) {
    if (!std::isfinite(value)) return std::string(field) + " is not a finite number";
  }
  if (!(v.length > 0 && v.width > 0 && std::isfinite(v.length) && std::isfinite(v.width)))
    return "length and width are not finite sizes > 0";
  if (v.is_landmark && !v.is_obstacle) return "is a landmark but not a road object";
  if ((v.driver != DriverClass::kIdm) != (v.linear != nullptr))
    return std::string(driver_class_path(v.driver)) + (v.linear ? " has" : " lacks") + " linear parameters";
  if (v.linear) {
    for (const double x : {v.linear->acceleration[0], v.linear->acceleration[1], v.linear->acceleration[2],
                           v.linear->steering[0], v.linear->steering[1]}) {
      if (!std::isfinite(x)) return "a linear parameter is not a finite number";
    }
  }
  for (const auto& [field, value] : {std::pair{"speed", v.speed}, std::pair{"target_speed", v.target_speed}}) {
    if (value < limits.speeds.min || value > limits.speeds.max)
      return std::string(field) + " " + number(value) + " m/s is outside highway-env's vehicle limits [" +
             number(limits.speeds.min) + ", " + number(limits.speeds.max) + "]";
  }
  for (const auto& [field, value] : {std::pair{"lane", v.lane}, std::pair{"target_lane", v.target_lane}}) {
    if (value < 0 || value >= road.lane_count())
      return std::string(field) + " " + std::to_string(value) + " is not on a " + std::to_string(road.lane_count()) +
             "-lane road";
  }
  if (!limits.off_road && !road.lane(road.closest_lane(v.position(), v.heading)).on_lane(v.position()))
    return "position (" + number(v.x) + ", " + number(v.y) + ") m is off the road";
  for (size_t k = 0; k < v.route.size(); ++k) {
    const LaneIndex& step = v.route[k];
    bool valid = step.id >= LaneIndex::kAnyLane && step.from >= 0 && step.to >= 0;
    if (valid) {
      try {
        road.lane_id(LaneIndex{step.from, step.to, step.id == LaneIndex::kAnyLane ? 0 : step.id});
      } catch (const std::out_of_range&) {
        valid = false;
      }
    }
    if (!valid) return "route step " + std::to_string(k) + " is not a lane or road of the network";
  }
  return "";
}

namespace {

// The plain ego of a continuous action type (on every road):
// nothing keeps it on the road, and Vehicle.clip_actions only brakes it back
// once past its speed bounds, so one frame of its largest acceleration (and
// a rounding) can take it beyond them; it starts within Vehicle's.
VehicleLimits plain_ego_limits(const EnvConfig& c) {
  const double a = std::max(std::fabs(c.action.acceleration_range[0]), std::fabs(c.action.acceleration_range[1]));
  const double overshoot = a / c.simulation_frequency + 1e-9;  // [m/s]
  const SpeedBounds bounds = ego_speed_bounds(c.action);
  return {true, {std::min(bounds.min - overshoot, kMinSpeed), std::max(bounds.max + overshoot, kMaxSpeed)}};
}

}  // namespace

void check_state(const EnvState& state, const EnvConfig& config, const RoadNetwork& road) {
  if (!std::isfinite(state.time) || state.time < 0) throw CorruptData("env state: time is not a finite time");
  if (!std::isfinite(state.bicycle.lateral_speed) || !std::isfinite(state.bicycle.yaw_rate))
    throw CorruptData("env state: the bicycle state is not finite");
  if ((state.bicycle != BicycleState{}) && !config.action.dynamical)
    throw CorruptData("env state: a bicycle state without a dynamical ego");
  for (const double x : state.attribute_observation) {
    if (!std::isfinite(x)) throw CorruptData("env state: an attribute observation is not finite");
  }
  if ((config.scenario == Scenario::kLaneKeeping) != (state.reference_lane >= 0) ||
      state.reference_lane >= road.lane_count())
    throw CorruptData("env state: reference lane " + std::to_string(state.reference_lane) + " is not one of " +
                      config.preset + "'s");
  if (state.steps < 0) throw CorruptData("env state: negative step count");
  const int speeds = static_cast<int>(config.target_speeds.size());
  // the egos: vehicles[0] alone, but in intersection (controlled_vehicles of them, after other vehicles)
  const bool ego_first = config.scenario != Scenario::kIntersection;
  // off the road, beside a plain ego (plain_ego_limits): anything in parking's lot (off its spots)
  const bool off_road_allowed = config.scenario == Scenario::kParking;
  int egos = 0;
  int landmarks = 0;
  for (size_t k = 0; k < state.vehicles.size(); ++k) {
    const Vehicle& v = state.vehicles[k];
    const std::string name = "env state: vehicle " + std::to_string(k) + " ";
    const bool plain_ego = v.is_ego && config.action.type != ActionType::kDiscreteMeta;
    VehicleLimits limits = plain_ego ? plain_ego_limits(config) : VehicleLimits{};
    limits.off_road = limits.off_road || off_road_allowed;
    if (const std::string problem = vehicle_problem(v, road, limits); !problem.empty())
      throw CorruptData(name + problem);
    if (ego_first && v.is_ego != (k == 0)) throw CorruptData(name + (k == 0 ? "is not the ego" : "claims to be the ego"));
    if (v.is_obstacle && (v.is_ego || v.speed != 0)) throw CorruptData(name + "is an obstacle that moves or drives");
    // sizes: collisions bound a vehicle by its 5 x 2 m and an object by its
    // own, which only parking's walls change
    const bool sized = v.is_obstacle && !v.is_landmark && config.scenario == Scenario::kParking;
    const double length = v.is_obstacle ? kObstacleSize : Road::kVehicleLength;
    const double width = v.is_obstacle ? kObstacleSize : Road::kVehicleWidth;
    if (!sized && (v.length != length || v.width != width))
      throw CorruptData(name + "is " + number(v.length) + " x " + number(v.width) + " m, not " +
                        (v.is_obstacle ? "a road object's " : "a vehicle's ") + number(length) + " x " + number(width) +
                        " m");
    if (k > 0 && state.vehicles[k - 1].is_obstacle && !v.is_obstacle)
      throw CorruptData(name + "follows a road object");
    // plain Vehicles: the ego of a continuous action type, parking's parked cars
    const bool parked = config.scenario == Scenario::kParking && !v.is_ego && !v.is_obstacle;
    if (v.controlled != (v.is_ego ? config.action.type == ActionType::kDiscreteMeta : !parked))
      throw CorruptData(name + (v.controlled ? v.is_ego ? "is an MDPVehicle under a continuous action type"
                                                        : "is a driven vehicle in parking's lot, where only the ego drives"
                                             : "is a plain Vehicle, which only the ego of a continuous action type "
                                               "and parking's parked cars are"));
    if (v.is_ego && (v.speed_index < 0 || v.speed_index >= speeds))
      throw CorruptData(name + "has a target speed index out of range");
    egos += v.is_ego ? 1 : 0;
    landmarks += v.is_landmark ? 1 : 0;
  }
  // parking's goal: its one landmark (parking_goal); no other scenario has one
  if (landmarks != (config.scenario == Scenario::kParking ? 1 : 0))
    throw CorruptData("env state: " + config.preset + " has " +
                      (config.scenario == Scenario::kParking ? "one goal landmark" : "no goal landmark") +
                      ", the state " + std::to_string(landmarks));
  if (egos != config.controlled_vehicles)
    throw CorruptData("env state: " + std::to_string(egos) + " egos, the config controls " +
                      std::to_string(config.controlled_vehicles));
  const ObservationConfig& oc = config.observation;
  const size_t stack = static_cast<size_t>(oc.stack_size) * oc.image_width * oc.image_height;
  if (oc.type == ObservationType::kGrayscale && !state.frames.empty() && state.frames.size() != stack)
    throw CorruptData("env state: a frame stack of " + std::to_string(state.frames.size()) +
                      " pixels; the env's GrayscaleObservation stacks " + std::to_string(stack));
}

}  // namespace sarad::sim
