#include "render/viewer.h"

#include <cmath>
#include <map>
#include <set>
#include <tuple>
#include <nlohmann/json.hpp>

#include "render/viewer_assets.h"
#include "sim/highway_env.h"
#include "sim/road.h"

namespace sarad::render {

namespace {

using nlohmann::json;

std::string css_colour(sim::Colour c) {
  const sim::Rgb& rgb = sim::palette()[c];
  return "rgb(" + std::to_string(rgb.r) + "," + std::to_string(rgb.g) + "," + std::to_string(rgb.b) + ")";
}

// Millimetres and milliradians are finer than any pixel.
double rounded(double v, double unit) { return std::round(v / unit) * unit; }

// Per frame its camera's origin [m] and the vehicles (x, y, heading, flags:
// 1 ego, 2 crashed, 4 road object, 8 LinearVehicle family);
// the road as the lane markings any frame shows, each once (x0, y0, x1, y1 [m]).
json episode_json(const Recording& r, const sim::ViewOptions& view, int zoom) {
  json frames = json::array(), cameras = json::array(), markings = json::array();
  std::set<std::tuple<sim::LaneId, int, int>> drawn;
  std::vector<sim::Marking> visible;
  for (const sim::Frame& f : r.frames) {
    json row = json::array();
    for (const sim::VehiclePose& v : f.vehicles) {
      row.push_back(rounded(v.x, 1e-3));
      row.push_back(rounded(v.y, 1e-3));
      row.push_back(rounded(v.heading, 1e-4));
      row.push_back((v.ego ? 1 : 0) | (v.crashed ? 2 : 0) | (v.obstacle ? 4 : 0) | (v.linear ? 8 : 0));
    }
    frames.push_back(std::move(row));
    if (f.vehicles.empty()) {
      cameras.push_back({0, 0});
      continue;
    }
    const sim::Camera camera = sim::camera_for(*r.road, f.ego(), view);
    cameras.push_back({rounded(camera.origin_x, 1e-3), rounded(camera.origin_y, 1e-3)});
    sim::visible_markings(*r.road, camera, view, &visible);
    for (const sim::Marking& m : visible) {
      if (!drawn.insert({m.lane, m.side, m.piece}).second) continue;
      for (double v : {m.from.x, m.from.y, m.to.x, m.to.y}) markings.push_back(rounded(v, 1e-3));
    }
  }
  json steps = json::array();
  for (const StepNote& s : r.steps) {
    steps.push_back({{"action", s.action_label.empty() ? sim::action_name(s.action) : s.action_label},
                     {"proposed", s.proposed >= 0 ? json(sim::action_name(s.proposed)) : json(nullptr)},
                     {"source", s.source},
                     {"risk", std::isnan(s.risk) ? json(nullptr) : json(rounded(s.risk, 1e-4))},
                     {"note", s.note},
                     {"scene", s.scene_text},
                     {"reward", rounded(s.reward, 1e-4)},
                     {"speed", rounded(s.speed, 1e-3)},
                     {"crashed", s.crashed}});
  }
  return {{"title", r.title},
          {"sim_hz", r.simulation_frequency},
          {"frames_per_step", r.frames_per_step},
          {"view", {{"width", view.width * zoom}, {"height", view.height * zoom}, {"scaling", view.scaling * zoom}}},
          {"look",
           {{"length", sim::Road::kVehicleLength},
            {"width", sim::Road::kVehicleWidth},
            {"obstacle_size", sim::kObstacleSize},
            {"stripe_width", sim::kStripeWidth},
            {"headlight_length", sim::kHeadlightLength},
            {"headlight_width", sim::kHeadlightWidth}}},
          {"colours",
           {{"road", css_colour(sim::kRoad)},
            {"marking", css_colour(sim::kMarking)},
            {"outline", css_colour(sim::kOutline)},
            {"ego", css_colour(sim::kEgo)},
            {"ego_light", css_colour(sim::kEgoLight)},
            {"other", css_colour(sim::kOther)},
            {"other_light", css_colour(sim::kOtherLight)},
            {"crashed", css_colour(sim::kCrashed)},
            {"crashed_light", css_colour(sim::kCrashedLight)},
            {"obstacle", css_colour(sim::kObstacle)},
            {"linear", css_colour(sim::kLinear)},
            {"linear_light", css_colour(sim::kLinearLight)}}},
          {"markings", std::move(markings)},
          {"cameras", std::move(cameras)},
          {"frames", std::move(frames)},
          {"steps", std::move(steps)}};
}

std::string html_escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

// '<' only occurs inside JSON strings, where \u003c means the same: the data
// can then never close its <script> element.
std::string script_safe(const std::string& json_text) {
  std::string out;
  out.reserve(json_text.size());
  for (char c : json_text) {
    if (c == '<') {
      out += "\\u003c";
    } else {
      out += c;
    }
  }
  return out;
}

// `page` with each {{name}} replaced by its value, in one pass (values are
// not searched again, so text in them stays as it is).
std::string fill(const std::string& page, const std::map<std::string, std::string>& values) {
  std::string out;
  size_t from = 0;
  for (size_t at = page.find("{{"); at != std::string::npos; at = page.find("{{", from)) {
    const size_t end = page.find("}}", at);
    out.append(page, from, at - from);
    out += values.at(page.substr(at + 2, end - at - 2));  // the page names only these
    from = end + 2;
  }
  return out.append(page, from);
}

}  // namespace

std::string viewer_html(const Recording& recording, const sim::ViewOptions& view, int zoom) {
  return fill(kViewerPage, {{"style", kViewerStyle},
                            {"script", kViewerScript},
                            {"episode", script_safe(episode_json(recording, view, zoom).dump())},
                            {"title", html_escape(recording.title)}});
}

}  // namespace sarad::render
