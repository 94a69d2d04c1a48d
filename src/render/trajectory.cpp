#include "render/trajectory.h"

#include <nlohmann/json.hpp>
#include <sstream>

#include "base/error.h"
#include "base/files.h"
#include "sim/highway_env.h"
#include "sim/scenario.h"

namespace sarad::render {

namespace {

using nlohmann::json;

// Column positions of the pose fields in a row layout ("veh_fields",
// "frame_fields", "obj_fields"; road objects have no speed).
struct Columns {
  size_t x = 0, y = 0, heading = 0, speed = 0, crashed = 0, width = 0;
};

Columns columns_of(const json& fields, const std::string& where, bool with_speed = true) {
  if (!fields.is_array()) throw InputError(where + ": the field list is missing");
  const auto find = [&](const char* name) {
    for (size_t i = 0; i < fields.size(); ++i) {
      if (fields[i] == name) return i;
    }
    throw InputError(where + ": no field '" + name + "'");
  };
  return {find("x"), find("y"), find("heading"), with_speed ? find("speed") : 0, find("crashed"), fields.size()};
}

// Vehicle rows (the ego first; the last `objects` of them road objects), then
// road-object rows (highway-env's "obj").
sim::Frame frame_from(const json& rows, const Columns& c, int objects, const std::string& where) {
  if (!rows.is_array() || rows.empty()) throw InputError(where + ": expected vehicle rows");
  sim::Frame frame;
  for (size_t i = 0; i < rows.size(); ++i) {
    const json& row = rows[i];
    if (!row.is_array() || row.size() != c.width) throw InputError(where + ": a vehicle row of the wrong length");
    frame.vehicles.push_back({row[c.x].get<float>(), row[c.y].get<float>(), row[c.heading].get<float>(), i == 0,
                              row[c.crashed].get<int>() != 0, i + objects >= rows.size()});
  }
  return frame;
}

void add_objects(const json& rows, const Columns& c, const std::string& where, sim::Frame* frame) {
  if (!rows.is_array()) throw InputError(where + ": expected road-object rows");
  for (const json& row : rows) {
    if (!row.is_array() || row.size() != c.width) throw InputError(where + ": a road-object row of the wrong length");
    frame->vehicles.push_back({row[c.x].get<float>(), row[c.y].get<float>(), row[c.heading].get<float>(), false,
                               row[c.crashed].get<int>() != 0, true});
  }
}

// The env of a header: its preset with the recorded config.
sim::EnvConfig config_of(const json& header, const std::string& where) {
  sim::EnvConfig config;
  try {
    config = sim::make_preset(header.at("env").get<std::string>());
  } catch (const InputError& e) {
    throw InputError(where + ": " + e.what());
  }
  sim::apply_config_json(&config, header.at("config").dump(), where + ": config");
  sim::validate(config);
  return config;
}

}  // namespace

Recording read_trajectory(const std::string& path) {
  std::istringstream in(read_file(path));
  Recording r;
  r.title = path;
  Columns veh, frames, objects;
  bool has_frames = false, has_objects = false;
  int object_rows = 0;  // sarad's: the road objects among the vehicle rows
  std::string scene_text;  // of the last state: a line's scene text describes the state after it
  int line_number = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_number;
    if (line.empty()) continue;
    const std::string where = path + ":" + std::to_string(line_number);
    try {
      const json j = json::parse(line);
      const std::string kind = j.at("kind").get<std::string>();
      if (kind == "header") {
        const sim::EnvConfig config = config_of(j, where);
        r.road = sim::make_scenario_rules(config)->road();
        r.view = sim::view_of(config);
        const int simulation = config.simulation_frequency, policy = config.policy_frequency;
        veh = columns_of(j.at("veh_fields"), where);
        has_frames = j.contains("frame_fields");
        if (has_frames) frames = columns_of(j.at("frame_fields"), where);
        has_objects = j.contains("obj_fields");
        if (has_objects) objects = columns_of(j.at("obj_fields"), where, false);
        object_rows = j.value("objects", 0);
        r.simulation_frequency = has_frames ? simulation : policy;  // without frames, one frame per policy step
        r.frames_per_step = has_frames ? simulation / policy : 1;
      } else if (kind == "reset") {
        if (veh.width == 0) throw InputError(where + ": the reset line comes before the header");
        r.frames.push_back(frame_from(j.at("veh"), veh, object_rows, where));
        if (has_objects) add_objects(j.at("obj"), objects, where, &r.frames.back());
        scene_text = j.value("scene_text", "");
      } else if (kind == "step") {
        if (r.frames.empty()) throw InputError(where + ": a step before the reset line");
        if (has_frames) {
          const json& step_frames = j.at("frames");
          if (!step_frames.is_array() || static_cast<int>(step_frames.size()) != r.frames_per_step)
            throw InputError(where + ": expected " + std::to_string(r.frames_per_step) + " frames");
          for (const json& rows : step_frames) {
            r.frames.push_back(frame_from(rows, frames, object_rows, where));
            if (has_objects) add_objects(j.at("obj"), objects, where, &r.frames.back());  // objects never move
          }
        } else {
          r.frames.push_back(frame_from(j.at("veh"), veh, object_rows, where));
          if (has_objects) add_objects(j.at("obj"), objects, where, &r.frames.back());
        }
        StepNote note;
        note.action = j.at("action").get<int>();
        if (note.action < 0 || note.action >= sim::kNumActions) throw InputError(where + ": action out of range");
        note.source = "recorded";
        note.reward = j.at("reward").get<double>();
        note.speed = j.at("veh").at(0).at(veh.speed).get<double>();
        note.crashed = r.frames.back().ego().crashed;
        note.scene_text = std::move(scene_text);
        scene_text = j.value("scene_text", "");
        r.steps.push_back(std::move(note));
      }
    } catch (const json::exception& e) {
      throw InputError(where + ": " + e.what());
    }
  }
  if (r.frames.empty()) throw InputError(path + ": no reset line (not a trajectory file)");
  return r;
}

}  // namespace sarad::render
