// Checking the simulator against highway-env 1.12.1's scenario recordings
// (tests/data/highway-env/scn_<id>_seed<N>.jsonl; format in that folder's
// README.md): the helpers every scenario's replay test shares.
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
inline std::vector<json> read_recording(const std::string& name) {
  std::vector<json> lines;
  for (const std::string& line : testing::read_lines(testing::data_path("highway-env/" + name))) {
    json j = json::parse(line);
    if (j["kind"] != "end") lines.push_back(std::move(j));
  }
  return lines;
}

inline LaneId lane_of(const RoadNetwork& network, const json& index) {
  return network.lane_id(index[0].get<std::string>(), index[1].get<std::string>(), index[2].get<int>());
}

// A recorded route ([[from, to, id or null], ...] or null: none) as a Route
// (an id of null: LaneIndex::kAnyLane).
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

inline bool has_field(const json& header, const char* name) {
  const json& fields = header["veh_fields"];
  return std::find(fields.begin(), fields.end(), name) != fields.end();
}

// The vehicles (then the road objects) of a reset or step line.
inline void expect_vehicles(const json& header, const json& line, const EnvState& state, const std::string& where) {
  const RoadNetwork& road = *state.road;
  const json& rows = line["veh"];
  const json& objects = line["obj"];
  ASSERT_EQ(state.vehicles.size(), rows.size() + objects.size()) << where;
  for (size_t k = 0; k < rows.size(); ++k) {
    const std::string at = where + " vehicle " + std::to_string(k);
    const Vehicle& v = state.vehicles[k];
    const json& row = rows[k];
    // first, but in intersection; a plain Vehicle under ContinuousAction and DiscreteAction, a
    // BicycleVehicle with their `dynamical` (intersection-v1)
    const json& kind = field(header, row, "kind");
    const bool plain = kind == "Vehicle" || kind == "BicycleVehicle";
    const bool ego = kind == "MDPVehicle" || plain;
    EXPECT_EQ(v.is_ego, ego) << at;
    EXPECT_FALSE(v.is_obstacle) << at;
    for (const auto& [name, value] : {std::pair{"x", v.x}, std::pair{"y", v.y}, std::pair{"vx", v.vx()},
                                      std::pair{"vy", v.vy()}, std::pair{"heading", v.heading},
                                      std::pair{"speed", v.speed}}) {
      expect_close(value, field(header, row, name).get<double>(), at + " " + name);
    }
    EXPECT_EQ(v.lane, lane_of(road, field(header, row, "lane"))) << at;
    EXPECT_EQ(v.crashed, field(header, row, "crashed").get<bool>()) << at;
    // a plain Vehicle (the ego of ContinuousAction, DiscreteAction) has no target lane, speed or speed index
    EXPECT_EQ(v.controlled, !plain) << at;
    if (plain) {
      EXPECT_TRUE(field(header, row, "target_lane").is_null() && field(header, row, "target_speed").is_null()) << at;
      EXPECT_TRUE(v.route.empty()) << at;
      EXPECT_EQ(v.target_speed, 0) << at << " (IDM's getattr(v, 'target_speed', 0))";
      continue;
    }
    expect_close(v.target_speed, field(header, row, "target_speed").get<double>(), at + " target_speed");
    EXPECT_EQ(v.target_lane, lane_of(road, field(header, row, "target_lane"))) << at;
    EXPECT_EQ(v.route, route_of(road, field(header, row, "route"))) << at;
    if (ego) {
      EXPECT_EQ(v.speed_index, field(header, row, "speed_index").get<int>()) << at;
    } else {
      EXPECT_EQ(v.is_yielding, field(header, row, "is_yielding").get<bool>()) << at;
      expect_close(v.timer, field(header, row, "timer").get<double>(), at + " timer");
      expect_close(v.delta, field(header, row, "delta").get<double>(), at + " delta");
      EXPECT_EQ(v.enable_lane_change, field(header, row, "enable_lane_change").get<bool>()) << at;
      // the class (kind: its name) and a LinearVehicle's parameters, where the recording has them
      const std::string path = driver_class_path(v.driver);
      EXPECT_EQ(path.substr(path.rfind('.') + 1), field(header, row, "kind").get<std::string>()) << at;
      if (has_field(header, "linear_parameters")) {
        const json& recorded = field(header, row, "linear_parameters");
        ASSERT_EQ(v.linear != nullptr, !recorded.is_null()) << at;
        if (v.linear) {
          const double* p[5] = {&v.linear->acceleration[0], &v.linear->acceleration[1], &v.linear->acceleration[2],
                                &v.linear->steering[0], &v.linear->steering[1]};
          for (int i = 0; i < 5; ++i) EXPECT_EQ(*p[i], recorded[i].get<double>()) << at << " linear parameter " << i;
        }
      }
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

// The recorded observation (nested lists of any depth, row-major) exactly.
inline void expect_observation(const json& line, const Observation& obs, const std::string& where) {
  std::vector<float> want;
  auto flatten = [&](const json& j, auto&& self) -> void {
    if (j.is_array()) {
      for (const json& e : j) self(e, self);
    } else {
      want.push_back(j.get<float>());
    }
  };
  flatten(line["obs"], flatten);
  ASSERT_EQ(obs.size(), want.size()) << where;
  for (size_t k = 0; k < want.size(); ++k) EXPECT_EQ(obs[k], want[k]) << where << " obs[" << k << "]";
}

// A recorded action: a ContinuousAction's list of values.
inline ContinuousValues continuous_values(const json& action) {
  ContinuousValues values;
  for (const json& v : action) values.values.at(values.size++) = v.get<double>();
  return values;
}

// The recorded action stepped: an id, or a ContinuousAction's values; with
// MultiAgentAction, a list of ids, one per agent.
inline const StepResult& step_recorded(HighwayEnv* env, const json& action) {
  if (env->config().multi_agent_action) return env->step(action.get<std::vector<int>>());
  return action.is_array() ? env->step(continuous_values(action)) : env->step(action.get<int>());
}

// The recorded available actions (MultiAgentAction: the product of every
// agent's, as lists, the first agent's varying slowest).
inline json available_actions_json(const HighwayEnv& env) {
  if (!env.config().multi_agent_action) {
    const AvailableActions actions = env.available_actions();
    return std::vector<int>(actions.begin(), actions.end());
  }
  json product = json::array({json::array()});
  for (int agent = 0; agent < env.action_agents(); ++agent) {
    json next = json::array();
    for (const json& head : product) {
      for (int a : env.available_actions(agent)) {
        json row = head;
        row.push_back(a);
        next.push_back(row);
      }
    }
    product = next;
  }
  return product;
}

// info["rewards"]: every term of the scenario, and no other.
inline void expect_terms(const std::vector<RewardTermName>& names, const RewardTerms& terms, const json& want,
                         const std::string& where) {
  ASSERT_EQ(want.size(), names.size()) << where;
  for (const RewardTermName& t : names) {
    const json& value = want.at(t.name);  // some terms are Python bools
    expect_close(terms.*t.term, value.is_boolean() ? (value.get<bool>() ? 1.0 : 0.0) : value.get<double>(), where + " " + t.name);
  }
}

}  // namespace sarad::sim::recording
