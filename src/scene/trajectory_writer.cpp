#include "scene/trajectory_writer.h"

#include <nlohmann/json.hpp>

#include "scene/scene_text.h"

namespace sarad::scene {

using nlohmann::json;

namespace {

json veh_rows(const sim::EnvState& state) {
  json rows = json::array();
  for (const sim::Vehicle& v : state.vehicles) {
    rows.push_back({v.x, v.y, v.vx(), v.vy(), v.heading, v.speed, v.lane, v.target_lane, v.target_speed,
                    v.crashed ? 1 : 0, v.is_ego ? json(nullptr) : json(v.timer)});
  }
  return rows;
}

json frame_rows(const sim::EnvState& state) {
  json rows = json::array();
  for (const sim::Vehicle& v : state.vehicles) {
    rows.push_back({v.x, v.y, v.heading, v.speed, v.steering, v.acceleration, v.lane, v.crashed ? 1 : 0});
  }
  return rows;
}

// The observation's rows; MultiAgentObservation: a list of them per agent.
json obs_rows(const sim::HighwayEnv& env) {
  const auto& obs = env.observation();
  const int columns = env.observation_columns();
  json agents = json::array();
  for (int agent = 0; agent < env.observation_agents(); ++agent) {
    json rows = json::array();
    for (int r = 0; r < env.observation_rows(); ++r) {
      json row = json::array();
      const size_t at = (static_cast<size_t>(agent) * env.observation_rows() + r) * columns;
      for (int c = 0; c < columns; ++c) row.push_back(obs[at + c]);
      rows.push_back(row);
    }
    agents.push_back(rows);
  }
  return env.config().multi_agent_observation ? agents : agents[0];
}

// The available action ids; MultiAgentAction: a list of them per agent.
json available_json(const sim::HighwayEnv& env) {
  auto ids = [](const sim::AvailableActions& a) { return json(std::vector<int>(a.begin(), a.end())); };
  if (!env.config().multi_agent_action) return ids(env.available_actions());
  json agents = json::array();
  for (int agent = 0; agent < env.action_agents(); ++agent) agents.push_back(ids(env.available_actions(agent)));
  return agents;
}

json continuous_json(const sim::ContinuousValues& action) {
  return json(std::vector<double>(action.values.begin(), action.values.begin() + action.size));
}

}  // namespace

struct TrajectoryWriter::Frames {
  json rows = json::array();
};

TrajectoryWriter::TrajectoryWriter(const sim::HighwayEnv& env, TrajectoryOptions options)
    : env_(env), options_(std::move(options)), frames_(std::make_unique<Frames>()) {
  const sim::EnvState& state = env.state();
  json names = json::array();
  if (env.config().action.type == sim::ActionType::kDiscreteMeta) {
    const sim::ActionSet& ids = env.action_set();  // the env's action ids, in order
    for (int a = 0; a < ids.count; ++a) names.push_back(sim::action_name(ids.meta[a]));
  }
  json actions = options_.actions;
  if (!options_.agent_actions.empty()) actions = options_.agent_actions;
  if (!options_.continuous_actions.empty()) {
    actions = json::array();
    for (const sim::ContinuousValues& v : options_.continuous_actions) actions.push_back(continuous_json(v));
  }
  json deltas = json::array();
  int objects = 0;  // road objects: the last rows of every vehicle list
  for (const sim::Vehicle& v : state.vehicles) {
    deltas.push_back(v.is_ego ? json(nullptr) : json(v.delta));
    objects += v.is_obstacle;
  }
  json header = {{"kind", "header"},
                 {"env", options_.env_name},
                 {"seed", options_.seed ? json(*options_.seed) : json(nullptr)},
                 {"init", options_.init.empty() ? json(nullptr) : json(options_.init)},
                 {"actions", actions},
                 {"action_names", names},
                 {"veh_fields", {"x", "y", "vx", "vy", "heading", "speed", "lane", "target_lane", "target_speed",
                                 "crashed", "timer"}},
                 {"config", json::parse(sim::config_to_json(env.config()))},
                 {"simulator", "sarad"},
                 {"delta", deltas},
                 {"objects", objects}};
  if (options_.scene_text) header["scene_text_version"] = kSceneTextVersion;
  if (options_.frames) header["frame_fields"] = {"x", "y", "heading", "speed", "steering", "acceleration", "lane", "crashed"};
  text_ = header.dump() + "\n";
  json reset = {{"kind", "reset"}, {"t", 0}, {"speed_index", state.ego().speed_index},
                {"veh", veh_rows(state)}, {"obs", obs_rows(env)}};
  if (options_.scene_text) reset["scene_text"] = scene_text(env.config(), state, env.available_actions());
  text_ += reset.dump() + "\n";
}

TrajectoryWriter::~TrajectoryWriter() = default;

void TrajectoryWriter::add_frame(const sim::EnvState& state) { frames_->rows.push_back(frame_rows(state)); }

void TrajectoryWriter::add_step(int t, int action, const sim::StepResult& r) { write_step(t, action, r); }

void TrajectoryWriter::add_step(int t, const sim::ContinuousValues& action, const sim::StepResult& r) {
  write_step(t, continuous_json(action), r);
}

void TrajectoryWriter::add_step(int t, const std::vector<int>& agent_actions, const sim::StepResult& r) {
  write_step(t, agent_actions, r);
}

void TrajectoryWriter::write_step(int t, const json& action, const sim::StepResult& r) {
  const sim::EnvState& state = env_.state();
  json rewards = json::object();
  for (const sim::RewardTermName& term : env_.reward_term_names()) {
    rewards[term.name] = r.rewards.*term.term;
  }
  json line = {{"kind", "step"},
               {"t", t},
               {"action", action},
               {"reward", r.reward},
               {"terminated", r.terminated},
               {"truncated", r.truncated},
               {"rewards", rewards},
               {"speed_index", state.ego().speed_index},
               {"available", available_json(env_)}};
  if (!r.agents_rewards.empty()) {  // intersection's info; the MultiAgentWrapper's reward and terminated
    line["agents_rewards"] = r.agents_rewards;
    line["agents_terminated"] = r.agents_terminated;
    if (env_.config().agents_wrapper) {
      line["reward"] = r.agents_rewards;
      line["terminated"] = r.agents_terminated;
    }
  }
  if (options_.frames) line["frames"] = std::move(frames_->rows);
  frames_->rows = json::array();
  line["veh"] = veh_rows(state);
  line["obs"] = obs_rows(env_);
  if (options_.scene_text) line["scene_text"] = scene_text(env_.config(), state, env_.available_actions());
  text_ += line.dump() + "\n";
}

}  // namespace sarad::scene
