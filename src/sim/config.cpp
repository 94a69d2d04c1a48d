#include "sim/config.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>

#include "base/error.h"
#include "base/suggest.h"
#include "sim/observation.h"

namespace sarad::sim {
namespace {

using nlohmann::json;


const std::vector<std::pair<Feature, const char*>>& feature_table() {
  static const std::vector<std::pair<Feature, const char*>> table = {
      {Feature::kPresence, "presence"}, {Feature::kX, "x"},           {Feature::kY, "y"},
      {Feature::kVx, "vx"},             {Feature::kVy, "vy"},         {Feature::kHeading, "heading"},
      {Feature::kCosH, "cos_h"},        {Feature::kSinH, "sin_h"},    {Feature::kLongOff, "long_off"},
      {Feature::kLatOff, "lat_off"},    {Feature::kAngOff, "ang_off"},  {Feature::kOnRoad, "on_road"}};
  return table;
}

// Reads typed values out of one JSON object, naming "source: key" in errors.
class Reader {
 public:
  Reader(std::string_view source, std::string prefix) : source_(source), prefix_(std::move(prefix)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw InputError(std::string(source_) + ": " + prefix_ + key + ": " + what);
  }
  double number(const std::string& key, const json& v) const {
    if (!v.is_number()) fail(key, "expected a number, got " + v.dump());
    return v.get<double>();
  }
  double positive(const std::string& key, const json& v) const {
    const double x = number(key, v);
    if (!(x > 0) || !std::isfinite(x)) fail(key, "must be a finite number > 0, got " + v.dump());
    return x;
  }
  int integer(const std::string& key, const json& v, int lo, int hi) const {
    if (!v.is_number_integer() && !(v.is_number_float() && v.get<double>() == std::floor(v.get<double>())))
      fail(key, "expected an integer, got " + v.dump());
    const double x = v.get<double>();
    if (x < lo || x > hi) {
      fail(key, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + v.dump());
    }
    return static_cast<int>(x);
  }
  bool boolean(const std::string& key, const json& v) const {
    if (!v.is_boolean()) fail(key, "expected true or false, got " + v.dump());
    return v.get<bool>();
  }
  std::string string(const std::string& key, const json& v) const {
    if (!v.is_string()) fail(key, "expected a string, got " + v.dump());
    return v.get<std::string>();
  }
  std::vector<double> numbers(const std::string& key, const json& v, size_t size) const {
    if (!v.is_array() || (size && v.size() != size))
      fail(key, "expected a list of " + (size ? std::to_string(size) + " " : std::string()) +
                    "numbers, got " + v.dump());
    std::vector<double> out;
    for (const auto& e : v) out.push_back(number(key, e));
    return out;
  }
  // Applies every member of `object` through `setters`; unknown keys fail.
  void apply(const json& object, const std::map<std::string, std::function<void(const json&)>>& setters) const {
    if (!object.is_object()) throw InputError(std::string(source_) + ": " + prefix_ + "expected a JSON object");
    std::vector<std::string> names;
    for (const auto& [name, _] : setters) names.push_back(name);
    for (const auto& [key, value] : object.items()) {
      const auto it = setters.find(key);
      if (it == setters.end()) fail(key, "unknown key" + did_you_mean(key, names));
      it->second(value);
    }
  }

