// Scene files: a hand-written or dumped starting state.
//
// Format (tests/data/highway-env/README.md): {"ego": {...}, "others": [...]},
// each vehicle with x and lane (or y), speed, optional heading (0),
// target_speed (speed; the ego's snapped to the nearest target speed),
// target_lane (lane); others optional delta (4.0) and timer (frac(pi (x + y))).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "sim/vehicle.h"

namespace sarad::sim {

struct SceneVehicle {
  double x = 0;
  std::optional<int> lane;  // when set, y = 4 lane
  std::optional<double> y;
  double speed = 0;  // [m/s]
  double heading = 0;
  std::optional<double> target_speed;
  std::optional<int> target_lane;
  std::optional<double> delta;  // others only
  std::optional<double> timer;  // others only
};

struct Scene {
  std::string source = "scene";  // names it in errors: the file, or what parse_scene was told
  SceneVehicle ego;
  std::vector<SceneVehicle> others;
};

// Parses a scene; `source` names the text in errors. Throws InputError.
Scene parse_scene(const std::string& json_text, const std::string& source);
// Reads and parses a scene file. Throws InputError naming the file.
Scene load_scene(const std::string& path);
// The state's vehicles as a scene JSON object (all fields written).
std::string scene_to_json(const EnvState& state);

}  // namespace sarad::sim
