#include "safety/features.h"

#include <algorithm>
#include <cmath>

#include "sim/traffic_view.h"

namespace sarad::safety {
namespace {

constexpr int kLaneFeatures = 7;
constexpr int kEgoFeatures = 5;
constexpr int kTargetFeatures = 6;
constexpr double kMaxGap = 200;  // [m]
constexpr double kMaxTtc = 100;  // [s]
constexpr double kLaneWidth = 4;  // [m] highway-env's default

int observation_size(const sim::EnvConfig& c) {
  return c.observation.vehicles_count * static_cast<int>(c.observation.features.size());
}

float gap(double g) { return static_cast<float>(std::min(g, kMaxGap)); }
float ttc(double t) { return static_cast<float>(std::min(t, kMaxTtc)); }

}  // namespace

Situation situation_of(const sim::HighwayEnv& env) {
  return {&env.config(), &env.state(), env.observation().data(), env.available_actions()};
}

int feature_count(const sim::EnvConfig& config) {
  return observation_size(config) + sim::kNumActions + 3 * kLaneFeatures + kEgoFeatures + 1 + kTargetFeatures;
}

std::vector<std::string> feature_names(const sim::EnvConfig& config) {
  std::vector<std::string> names;
  for (int r = 0; r < config.observation.vehicles_count; ++r) {
    for (sim::Feature f : config.observation.features)
      names.push_back("obs" + std::to_string(r) + "_" + sim::feature_name(f));
  }
  for (int a = 0; a < sim::kNumActions; ++a) names.push_back(std::string("action_") + sim::action_name(a));
  for (const char* lane : {"left", "own", "right"}) {
    for (const char* f : {"exists", "gap_ahead", "dv_ahead", "ttc_ahead", "gap_behind", "dv_behind", "ttc_behind"})
      names.push_back(std::string(lane) + "_" + f);
  }
  for (const char* f : {"ego_speed", "ego_target_speed", "ego_lane", "ego_changing_lanes", "ego_lateral_offset",
                        "action_available", "target_exists", "target_gap_ahead", "target_ttc_ahead",
                        "target_gap_behind", "target_ttc_behind", "target_speed_after"})
    names.push_back(f);
  return names;
}

void features(const Situation& s, int action, float* out) {
  const sim::EnvConfig& config = *s.config;
  const int obs = observation_size(config);
  std::copy(s.observation, s.observation + obs, out);
  float* f = out + obs;
  for (int a = 0; a < sim::kNumActions; ++a) *f++ = a == action ? 1.0f : 0.0f;
  const sim::TrafficView view = sim::view_of(config, *s.state);
  for (const sim::LaneGaps& g : view.lanes) {
    *f++ = g.exists ? 1.0f : 0.0f;
    const bool ahead = g.exists && g.gap_ahead < 1e8, behind = g.exists && g.gap_behind < 1e8;
    *f++ = g.exists ? gap(g.gap_ahead) : 0.0f;
    *f++ = ahead ? static_cast<float>(g.lead_speed - view.speed) : 0.0f;
    *f++ = g.exists ? ttc(g.ttc_ahead) : 0.0f;
    *f++ = g.exists ? gap(g.gap_behind) : 0.0f;
    *f++ = behind ? static_cast<float>(g.rear_speed - view.speed) : 0.0f;
    *f++ = g.exists ? ttc(g.ttc_behind) : 0.0f;
  }
  const sim::Vehicle& ego = s.state->vehicles.front();
  *f++ = static_cast<float>(ego.speed);
  *f++ = static_cast<float>(ego.target_speed);
  *f++ = config.lanes_count > 1 ? static_cast<float>(ego.lane) / static_cast<float>(config.lanes_count - 1) : 0.0f;
  *f++ = ego.lane != ego.target_lane ? 1.0f : 0.0f;
  *f++ = static_cast<float>(ego.y - ego.target_lane * kLaneWidth);
  *f++ = s.available.contains(action) ? 1.0f : 0.0f;
  const int offset = action == sim::kLaneLeft ? 0 : action == sim::kLaneRight ? 2 : 1;
  const sim::LaneGaps& target = view.lanes[static_cast<size_t>(offset)];
  *f++ = target.exists ? 1.0f : 0.0f;
  *f++ = target.exists ? gap(target.gap_ahead) : 0.0f;
  *f++ = target.exists ? ttc(target.ttc_ahead) : 0.0f;
  *f++ = target.exists ? gap(target.gap_behind) : 0.0f;
  *f++ = target.exists ? ttc(target.ttc_behind) : 0.0f;
  const std::vector<double>& speeds = config.target_speeds;
  int index = ego.speed_index;
  if (action == sim::kFaster) index = std::min(index + 1, static_cast<int>(speeds.size()) - 1);
  if (action == sim::kSlower) index = std::max(index - 1, 0);
  *f++ = speeds.empty() ? static_cast<float>(ego.target_speed) : static_cast<float>(speeds[static_cast<size_t>(index)]);
}

}  // namespace sarad::safety