 private:
  std::string_view source_;
  std::string prefix_;
};

// The features RoadObject.to_dict has (a KinematicsGoal observation reads
// each one of the goal too).
bool is_goal_feature(Feature f) {
  return f == Feature::kPresence || f == Feature::kX || f == Feature::kY || f == Feature::kVx || f == Feature::kVy ||
         f == Feature::kCosH || f == Feature::kSinH;
}

const std::vector<std::pair<Attribute, const char*>>& attribute_table() {
  static const std::vector<std::pair<Attribute, const char*>> table = {
      {Attribute::kState, "state"}, {Attribute::kDerivative, "derivative"}, {Attribute::kReferenceState, "reference_state"}};
  return table;
}

// AttributesObservation's attributes: a non-empty list of distinct names of attribute_table.
std::vector<Attribute> attributes_of(const Reader& r, const json& v) {
  if (!v.is_array() || v.empty()) r.fail("attributes", "expected a non-empty list of names, got " + v.dump());
  std::vector<std::string> names;
  for (const auto& [_, n] : attribute_table()) names.push_back(n);
  std::vector<Attribute> out;
  for (const auto& e : v) {
    const std::string name = r.string("attributes", e);
    const auto& table = attribute_table();
    const auto it = std::find_if(table.begin(), table.end(), [&](const auto& p) { return name == p.second; });
    if (it == table.end()) r.fail("attributes", "unknown attribute '" + name + "'" + did_you_mean(name, names));
    if (std::find(out.begin(), out.end(), it->first) != out.end())
      r.fail("attributes", "'" + name + "' is listed twice (the observation is a Dict of them)");
    out.push_back(it->first);
  }
  return out;
}

// A feature name of feature_table; on_road only where `on_road_allowed` (an OccupancyGrid layer).
Feature feature_of(const Reader& r, const std::string& key, const std::string& name, bool on_road_allowed) {
  std::vector<std::string> names;
  for (const auto& [feature, n] : feature_table()) {
    if (feature != Feature::kOnRoad || on_road_allowed) names.push_back(n);
  }
  const auto& table = feature_table();
  const auto it = std::find_if(table.begin(), table.end(), [&](const auto& p) { return name == p.second; });
  if (it == table.end() || (it->first == Feature::kOnRoad && !on_road_allowed)) {
    const std::string why = it == table.end() ? "" : " (on_road is an OccupancyGrid layer, not a vehicle feature)";
    r.fail(key, "unknown feature '" + name + "'" + why + did_you_mean(name, names));
  }
  return it->first;
}

std::vector<Feature> features_of(const Reader& r, const json& v, bool on_road_allowed) {
  if (!v.is_array() || v.empty()) r.fail("features", "expected a non-empty list of names, got " + v.dump());
  std::vector<Feature> out;
  for (const auto& e : v) out.push_back(feature_of(r, "features", r.string("features", e), on_road_allowed));
  return out;
}

// features_range: {feature: [min, max]}, in feature order; null or {} empty.
std::vector<FeatureScale> features_range_of(const Reader& r, const json& v) {
  std::vector<FeatureScale> out;
  if (v.is_null()) return out;
  if (!v.is_object()) r.fail("features_range", "expected an object of feature: [min, max], got " + v.dump());
  for (const auto& [name, range] : v.items()) {
    const Feature f = feature_of(r, "features_range", name, false);
    const auto bounds = r.numbers("features_range." + name, range, 2);
    if (!(bounds[0] < bounds[1]) || !std::isfinite(bounds[0]) || !std::isfinite(bounds[1]))
      r.fail("features_range." + name, "needs finite min < max, got " + range.dump());
    out.push_back({f, bounds[0], bounds[1]});
  }
  // one order whatever the object's: each feature is scaled alone
  std::sort(out.begin(), out.end(), [](const FeatureScale& x, const FeatureScale& y) { return x.feature < y.feature; });
  return out;
}

// OccupancyGridObservation's keys (docs/spec/road-network.md s.17).
void apply_occupancy_grid(ObservationConfig* obs, const json& object, const Reader& r) {
  obs->features = {Feature::kPresence, Feature::kVx, Feature::kVy, Feature::kOnRoad};
  r.apply(object, {
      {"type", [](const json&) {}},  // read by the caller
      {"features", [&](const json& v) { obs->features = features_of(r, v, true); }},
      {"features_range", [&](const json& v) { obs->features_range = features_range_of(r, v); }},
      {"grid_size", [&](const json& v) {
         if (!v.is_array() || v.size() != 2) r.fail("grid_size", "expected [[x min, x max], [y min, y max]], got " + v.dump());
         for (int axis = 0; axis < 2; ++axis) {
           const auto bounds = r.numbers("grid_size", v[axis], 2);
           if (!(bounds[0] < bounds[1]) || !std::isfinite(bounds[0]) || !std::isfinite(bounds[1]))
             r.fail("grid_size", "needs finite min < max on each axis, got " + v.dump());
           obs->grid_size[axis][0] = bounds[0];
           obs->grid_size[axis][1] = bounds[1];
         }
       }},
      {"grid_step", [&](const json& v) {
         const auto step = r.numbers("grid_step", v, 2);
         for (double x : step) {
           if (!(x > 0) || !std::isfinite(x)) r.fail("grid_step", "needs finite steps > 0, got " + v.dump());
         }
         obs->grid_step[0] = step[0];
         obs->grid_step[1] = step[1];
       }},
      {"absolute", [&](const json& v) {
         if (r.boolean("absolute", v))
           r.fail("absolute", "only false is supported (highway-env's OccupancyGrid raises NotImplementedError)");
       }},
      {"align_to_vehicle_axes", [&](const json& v) { obs->align_to_vehicle_axes = r.boolean("align_to_vehicle_axes", v); }},
      {"clip", [&](const json& v) { obs->clip = r.boolean("clip", v); }},
      {"as_image", [&](const json& v) { obs->as_image = r.boolean("as_image", v); }},
  });
}

// GrayscaleObservation's keys (docs/spec/road-network.md s.19).
void apply_grayscale(ObservationConfig* obs, const json& object, const Reader& r) {
  r.apply(object, {
      {"type", [](const json&) {}},  // read by the caller
      {"observation_shape", [&](const json& v) {
         if (!v.is_array() || v.size() != 2) r.fail("observation_shape", "expected [width, height] in pixels, got " + v.dump());
         obs->image_width = r.integer("observation_shape", v[0], 1, 4096);
         obs->image_height = r.integer("observation_shape", v[1], 1, 4096);
       }},
      {"stack_size", [&](const json& v) { obs->stack_size = r.integer("stack_size", v, 1, 64); }},
      {"weights", [&](const json& v) {
         const auto w = r.numbers("weights", v, 3);
         for (double x : w) {
           if (!std::isfinite(x)) r.fail("weights", "needs 3 finite numbers (r, g, b), got " + v.dump());
         }
         obs->weights = {w[0], w[1], w[2]};
       }},
      // highway-env: `scaling or env's`, `centering_position or env's`
      {"scaling", [&](const json& v) {
         if (v.is_null()) obs->image_scaling.reset();
         else obs->image_scaling = r.positive("scaling", v);
       }},
      {"centering_position", [&](const json& v) {
         if (v.is_null()) {
           obs->image_centering.reset();
           return;
         }
         const auto c = r.numbers("centering_position", v, 2);
         if (!std::isfinite(c[0]) || !std::isfinite(c[1])) r.fail("centering_position", "needs 2 finite numbers, got " + v.dump());
         obs->image_centering = std::array<double, 2>{c[0], c[1]};
       }},
  });
  const char* missing = obs->image_width == 0 ? "observation_shape"
                        : obs->stack_size == 0 ? "stack_size"
                        : !obs->weights ? "weights"
                                        : nullptr;
  if (missing) r.fail(missing, "GrayscaleObservation needs it (highway-env has no default), e.g. \"observation_shape\": [128, 64], \"stack_size\": 4, \"weights\": [0.2989, 0.587, 0.114]");
}

void apply_observation(ObservationConfig* obs, const json& object, std::string_view source,
                       const std::string& prefix = "observation.") {
  const Reader r(source, prefix);
  // the type first: it decides which keys are read
  if (object.is_object() && object.contains("type")) {
    const std::string type = r.string("type", object["type"]);
    if (type == "Kinematics") obs->type = ObservationType::kKinematics;
    else if (type == "TimeToCollision") obs->type = ObservationType::kTimeToCollision;
    else if (type == "ExitObservation") obs->type = ObservationType::kExit;
    else if (type == "OccupancyGrid") obs->type = ObservationType::kOccupancyGrid;
    else if (type == "LidarObservation") obs->type = ObservationType::kLidar;
    else if (type == "GrayscaleObservation") obs->type = ObservationType::kGrayscale;
    else if (type == "KinematicsGoal") obs->type = ObservationType::kKinematicsGoal;
    else if (type == "AttributesObservation") obs->type = ObservationType::kAttributes;
    else r.fail("type", "only \"Kinematics\", \"TimeToCollision\", \"OccupancyGrid\", \"LidarObservation\", \"GrayscaleObservation\", \"ExitObservation\" (exit), \"KinematicsGoal\" (parking), \"AttributesObservation\" (lane-keeping) and \"MultiAgentObservation\" (of one of them) are supported, got \"" + type + "\"");
  }
  if (obs->type == ObservationType::kAttributes) {  // AttributesObservation's one key (docs/spec/lane-keeping.md s.4)
    if (!object.contains("attributes")) r.fail("attributes", "AttributesObservation needs its list of attributes");
    r.apply(object, {
        {"type", [](const json&) {}},  // read above
        {"attributes", [&](const json& v) { obs->attributes = attributes_of(r, v); }},
    });
    return;
  }
  if (obs->type == ObservationType::kTimeToCollision) {
    for (const auto& [key, _] : object.items()) {
      if (key != "type" && key != "horizon") r.fail(key, "not read by the TimeToCollision observation (keys: type, horizon)");
    }
    if (object.contains("horizon")) obs->horizon = r.positive("horizon", object["horizon"]);
    return;
  }
  if (obs->type == ObservationType::kOccupancyGrid) {
    apply_occupancy_grid(obs, object, r);
    return;
  }
  if (obs->type == ObservationType::kGrayscale) {
    apply_grayscale(obs, object, r);
    return;
  }
  if (obs->type == ObservationType::kLidar) {  // LidarObservation's keys (docs/spec/road-network.md s.18)
    r.apply(object, {
        {"type", [](const json&) {}},  // read above
        {"cells", [&](const json& v) { obs->cells = r.integer("cells", v, 1, 100000); }},
        {"maximum_range", [&](const json& v) { obs->maximum_range = r.positive("maximum_range", v); }},
        {"normalize", [&](const json& v) { obs->normalize = r.boolean("normalize", v); }},
    });
    return;
  }
  if (obs->type == ObservationType::kKinematicsGoal) {  // docs/spec/parking.md s.4
    r.apply(object, {
        {"type", [](const json&) {}},  // read above
        {"features", [&](const json& v) {
           obs->features = features_of(r, v, false);
           for (Feature f : obs->features) {
             if (!is_goal_feature(f))
               r.fail("features", std::string("'") + feature_name(f) +
                                      "' is not a feature of the goal (RoadObject.to_dict): KinematicsGoal reads "
                                      "presence, x, y, vx, vy, cos_h, sin_h");
           }
         }},
        {"scales", [&](const json& v) {
           obs->scales = r.numbers("scales", v, 0);
           for (double x : obs->scales) {
             if (!(x != 0) || !std::isfinite(x)) r.fail("scales", "every scale must be finite and non-zero, got " + v.dump());
           }
         }},
        {"normalize", [&](const json& v) { obs->normalize = r.boolean("normalize", v); }},  // kept, never read
    });
    if (!object.contains("scales")) r.fail("scales", "KinematicsGoal needs one scale per feature");
    if (obs->scales.size() != obs->features.size())
      r.fail("scales", "needs one scale per feature (" + std::to_string(obs->features.size()) + "), got " +
                           std::to_string(obs->scales.size()));
    return;
  }
  r.apply(object, {
      {"type", [](const json&) {}},  // read above
      {"vehicles_count", [&](const json& v) { obs->vehicles_count = r.integer("vehicles_count", v, 1, 1000); }},
      {"features", [&](const json& v) { obs->features = features_of(r, v, false); }},
      {"features_range", [&](const json& v) { obs->features_range = features_range_of(r, v); }},
      {"absolute", [&](const json& v) { obs->absolute = r.boolean("absolute", v); }},
      {"normalize", [&](const json& v) { obs->normalize = r.boolean("normalize", v); }},
      {"clip", [&](const json& v) { obs->clip = r.boolean("clip", v); }},
      {"see_behind", [&](const json& v) { obs->see_behind = r.boolean("see_behind", v); }},
      {"order", [&](const json& v) {
         if (r.string("order", v) != "sorted") r.fail("order", "only \"sorted\" is supported, got " + v.dump());
       }},
      {"flatten", [&](const json& v) { r.boolean("flatten", v); }},  // in intersection's config; no observation reads it
      {"observe_intentions", [&](const json& v) {
         if (r.boolean("observe_intentions", v)) r.fail("observe_intentions", "only false is supported");
       }},
      {"include_obstacles", [&](const json& v) { obs->include_obstacles = r.boolean("include_obstacles", v); }},
  });
}

std::array<double, 2> range_of(const Reader& r, const std::string& key, const json& v) {
  const auto bounds = r.numbers(key, v, 2);
  if (!std::isfinite(bounds[0]) || !std::isfinite(bounds[1])) r.fail(key, "needs two finite numbers, got " + v.dump());
  return {bounds[0], bounds[1]};
}

// The action sub-config: DiscreteMetaAction's keys, or ContinuousAction's and
// DiscreteAction's (each type reads its own; docs/spec/continuous-actions.md s.1).
void apply_action(EnvConfig* config, const json& object, std::string_view source,
                  const std::string& prefix = "action.") {
  const Reader r(source, prefix);
  ActionConfig& a = config->action;
  a = ActionConfig{};
  if (object.is_object() && object.contains("type")) {
    const std::string type = r.string("type", object["type"]);
    if (type == "DiscreteMetaAction") a.type = ActionType::kDiscreteMeta;
    else if (type == "ContinuousAction") a.type = ActionType::kContinuous;
    else if (type == "DiscreteAction") a.type = ActionType::kDiscrete;
    else r.fail("type", "only \"DiscreteMetaAction\", \"ContinuousAction\", \"DiscreteAction\" and \"MultiAgentAction\" (of one of them) are supported, got \"" + type + "\"");
  }
  std::map<std::string, std::function<void(const json&)>> setters = {
      {"type", [](const json&) {}},  // read above
      {"longitudinal", [&](const json& v) { a.longitudinal = r.boolean("longitudinal", v); }},
      {"lateral", [&](const json& v) { a.lateral = r.boolean("lateral", v); }},
  };
  if (a.type == ActionType::kDiscreteMeta) {
    setters["target_speeds"] = [&](const json& v) {
      config->target_speeds = r.numbers("target_speeds", v, 0);
      if (config->target_speeds.size() < 2) r.fail("target_speeds", "needs at least 2 speeds");
    };
  } else {
    // None (or an empty list, falsy in Python) keeps the class's default range
    auto range_setter = [&](const char* key, double* out) {
      return [&r, key, out](const json& v) {
        if (v.is_null() || (v.is_array() && v.empty())) return;
        const std::array<double, 2> range = range_of(r, key, v);
        out[0] = range[0];
        out[1] = range[1];
      };
    };
    setters["acceleration_range"] = range_setter("acceleration_range", a.acceleration_range);
    setters["steering_range"] = range_setter("steering_range", a.steering_range);
    setters["clip"] = [&](const json& v) { a.clip = r.boolean("clip", v); };
    setters["dynamical"] = [&](const json& v) { a.dynamical = r.boolean("dynamical", v); };
    // in racetrack's and intersection-v1's default action configs; the plain Vehicle ego never reads it
    if (is_racetrack(config->scenario) || config->scenario == Scenario::kIntersection) {
      setters["target_speeds"] = [&](const json& v) { config->target_speeds = r.numbers("target_speeds", v, 0); };
    }
    if (a.type == ActionType::kContinuous) {
      setters["speed_range"] = [&](const json& v) {
        if (v.is_null() || (v.is_array() && v.empty())) a.speed_range.reset();
        else a.speed_range = range_of(r, "speed_range", v);
      };
    } else {
      setters["actions_per_axis"] = [&](const json& v) { a.actions_per_axis = r.integer("actions_per_axis", v, 1, 1000); };
    }
  }
  r.apply(object, setters);
  if (!a.longitudinal && !a.lateral)
    r.fail("lateral", a.type == ActionType::kDiscreteMeta ? "longitudinal and lateral are both false: DiscreteMetaAction has no actions then"
                                                          : "longitudinal and lateral are both false: at least one axis must be enabled");
}

// Why `type` (MultiAgentObservation, MultiAgentAction) is refused on c's road.
std::string several_agents_problem(const EnvConfig& c, const char* type) {
  return std::string("\"") + type + "\": sarad runs several agents on intersection only, not on " + c.preset + "'s road";
}

// MultiAgentObservation's and MultiAgentAction's dicts: {"type": `type`,
// `inner_key`: the sub-config every agent's type is built from}. Returns the
// sub-config when `object` is one (its other keys refused), null otherwise.
const json* multi_agent_config(const EnvConfig& c, const json& object, const char* type, const char* inner_key,
                               std::string_view source, const std::string& prefix) {
  if (!object.is_object() || !object.contains("type") || object["type"] != type) return nullptr;
  const Reader r(source, prefix);
  if (c.scenario != Scenario::kIntersection) r.fail("type", several_agents_problem(c, type));
  for (const auto& [key, _] : object.items()) {
    if (key != "type" && key != inner_key) r.fail(key, std::string("not read by ") + type + " (keys: type, " + inner_key + ")");
  }
  if (!object.contains(inner_key) || !object[inner_key].is_object())
    r.fail(inner_key, std::string("required: the ") + (std::string(inner_key) == "action_config" ? "action" : "observation") +
                          " config of every agent, a JSON object");
  if (!object[inner_key].contains("type"))
    r.fail(std::string(inner_key) + ".type", "required (highway-env's factory reads it)");
  return &object[inner_key];
}

// Whether the env class of `scenario` reads the top-level `key`: the keys
// below only some do, every other key all (docs/spec/merge.md s.1,
// docs/spec/two-way.md s.1, docs/spec/roundabout.md s.1, docs/spec/exit.md s.1; the generic
// variants read their parent's keys and their own, s.11 of merge.md and roundabout.md).
bool key_read_by(Scenario scenario, const std::string& key) {
  using S = Scenario;
  // LaneKeepingEnv: AbstractEnv's keys and its own two (docs/spec/lane-keeping.md s.1)
  static const std::vector<std::string> lane_keeping_keys = {
      "observation", "action", "simulation_frequency", "policy_frequency", "other_vehicles_type",
      "screen_width", "screen_height", "centering_position", "scaling", "show_trajectories", "render_agent",
      "offscreen_rendering", "manual_control", "real_time_rendering", "neighbour_vehicles_connected_lanes",
      "render_mode", "state_noise", "derivative_noise"};
  if (scenario == S::kLaneKeeping)
    return std::find(lane_keeping_keys.begin(), lane_keeping_keys.end(), key) != lane_keeping_keys.end();
  if (key == "state_noise" || key == "derivative_noise") return false;
  static const std::map<std::string, std::vector<Scenario>> readers = {
      {"lanes_count", {S::kHighway, S::kExit, S::kMergeGeneric}},
      {"vehicles_count", {S::kHighway, S::kExit, S::kMergeGeneric, S::kRoundaboutGeneric, S::kParking}},
      {"controlled_vehicles", {S::kHighway, S::kExit, S::kIntersection, S::kParking, S::kRacetrack, S::kRacetrackLarge,
                               S::kRacetrackOval}},
      {"duration", {S::kHighway, S::kUTurn, S::kRoundabout, S::kExit, S::kRoundaboutGeneric, S::kIntersection, S::kParking,
                    S::kRacetrack, S::kRacetrackLarge, S::kRacetrackOval}},
      {"high_speed_reward", {S::kHighway, S::kMerge, S::kTwoWay, S::kUTurn, S::kRoundabout, S::kExit, S::kMergeGeneric,
                             S::kRoundaboutGeneric, S::kIntersection}},
      {"reward_weights", {S::kParking}},
      {"success_goal_reward", {S::kParking}},
      {"steering_range", {S::kParking}},  // accepted, never read (ContinuousAction has its own)
      {"add_walls", {S::kParking}},
      // racetrack (docs/spec/racetrack.md s.1); speed_limit: only the large track reads it
      {"lane_centering_cost", {S::kRacetrack, S::kRacetrackLarge, S::kRacetrackOval}},
      {"lane_centering_reward", {S::kRacetrack, S::kRacetrackLarge, S::kRacetrackOval}},
      {"action_reward", {S::kRacetrack, S::kRacetrackLarge, S::kRacetrackOval}},
      {"other_vehicles", {S::kRacetrack, S::kRacetrackLarge, S::kRacetrackOval}},
      {"speed_limit", {S::kRacetrack, S::kRacetrackLarge, S::kRacetrackOval}},
      {"terminate_off_road", {S::kRacetrack, S::kRacetrackLarge, S::kRacetrackOval}},
      {"length", {S::kRacetrackOval}},
      {"no_lanes", {S::kRacetrackOval}},
      {"block_lane", {S::kRacetrackOval}},
      {"force_decision", {S::kRacetrackOval}},
      {"ego_spacing", {S::kHighway, S::kExit}},
      {"vehicles_density", {S::kHighway, S::kExit}},
      {"initial_lane_id", {S::kHighway, S::kExit}},  // exit: accepted, never read
      {"npc_collisions", {S::kHighway}},
      {"normalize_reward", {S::kHighway, S::kUTurn, S::kRoundabout, S::kExit, S::kRoundaboutGeneric, S::kIntersection}},
      // u-turn, exit: accepted, never read
      {"offroad_terminal", {S::kHighway, S::kUTurn, S::kExit, S::kIntersection}},
      {"right_lane_reward", {S::kHighway, S::kMerge, S::kRoundabout, S::kExit, S::kMergeGeneric, S::kRoundaboutGeneric}},
      // exit: accepted, never read
      {"lane_change_reward", {S::kHighway, S::kMerge, S::kRoundabout, S::kExit, S::kMergeGeneric, S::kRoundaboutGeneric}},
      {"reward_speed_range", {S::kHighway, S::kMerge, S::kUTurn, S::kExit, S::kMergeGeneric, S::kIntersection}},
      {"merging_speed_reward", {S::kMerge, S::kMergeGeneric}},
      {"left_lane_reward", {S::kTwoWay, S::kUTurn}},
      {"left_lane_constraint", {S::kTwoWay}},
      {"incoming_vehicle_destination", {S::kRoundabout, S::kRoundaboutGeneric}},
      {"goal_reward", {S::kExit}},
      {"before_merge_length", {S::kMergeGeneric}},
      {"converge_merge_length", {S::kMergeGeneric}},
      {"parallel_merge_length", {S::kMergeGeneric}},
      {"after_merge_length", {S::kMergeGeneric}},
      {"roundabout_radius", {S::kRoundaboutGeneric}},
      {"roundabout_lanes", {S::kRoundaboutGeneric}},
      {"destination", {S::kIntersection}},
      {"initial_vehicle_count", {S::kIntersection}},
      {"spawn_probability", {S::kIntersection}},
      {"arrived_reward", {S::kIntersection}},
  };
  const auto it = readers.find(key);
  return it == readers.end() || std::find(it->second.begin(), it->second.end(), scenario) != it->second.end();
}

// Where highway-env 1.12.1 itself raises for an action type on a road: its
// reward or observation reads what the plain Vehicle of ContinuousAction and
// DiscreteAction lacks, or `action in [0, 2]` meets a two-value array.
std::string action_problem(const EnvConfig& c) {
  const ActionConfig& a = c.action;
  if (a.type == ActionType::kDiscreteMeta && c.scenario == Scenario::kParking)
    return "action.type \"DiscreteMetaAction\": parking's ego is a plain Vehicle here (ContinuousAction or DiscreteAction)";
  if (c.scenario == Scenario::kLaneKeeping && (a.type == ActionType::kDiscreteMeta || !a.dynamical))
    return std::string("action: lane-keeping's observation and reward read the ego's BicycleVehicle state, "
                       "which needs a ContinuousAction or DiscreteAction with dynamical true (highway-env raises "
                       "AttributeError otherwise), got ") + action_type_name(a.type) +
           (a.type == ActionType::kDiscreteMeta ? "" : " with dynamical false");
  if (a.type == ActionType::kDiscreteMeta && is_racetrack(c.scenario))
    return "action.type \"DiscreteMetaAction\": " + c.preset + " makes its ego with vehicle_class.make_on_lane, which "
           "DiscreteMetaAction's MDPVehicle partial lacks (highway-env raises AttributeError); use ContinuousAction or DiscreteAction";
  if (a.type == ActionType::kDiscreteMeta) return "";
  if (a.dynamical && c.scenario != Scenario::kLaneKeeping && c.scenario != Scenario::kIntersection)
    return "action.dynamical: true (a BicycleVehicle ego) is supported on lane-keeping-v0 and the intersection only, not on " +
           c.preset;
  const std::string type = std::string("action.type \"") + action_type_name(a.type) + "\": ";
  if (c.observation.type == ObservationType::kTimeToCollision)
    return type + "the TimeToCollision observation reads the ego's speed_index, which a " + action_type_name(a.type) +
           "'s Vehicle lacks (highway-env raises AttributeError); observe Kinematics instead";
  if (c.scenario == Scenario::kIntersection && c.multi_agent_action)
    return type + "MultiAgentAction's agents act by DiscreteMetaAction here (sarad runs one continuous ego only)";
  if (c.scenario == Scenario::kIntersection && c.controlled_vehicles > 1)
    return type + "sarad runs one continuous ego on the intersection, got controlled_vehicles " +
           std::to_string(c.controlled_vehicles) + " (several egos: DiscreteMetaAction)";
  if (c.scenario == Scenario::kTwoWay)
    return type + c.preset + "'s rewards read the ego's speed_index and target lane, which a " +
           action_type_name(a.type) + "'s Vehicle lacks (highway-env raises AttributeError)";
  const bool lane_change_term = c.scenario == Scenario::kMerge || c.scenario == Scenario::kMergeGeneric ||
                                c.scenario == Scenario::kRoundabout || c.scenario == Scenario::kRoundaboutGeneric;
  if (lane_change_term && a.type == ActionType::kContinuous && continuous_size(a) == 2)
    return type + c.preset + "'s lane_change_reward is `action in [0, 2]`, which highway-env cannot evaluate for a "
           "two-value action (numpy raises); set longitudinal or lateral to false, or use DiscreteAction";
  return "";
}

}  // namespace

const char* feature_name(Feature f) {
  for (const auto& [feature, name] : feature_table()) {
    if (feature == f) return name;
  }
  return "?";
}

const char* attribute_name(Attribute a) {
  for (const auto& [attribute, name] : attribute_table()) {
    if (attribute == a) return name;
  }
  return "?";
}

void apply_config_json(EnvConfig* config, std::string_view json_text, std::string_view source) {
  json object;
  try {
    object = json::parse(json_text);
  } catch (const json::exception& e) {  // a syntax error, or a number past double (1e999)
    throw InputError(std::string(source) + ": not valid JSON: " + e.what());
  }
  const Reader r(source, "");
  EnvConfig& c = *config;
  auto ignored_string = [&](const char* key) {
    return [&r, key](const json& v) { r.string(key, v); };
  };
  auto ignored_bool = [&](const char* key) {
    return [&r, key](const json& v) { r.boolean(key, v); };
  };
  auto noise = [&](const char* key, const json& v) {  // a uniform's half-width
    const double x = r.number(key, v);
    if (!(x >= 0) || !std::isfinite(x)) r.fail(key, "must be a finite number >= 0, got " + v.dump());
    return x;
  };
  if (object.is_object()) {
    for (const auto& [key, _] : object.items()) {
      if (!key_read_by(c.scenario, key)) r.fail(key, "not read by " + c.preset);
    }
  }
  r.apply(object, {
      {"simulation_frequency", [&](const json& v) { c.simulation_frequency = r.integer("simulation_frequency", v, 1, 1000); }},
      {"policy_frequency", [&](const json& v) { c.policy_frequency = r.integer("policy_frequency", v, 1, 1000); }},
      {"lanes_count", [&](const json& v) { c.lanes_count = r.integer("lanes_count", v, 1, 100); }},
      {"vehicles_count", [&](const json& v) { c.vehicles_count = r.integer("vehicles_count", v, 0, 10000); }},
      {"controlled_vehicles", [&](const json& v) {  // several egos: intersection only
         c.controlled_vehicles = r.integer("controlled_vehicles", v, 1, c.scenario == Scenario::kIntersection ? kMaxControlledVehicles : 1);
       }},
      {"destination", [&](const json& v) {
         if (v.is_null() || (v.is_string() && v.get<std::string>().empty())) {
           c.destination.clear();
           return;
         }
         const std::string d = r.string("destination", v);
         if (d != "o0" && d != "o1" && d != "o2" && d != "o3")
           r.fail("destination", "must be one of \"o0\", \"o1\", \"o2\", \"o3\", null or \"\" (drawn), got " + v.dump());
         c.destination = d;
       }},
      {"initial_vehicle_count", [&](const json& v) {
         c.initial_vehicle_count = r.integer("initial_vehicle_count", v, 0, 10000);
       }},
      {"spawn_probability", [&](const json& v) {
         c.spawn_probability = r.number("spawn_probability", v);
         if (!std::isfinite(c.spawn_probability)) r.fail("spawn_probability", "must be finite, got " + v.dump());
       }},
      {"arrived_reward", [&](const json& v) { c.arrived_reward = r.number("arrived_reward", v); }},
      {"state_noise", [&](const json& v) { c.state_noise = noise("state_noise", v); }},
      {"derivative_noise", [&](const json& v) { c.derivative_noise = noise("derivative_noise", v); }},
      {"duration", [&](const json& v) { c.duration = r.positive("duration", v); }},
      {"ego_spacing", [&](const json& v) { c.ego_spacing = r.positive("ego_spacing", v); }},
      {"vehicles_density", [&](const json& v) { c.vehicles_density = r.positive("vehicles_density", v); }},
      {"initial_lane_id", [&](const json& v) {
         if (v.is_null()) c.initial_lane_id.reset();
         else c.initial_lane_id = r.integer("initial_lane_id", v, 0, 99);
       }},
      {"npc_collisions", [&](const json& v) { c.npc_collisions = r.boolean("npc_collisions", v); }},
      {"collision_reward", [&](const json& v) { c.collision_reward = r.number("collision_reward", v); }},
      {"right_lane_reward", [&](const json& v) { c.right_lane_reward = r.number("right_lane_reward", v); }},
      {"high_speed_reward", [&](const json& v) { c.high_speed_reward = r.number("high_speed_reward", v); }},
      {"lane_change_reward", [&](const json& v) { c.lane_change_reward = r.number("lane_change_reward", v); }},
      {"merging_speed_reward", [&](const json& v) { c.merging_speed_reward = r.number("merging_speed_reward", v); }},
      {"left_lane_reward", [&](const json& v) { c.left_lane_reward = r.number("left_lane_reward", v); }},
      {"left_lane_constraint", [&](const json& v) { c.left_lane_constraint = r.number("left_lane_constraint", v); }},
      {"goal_reward", [&](const json& v) { c.goal_reward = r.number("goal_reward", v); }},
      {"reward_weights", [&](const json& v) {
         c.reward_weights = r.numbers("reward_weights", v, 6);  // one per PARKING_OBS feature
       }},
      {"success_goal_reward", [&](const json& v) { c.success_goal_reward = r.number("success_goal_reward", v); }},
      {"steering_range", [&](const json& v) { c.parking_steering_range = r.number("steering_range", v); }},
      {"add_walls", [&](const json& v) { c.add_walls = r.boolean("add_walls", v); }},
      {"reward_speed_range", [&](const json& v) {
         const auto range = r.numbers("reward_speed_range", v, 2);
         if (!(range[0] < range[1])) r.fail("reward_speed_range", "needs min < max, got " + v.dump());
         c.reward_speed_min = range[0];
         c.reward_speed_max = range[1];
       }},
      {"normalize_reward", [&](const json& v) { c.normalize_reward = r.boolean("normalize_reward", v); }},
      {"incoming_vehicle_destination", [&](const json& v) {
         if (v.is_null()) {
           c.incoming_vehicle_destination.reset();
         } else if (c.scenario == Scenario::kRoundabout) {
           // an index into ["exr", "sxr", "nxr"], Python's negative ones included
           c.incoming_vehicle_destination = (r.integer("incoming_vehicle_destination", v, -3, 2) + 3) % 3;
         } else {
           // min(value, 3) indexes ["exr", "sxr", "nxr", "wxr"], Python's negative ones included
           const int i = r.integer("incoming_vehicle_destination", v, -4, std::numeric_limits<int>::max());
           c.incoming_vehicle_destination = i < 0 ? i + 4 : std::min(i, 3);
         }
       }},
      {"before_merge_length", [&](const json& v) { c.before_merge_length = r.positive("before_merge_length", v); }},
      {"converge_merge_length", [&](const json& v) { c.converge_merge_length = r.positive("converge_merge_length", v); }},
      {"parallel_merge_length", [&](const json& v) { c.parallel_merge_length = r.positive("parallel_merge_length", v); }},
      {"after_merge_length", [&](const json& v) {
         c.after_merge_length = r.number("after_merge_length", v);
         if (!(c.after_merge_length >= 90) || !std::isfinite(c.after_merge_length))
           r.fail("after_merge_length", "must be a finite number >= 90, got " + v.dump());
       }},
      {"roundabout_radius", [&](const json& v) { c.roundabout_radius = r.positive("roundabout_radius", v); }},
      {"roundabout_lanes", [&](const json& v) { c.roundabout_lanes = r.integer("roundabout_lanes", v, 1, 100); }},
      {"offroad_terminal", [&](const json& v) { c.offroad_terminal = r.boolean("offroad_terminal", v); }},
      {"lane_centering_cost", [&](const json& v) { c.lane_centering_cost = r.number("lane_centering_cost", v); }},
      {"lane_centering_reward", [&](const json& v) { c.lane_centering_reward = r.number("lane_centering_reward", v); }},
      {"action_reward", [&](const json& v) { c.action_reward = r.number("action_reward", v); }},
      {"other_vehicles", [&](const json& v) { c.other_vehicles = r.integer("other_vehicles", v, 0, 10000); }},
      {"speed_limit", [&](const json& v) { c.speed_limit = r.positive("speed_limit", v); }},
      {"terminate_off_road", [&](const json& v) { c.terminate_off_road = r.boolean("terminate_off_road", v); }},
      {"length", [&](const json& v) {
         const double length = r.number("length", v);
         if (length == 0)
           r.fail("length", "0 (a length drawn from numpy.random.default_rng() without a seed in highway-env, so not "
                  "reproducible) is not supported; give the straights' length in m");
         c.oval_length = r.positive("length", v);
       }},
      {"no_lanes", [&](const json& v) {
         if (v.is_number() && v.get<double>() == 0)
           r.fail("no_lanes", "0 (drawn from an unseeded generator in highway-env, whose reset then raises in "
                  "integers(0)) is not supported; give 1 or more lanes");
         c.oval_lanes = r.integer("no_lanes", v, 1, 100);
       }},
      {"block_lane", [&](const json& v) { c.block_lane = r.boolean("block_lane", v); }},
      {"force_decision", [&](const json& v) { c.force_decision = r.boolean("force_decision", v); }},
      {"observation", [&](const json& v) {
         // highway-env's configure() replaces the whole sub-config
         c.observation = ObservationConfig{};
         const json* agents = multi_agent_config(c, v, "MultiAgentObservation", "observation_config", source, "observation.");
         c.multi_agent_observation = agents != nullptr;
         if (agents) apply_observation(&c.observation, *agents, source, "observation.observation_config.");
         else apply_observation(&c.observation, v, source);
       }},
      {"action", [&](const json& v) {
         // configure() replaces the whole sub-config: without target_speeds, MDPVehicle's default
         c.target_speeds = EnvConfig{}.target_speeds;
         const json* agents = multi_agent_config(c, v, "MultiAgentAction", "action_config", source, "action.");
         c.multi_agent_action = agents != nullptr;
         if (agents) apply_action(&c, *agents, source, "action.action_config.");
         else apply_action(&c, v, source);
       }},
      {"other_vehicles_type", [&](const json& v) {
         const std::optional<DriverClass> driver = driver_class_from_path(r.string("other_vehicles_type", v));
         if (!driver) r.fail("other_vehicles_type", "unknown class " + v.dump() + "; known: " + driver_class_paths());
         c.other_vehicles_type = *driver;
       }},
      {"manual_control", [&](const json& v) {
         if (r.boolean("manual_control", v)) r.fail("manual_control", "only false is supported");
       }},
      {"neighbour_vehicles_connected_lanes", [&](const json& v) {
         c.neighbour_vehicles_connected_lanes = r.boolean("neighbour_vehicles_connected_lanes", v);
       }},
      {"screen_width", [&](const json& v) { c.screen_width = r.integer("screen_width", v, 1, 100000); }},
      {"screen_height", [&](const json& v) { c.screen_height = r.integer("screen_height", v, 1, 100000); }},
      {"centering_position", [&](const json& v) {
         const auto p = r.numbers("centering_position", v, 2);
         c.centering_position[0] = p[0];
         c.centering_position[1] = p[1];
       }},
      {"scaling", [&](const json& v) { c.scaling = r.positive("scaling", v); }},
      {"show_trajectories", ignored_bool("show_trajectories")},
      {"render_agent", ignored_bool("render_agent")},
      {"offscreen_rendering", ignored_bool("offscreen_rendering")},
      {"real_time_rendering", ignored_bool("real_time_rendering")},
      {"render_mode", ignored_string("render_mode")},
  });
  try {
    validate(c);
  } catch (const InputError& e) {
    throw InputError(std::string(source) + ": " + e.what());
  }
}

void validate(const EnvConfig& c) {
  if (c.simulation_frequency % c.policy_frequency != 0) {
    throw InputError("simulation_frequency (" + std::to_string(c.simulation_frequency) +
                     ") must be a multiple of policy_frequency (" + std::to_string(c.policy_frequency) + ")");
  }
  if (c.observation.type == ObservationType::kTimeToCollision &&
      static_cast<int>(c.observation.horizon / (1.0 / c.policy_frequency)) < 1) {
    throw InputError("observation.horizon (" + std::to_string(c.observation.horizon) +
                     " s) holds no time bin of 1/policy_frequency (" + std::to_string(c.policy_frequency) + " Hz)");
  }
  if ((c.observation.type == ObservationType::kKinematicsGoal) != (c.scenario == Scenario::kParking))
    throw InputError(c.scenario == Scenario::kParking
                         ? "observation.type: parking observes with \"KinematicsGoal\" only (its goal's features)"
                         : "observation.type: \"KinematicsGoal\" observes parking's goal, not " + c.preset + "'s");
  if (c.observation.type == ObservationType::kExit && c.scenario != Scenario::kExit)
    throw InputError("observation.type: \"ExitObservation\" observes exit's road, not " + c.preset + "'s");
  if (c.observation.type == ObservationType::kGrayscale &&
      static_cast<double>(c.observation.stack_size) * c.observation.image_width * c.observation.image_height > 1e8)
    throw InputError("observation.observation_shape / stack_size: " + std::to_string(c.observation.stack_size) + " x " +
                     std::to_string(c.observation.image_width) + " x " + std::to_string(c.observation.image_height) +
                     " pixels; the stack holds at most 10^8");
  if (c.observation.type == ObservationType::kAttributes && c.scenario != Scenario::kLaneKeeping)
    throw InputError("observation.type: \"AttributesObservation\" reads LaneKeepingEnv's state, derivative and "
                     "reference_state, which " + c.preset + " lacks");
  if (c.observation.type == ObservationType::kOccupancyGrid) {
    const GridShape grid = occupancy_grid_shape(c.observation);
    if (grid.x_cells < 1 || grid.y_cells < 1 || static_cast<double>(grid.x_cells) * grid.y_cells * grid.layers > 1e7)
      throw InputError("observation.grid_size / grid_step: " + std::to_string(grid.x_cells) + " x " +
                       std::to_string(grid.y_cells) + " cells; the grid needs 1 to 10^7 cells in all its layers");
  }
  if (c.scenario == Scenario::kExit && c.lanes_count < 2)
    throw InputError("lanes_count " + std::to_string(c.lanes_count) +
                     ": exit draws the other vehicles' lanes with p(i) = i / sum(lanes), which needs 2 or more");
  if (c.scenario == Scenario::kIntersection && c.other_vehicles_type != DriverClass::kIdm)
    throw InputError(std::string("other_vehicles_type ") + driver_class_path(c.other_vehicles_type) +
                     ": intersection sets its IDM constants on the class (DISTANCE_WANTED 7, COMFORT_ACC_MAX 6, "
                     "COMFORT_ACC_MIN -3); only IDMVehicle is supported there");
  if (is_racetrack(c.scenario) && c.other_vehicles_type != DriverClass::kIdm)
    throw InputError(std::string("other_vehicles_type ") + driver_class_path(c.other_vehicles_type) + ": " + c.preset +
                     " makes its other vehicles IDMVehicles whatever other_vehicles_type says; only IDMVehicle is accepted");
  if (c.scenario == Scenario::kIntersection && c.simulation_frequency < 2)
    throw InputError("simulation_frequency " + std::to_string(c.simulation_frequency) +
                     ": intersection's regulation runs every int(simulation_frequency / 2) sub-steps, which needs 2 or more");
  if (c.multi_agent_observation && c.scenario != Scenario::kIntersection)
    throw InputError("observation.type: " + several_agents_problem(c, "MultiAgentObservation"));
  if (c.multi_agent_observation && c.observation.type == ObservationType::kGrayscale)
    throw InputError("observation.observation_config.type: \"GrayscaleObservation\" under MultiAgentObservation "
                     "(a frame stack per agent) is not supported; observe the first ego's view without it");
  if (c.multi_agent_action && c.scenario != Scenario::kIntersection)
    throw InputError("action.type: " + several_agents_problem(c, "MultiAgentAction"));
  if (const std::string problem = action_problem(c); !problem.empty()) throw InputError(problem);
  if (c.initial_lane_id && *c.initial_lane_id >= c.lanes_count) {
    throw InputError("initial_lane_id " + std::to_string(*c.initial_lane_id) + " is not a lane of a " +
                     std::to_string(c.lanes_count) + "-lane road");
  }
}

namespace {

// The action sub-config with every key its type reads.
json action_json(const EnvConfig& c) {
  const ActionConfig& a = c.action;
  if (a.type == ActionType::kDiscreteMeta) {
    json out = {{"type", "DiscreteMetaAction"}, {"target_speeds", c.target_speeds}};
    if (!a.longitudinal) out["longitudinal"] = false;  // intersection's 3 actions
    if (!a.lateral) out["lateral"] = false;
    return out;
  }
  json out = {{"type", action_type_name(a.type)},
              {"acceleration_range", {a.acceleration_range[0], a.acceleration_range[1]}},
              {"steering_range", {a.steering_range[0], a.steering_range[1]}},
              {"longitudinal", a.longitudinal},
              {"lateral", a.lateral},
              {"dynamical", a.dynamical},
              {"clip", a.clip}};
  if (a.type == ActionType::kContinuous)
    out["speed_range"] = a.speed_range ? json{(*a.speed_range)[0], (*a.speed_range)[1]} : json(nullptr);
  else
    out["actions_per_axis"] = a.actions_per_axis;
  if (is_racetrack(c.scenario) || c.scenario == Scenario::kIntersection) out["target_speeds"] = c.target_speeds;
  return out;
}

}  // namespace

std::string config_to_json(const EnvConfig& c) {
  json features = json::array();
  for (Feature f : c.observation.features) features.push_back(feature_name(f));
  const ObservationConfig& oc = c.observation;
  json observation;
  if (oc.type == ObservationType::kKinematicsGoal) {
    observation = {{"type", "KinematicsGoal"}, {"features", features}, {"scales", oc.scales}, {"normalize", oc.normalize}};
  } else if (oc.type == ObservationType::kTimeToCollision) {
    observation = {{"type", "TimeToCollision"}, {"horizon", oc.horizon}};
  } else if (oc.type == ObservationType::kGrayscale) {
    observation = {{"type", "GrayscaleObservation"},
                   {"observation_shape", {oc.image_width, oc.image_height}},
                   {"stack_size", oc.stack_size},
                   {"weights", *oc.weights},
                   {"scaling", oc.image_scaling ? json(*oc.image_scaling) : json(nullptr)},
                   {"centering_position", oc.image_centering ? json(*oc.image_centering) : json(nullptr)}};
  } else if (oc.type == ObservationType::kAttributes) {
    json attributes = json::array();
    for (Attribute a : oc.attributes) attributes.push_back(attribute_name(a));
    observation = {{"type", "AttributesObservation"}, {"attributes", attributes}};
  } else if (oc.type == ObservationType::kLidar) {
    observation = {{"type", "LidarObservation"}, {"cells", oc.cells}, {"maximum_range", oc.maximum_range},
                   {"normalize", oc.normalize}};
  } else if (oc.type == ObservationType::kOccupancyGrid) {
    observation = {{"type", "OccupancyGrid"},
                   {"features", features},
                   {"grid_size", {{oc.grid_size[0][0], oc.grid_size[0][1]}, {oc.grid_size[1][0], oc.grid_size[1][1]}}},
                   {"grid_step", {oc.grid_step[0], oc.grid_step[1]}},
                   {"features_range", nullptr},
                   {"absolute", false},
                   {"align_to_vehicle_axes", oc.align_to_vehicle_axes},
                   {"clip", oc.clip},
                   {"as_image", oc.as_image}};
  } else {
    observation = {{"type", oc.type == ObservationType::kExit ? "ExitObservation" : "Kinematics"},
                   {"vehicles_count", oc.vehicles_count},
                   {"features", features},
                   {"absolute", oc.absolute},
                   {"normalize", oc.normalize},
                   {"clip", oc.clip},
                   {"see_behind", oc.see_behind},
                   {"order", "sorted"}};
  }
  if (!oc.features_range.empty()) {
    json ranges = json::object();
    for (const FeatureScale& f : oc.features_range) ranges[feature_name(f.feature)] = {f.low, f.high};
    observation["features_range"] = ranges;
  }
  json out = {
      {"observation", observation},
      {"action", c.multi_agent_action ? json{{"type", "MultiAgentAction"}, {"action_config", action_json(c)}} : action_json(c)},
      {"simulation_frequency", c.simulation_frequency},
      {"policy_frequency", c.policy_frequency},
      {"other_vehicles_type", driver_class_path(c.other_vehicles_type)},
      {"screen_width", c.screen_width},
      {"screen_height", c.screen_height},
      {"centering_position", {c.centering_position[0], c.centering_position[1]}},
      {"scaling", c.scaling},
  };
  if (c.scenario == Scenario::kParking) {
    out.update({{"neighbour_vehicles_connected_lanes", c.neighbour_vehicles_connected_lanes},
                {"reward_weights", c.reward_weights},
                {"success_goal_reward", c.success_goal_reward},
                {"collision_reward", c.collision_reward},
                {"steering_range", c.parking_steering_range},
                {"duration", c.duration},
                {"controlled_vehicles", c.controlled_vehicles},
                {"vehicles_count", c.vehicles_count},
                {"add_walls", c.add_walls}});
    return out.dump();
  }
  if (c.scenario == Scenario::kLaneKeeping) {
    out.update({{"neighbour_vehicles_connected_lanes", c.neighbour_vehicles_connected_lanes},
                {"state_noise", c.state_noise},
                {"derivative_noise", c.derivative_noise}});
    return out.dump();
  }
  out.update({{"collision_reward", c.collision_reward}, {"high_speed_reward", c.high_speed_reward}});
  if (c.scenario == Scenario::kIntersection) {
    json ranges = json::object();
    for (const FeatureScale& f : c.observation.features_range) ranges[feature_name(f.feature)] = {f.low, f.high};
    if (!c.observation.features_range.empty()) out["observation"]["features_range"] = ranges;
    if (c.multi_agent_observation)
      out["observation"] = {{"type", "MultiAgentObservation"}, {"observation_config", out["observation"]}};
    out.update({{"neighbour_vehicles_connected_lanes", c.neighbour_vehicles_connected_lanes},
                {"duration", c.duration},
                {"destination", c.destination.empty() ? json(nullptr) : json(c.destination)},
                {"controlled_vehicles", c.controlled_vehicles},
                {"initial_vehicle_count", c.initial_vehicle_count},
                {"spawn_probability", c.spawn_probability},
                {"arrived_reward", c.arrived_reward},
                {"reward_speed_range", {c.reward_speed_min, c.reward_speed_max}},
                {"normalize_reward", c.normalize_reward},
                {"offroad_terminal", c.offroad_terminal}});
    return out.dump();
  }
  if (is_racetrack(c.scenario)) {
    out.erase("high_speed_reward");
    out.update({{"neighbour_vehicles_connected_lanes", c.neighbour_vehicles_connected_lanes},
                {"duration", c.duration},
                {"lane_centering_cost", c.lane_centering_cost},
                {"lane_centering_reward", c.lane_centering_reward},
                {"action_reward", c.action_reward},
                {"controlled_vehicles", c.controlled_vehicles},
                {"other_vehicles", c.other_vehicles},
                {"speed_limit", c.speed_limit},
                {"terminate_off_road", c.terminate_off_road}});
    if (c.scenario == Scenario::kRacetrackOval) {
      out.update({{"length", c.oval_length}, {"no_lanes", c.oval_lanes}, {"block_lane", c.block_lane},
                  {"force_decision", c.force_decision}});
    }
    return out.dump();
  }
  if (c.scenario == Scenario::kTwoWay) {
    out["neighbour_vehicles_connected_lanes"] = c.neighbour_vehicles_connected_lanes;
    out["left_lane_constraint"] = c.left_lane_constraint;
    out["left_lane_reward"] = c.left_lane_reward;
    return out.dump();
  }
  if (c.scenario == Scenario::kUTurn) {
    out.update({{"neighbour_vehicles_connected_lanes", c.neighbour_vehicles_connected_lanes},
                {"left_lane_reward", c.left_lane_reward},
                {"reward_speed_range", {c.reward_speed_min, c.reward_speed_max}},
                {"duration", c.duration},
                {"normalize_reward", c.normalize_reward},
                {"offroad_terminal", c.offroad_terminal}});
    return out.dump();
  }
  out.update({
      {"right_lane_reward", c.right_lane_reward},
      {"lane_change_reward", c.lane_change_reward},
      {"reward_speed_range", {c.reward_speed_min, c.reward_speed_max}},
  });
  if (!c.observation.include_obstacles) out["observation"]["include_obstacles"] = false;
  if (c.scenario == Scenario::kRoundabout || c.scenario == Scenario::kRoundaboutGeneric) {
    out.update({
        {"neighbour_vehicles_connected_lanes", c.neighbour_vehicles_connected_lanes},
        {"incoming_vehicle_destination",
         c.incoming_vehicle_destination ? json(*c.incoming_vehicle_destination) : json(nullptr)},
        {"duration", c.duration},
        {"normalize_reward", c.normalize_reward},
    });
    out.erase("reward_speed_range");
    if (c.scenario == Scenario::kRoundaboutGeneric) {
      out.update({{"roundabout_radius", c.roundabout_radius},
                  {"roundabout_lanes", c.roundabout_lanes},
                  {"vehicles_count", c.vehicles_count}});
    }
    return out.dump();
  }
  if (c.scenario == Scenario::kExit) {
    out.update({
        {"lanes_count", c.lanes_count},
        {"vehicles_count", c.vehicles_count},
        {"controlled_vehicles", 1},
        {"initial_lane_id", c.initial_lane_id ? json(*c.initial_lane_id) : json(nullptr)},
        {"offroad_terminal", c.offroad_terminal},
        {"duration", c.duration},
        {"ego_spacing", c.ego_spacing},
        {"vehicles_density", c.vehicles_density},
        {"neighbour_vehicles_connected_lanes", c.neighbour_vehicles_connected_lanes},
        {"normalize_reward", c.normalize_reward},
        {"goal_reward", c.goal_reward},
    });
    return out.dump();
  }
  if (c.scenario == Scenario::kMerge || c.scenario == Scenario::kMergeGeneric) {
    out["neighbour_vehicles_connected_lanes"] = c.neighbour_vehicles_connected_lanes;
    out["merging_speed_reward"] = c.merging_speed_reward;
    if (c.scenario == Scenario::kMergeGeneric) {
      out.update({{"lanes_count", c.lanes_count},
                  {"vehicles_count", c.vehicles_count},
                  {"before_merge_length", c.before_merge_length},
                  {"converge_merge_length", c.converge_merge_length},
                  {"parallel_merge_length", c.parallel_merge_length},
                  {"after_merge_length", c.after_merge_length}});
    }
    return out.dump();
  }
  out.update({
      {"lanes_count", c.lanes_count},
      {"vehicles_count", c.vehicles_count},
      {"controlled_vehicles", 1},
      {"initial_lane_id", c.initial_lane_id ? json(*c.initial_lane_id) : json(nullptr)},
      {"duration", c.duration},
      {"ego_spacing", c.ego_spacing},
      {"vehicles_density", c.vehicles_density},
      {"npc_collisions", c.npc_collisions},
      {"neighbour_vehicles_connected_lanes", c.neighbour_vehicles_connected_lanes},
      {"normalize_reward", c.normalize_reward},
      {"offroad_terminal", c.offroad_terminal},
  });
  return out.dump();
}

}  // namespace sarad::sim
