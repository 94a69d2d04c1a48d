#include "sim/scene.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "base/error.h"
#include "base/files.h"

namespace sarad::sim {
namespace {

using nlohmann::json;

SceneVehicle parse_vehicle(const json& j, const std::string& where, bool is_ego) {
  if (!j.is_object()) throw InputError(where + ": expected an object");
  auto number = [&](const char* key) -> std::optional<double> {
    if (!j.contains(key) || j[key].is_null()) return std::nullopt;
    if (!j[key].is_number()) throw InputError(where + "." + key + ": expected a number, got " + j[key].dump());
    const double value = j[key].get<double>();
    if (!std::isfinite(value)) throw InputError(where + "." + key + ": must be finite");
    return value;
  };
  auto integer = [&](const char* key) -> std::optional<int> {
    const auto value = number(key);
    if (value && *value != std::floor(*value))
      throw InputError(where + "." + key + ": expected an integer lane id, got " + j[key].dump());
    return value ? std::optional<int>(static_cast<int>(*value)) : std::nullopt;
  };
  static const char* kKnown[] = {"x", "y", "lane", "speed", "heading", "target_speed", "target_lane", "delta", "timer"};
  for (const auto& [key, _] : j.items()) {
    if (std::find(std::begin(kKnown), std::end(kKnown), key) == std::end(kKnown) ||
        (is_ego && (key == "delta" || key == "timer")))
      throw InputError(where + "." + key + ": unknown field");
  }
  SceneVehicle v;
  const auto x = number("x");
  if (!x) throw InputError(where + ": missing \"x\"");
  v.x = *x;
  v.lane = integer("lane");
  v.y = number("y");
  if (!v.lane && !v.y) throw InputError(where + ": needs \"lane\" or \"y\"");
  const auto speed = number("speed");
  if (!speed) throw InputError(where + ": missing \"speed\"");
  v.speed = *speed;
  v.heading = number("heading").value_or(0.0);
  v.target_speed = number("target_speed");
  v.target_lane = integer("target_lane");
  v.delta = number("delta");
  v.timer = number("timer");
  return v;
}

json vehicle_json(const Vehicle& v) {
  json j = {{"x", v.x},         {"y", v.y},           {"heading", v.heading},
            {"speed", v.speed}, {"target_speed", v.target_speed}, {"target_lane", v.target_lane},
            {"lane", v.lane}};
  if (!v.is_ego) {
    j["delta"] = v.delta;
    j["timer"] = v.timer;
  }
  return j;
}

}  // namespace

Scene parse_scene(const std::string& json_text, const std::string& source) {
  json root;
  try {
    root = json::parse(json_text);
  } catch (const json::exception& e) {  // a syntax error, or a number past double (1e999)
    throw InputError(source + ": not valid JSON: " + e.what());
  }
  if (!root.is_object() || !root.contains("ego")) throw InputError(source + ": expected {\"ego\": {...}, \"others\": [...]}");
  for (const auto& [key, _] : root.items()) {
    if (key != "ego" && key != "others") throw InputError(source + ": " + key + ": unknown field");
  }
  Scene scene;
  scene.source = source;
  scene.ego = parse_vehicle(root["ego"], source + ": ego", true);
  if (root.contains("others")) {
    if (!root["others"].is_array()) throw InputError(source + ": others: expected a list");
    for (size_t k = 0; k < root["others"].size(); ++k) {
      scene.others.push_back(parse_vehicle(root["others"][k], source + ": others[" + std::to_string(k) + "]", false));
    }
  }
  return scene;
}

Scene load_scene(const std::string& path) { return parse_scene(read_file(path), path); }

std::string scene_to_json(const EnvState& state) {
  json others = json::array();
  for (size_t k = 1; k < state.vehicles.size(); ++k) others.push_back(vehicle_json(state.vehicles[k]));
  return json{{"ego", vehicle_json(state.vehicles.front())}, {"others", others}}.dump(1);
}

}  // namespace sarad::sim
