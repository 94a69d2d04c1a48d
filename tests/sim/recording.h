// Reading highway-env's scenario recordings (tests/data/highway-env/scn_*.jsonl,
// format in its README) and checking an env's state against their lines.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/highway_env.h"
#include "test_util.h"

namespace sarad::sim::recording {

using json = nlohmann::json;

// The lines of a recording: header, reset, steps (the "end" line dropped).
inline std::vector<json> read(const std::string& name) {
  std::vector<json> lines;
  for (const std::string& line : testing::read_lines(testing::data_path("highway-env/" + name))) {
    json j = json::parse(line);
    if (j["kind"] != "end") lines.push_back(std::move(j));
  }
  return lines;
}

template <typename Json>  // json or ordered_json
LaneId lane_of(const RoadNetwork& network, const Json& index) {
  const std::string from = index[0], to = index[1];
  const int id = index[2];
  return network.lane_id(from, to, id);
}

// A recorded route ([[from, to, id or null], ...] or null) as a Route.
template <typename Json>
Route route_of(const RoadNetwork& network, const Json& steps) {
  Route route;
  if (steps.is_null()) return route;
  for (const auto& step : steps) {
    const std::string from = step[0], to = step[1];
    const int id = step[2].is_null() ? LaneIndex::kAnyLane : static_cast<int>(step[2]);
    route.push_back({network.node(from), network.node(to), id});
  }
  return route;
}

// Field `name` of a recorded vehicle row (fields: the header's veh_fields).
inline const json& field(const json& header, const json& row, const char* name) {
  const json& fields = header["veh_fields"];
  for (size_t k = 0; k < fields.size(); ++k) {
    if (fields[k] == name) return row[k];
  }
  throw std::out_of_range(name);
}

// Within 1e-9 relative to max(1, |want|): the recordings are repr-exact.
inline void expect_close(double got, double want, const std::string& what) {
  EXPECT_NEAR(got, want, 1e-9 * std::max(1.0, std::fabs(want))) << what;
}

// The vehicles (then the road objects) of a reset or step line: kinematics,
// lanes, routes, crash flags, the ego's speed index, the others' IDM state.
inline void expect_vehicles(const json& header, const json& line, const EnvState& state, const std::string& where) {
  const RoadNetwork& road = *state.road;
  const json& rows = line["veh"];
  const json& objects = line["obj"];
  ASSERT_EQ(state.vehicles.size(), rows.size() + objects.size()) << where;
  for (size_t k = 0; k < rows.size(); ++k) {
    const std::string at = where + " vehicle " + std::to_string(k);
    const Vehicle& v = state.vehicles[k];
    const json& row = rows[k];
    EXPECT_EQ(v.is_ego, k == 0) << at;
    EXPECT_FALSE(v.is_obstacle) << at;
    for (const auto& [name, value] : {std::pair{"x", v.x}, std::pair{"y", v.y}, std::pair{"vx", v.vx()},
                                      std::pair{"vy", v.vy()}, std::pair{"heading", v.heading},
                                      std::pair{"speed", v.speed}, std::pair{"target_speed", v.target_speed}}) {
      expect_close(value, field(header, row, name).get<double>(), at + " " + name);
    }
    EXPECT_EQ(v.lane, lane_of(road, field(header, row, "lane"))) << at;
    EXPECT_EQ(v.target_lane, lane_of(road, field(header, row, "target_lane"))) << at;
    EXPECT_EQ(v.route, route_of(road, field(header, row, "route"))) << at;
    EXPECT_EQ(v.crashed, field(header, row, "crashed").get<bool>()) << at;
    if (k == 0) {
      EXPECT_EQ(v.speed_index, field(header, row, "speed_index").get<int>()) << at;
    } else {
      expect_close(v.timer, field(header, row, "timer").get<double>(), at + " timer");
      expect_close(v.delta, field(header, row, "delta").get<double>(), at + " delta");
    }
  }
  for (size_t k = 0; k < objects.size(); ++k) {  // obj_fields: id, kind, x, y, heading, crashed, hit
    const std::string at = where + " object " + std::to_string(k);
    const Vehicle& o = state.vehicles[rows.size() + k];
    EXPECT_TRUE(o.is_obstacle) << at;
    EXPECT_EQ(o.x, objects[k][2].get<double>()) << at;
    EXPECT_EQ(o.y, objects[k][3].get<double>()) << at;
    EXPECT_EQ(o.heading, objects[k][4].get<double>()) << at;
    EXPECT_EQ(o.speed, 0) << at;
    EXPECT_EQ(o.crashed, objects[k][5].get<bool>()) << at;
  }
}

inline void expect_observation(const json& line, const Observation& obs, int columns, const std::string& where) {
  const json& rows = line["obs"];
  ASSERT_EQ(obs.size(), rows.size() * columns) << where;
  for (size_t r = 0; r < rows.size(); ++r) {
    for (int c = 0; c < columns; ++c) {
      EXPECT_EQ(obs[r * columns + c], rows[r][c].get<float>()) << where << " obs " << r << "," << c;
    }
  }
}

// info["rewards"]: exactly `scenario`'s terms.
inline void expect_terms(Scenario scenario, const RewardTerms& terms, const json& want, const std::string& where) {
  ASSERT_EQ(want.size(), reward_term_names(scenario).size()) << where;
  for (const RewardTermName& t : reward_term_names(scenario)) {
    const json& value = want.at(t.name);  // collision, lane change, on road are Python bools
    expect_close(terms.*t.term, value.is_boolean() ? double{value.get<bool>()} : value.get<double>(),
                 where + " " + t.name);
  }
}

// The recorded episode from its seed and actions, on the preset the header
// names with the header's config: every vehicle and object, the
// observation, reward, terms, end flags, info and available actions.
inline void expect_replay(const std::vector<json>& lines) {
  const json& header = lines[0];
  EnvConfig config = make_preset(header["env"].get<std::string>());
  apply_config_json(&config, header["config"].dump(), "header");
  HighwayEnv env(config);
  const int columns = env.observation_columns();
  env.reset(header["seed"].get<uint64_t>());
  expect_vehicles(header, lines[1], env.state(), "reset");
  expect_observation(lines[1], env.observation(), columns, "reset");
  expect_terms(config.scenario, env.reward_terms(lines[1]["info"]["action"].get<int>()), lines[1]["info"]["rewards"],
               "reset");
  ASSERT_GT(lines.size(), 2u);
  for (size_t k = 2; k < lines.size(); ++k) {
    const json& line = lines[k];
    const std::string where = "t=" + std::to_string(line["t"].get<int>());
    const StepResult& r = env.step(line["action"].get<int>());
    expect_vehicles(header, line, env.state(), where);
    expect_observation(line, *r.observation, columns, where);
    expect_close(r.reward, line["reward"].get<double>(), where + " reward");
    expect_terms(config.scenario, r.rewards, line["info"]["rewards"], where);
    EXPECT_EQ(r.terminated, line["terminated"].get<bool>()) << where;
    EXPECT_EQ(r.truncated, line["truncated"].get<bool>()) << where;
    EXPECT_EQ(r.speed, line["info"]["speed"].get<double>()) << where;
    EXPECT_EQ(r.crashed, line["info"]["crashed"].get<bool>()) << where;
    const AvailableActions actions = env.available_actions();
    const std::vector<int> available(actions.begin(), actions.end());
    EXPECT_EQ(available, line["available_actions"].get<std::vector<int>>()) << where;
  }
}

}  // namespace sarad::sim::recording
