// sarad sim: run the simulator, as a reference trajectory or as episodes.
//
// With --actions: JSON lines in the reference format of
// tests/data/highway-env/README.md (header, reset, one line per policy step),
// stopping at termination, truncation or the end of the actions.
// Without: --episodes under --policy, then a summary with the speed.
// With --render FILE: the trajectory (or the first episode) as a picture,
// an animation or the replay viewer.
#include <cctype>
#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <random>
#include <nlohmann/json.hpp>
#include <sstream>

#include "apps/sarad/commands.h"
#include "base/error.h"
#include "base/files.h"
#include "policy/basic.h"
#include "render/recording.h"
#include "render/render.h"
#include "scene/scene_text.h"
#include "scene/trajectory_writer.h"
#include "sim/highway_env.h"

namespace sarad::cli {
namespace {

using nlohmann::json;

struct SimOptions {
  std::string env = "highway-v0";
  std::string config;
  uint64_t seed = 0;
  std::string init;
  std::string actions;
  bool frames = false;
  bool scene_text = false;
  std::string out;
  std::string dump_scene;
  std::string policy = "random";
  int episodes = 20;
  std::string render;
  render::RenderOptions render_options;
};

// --actions of a discrete action type: the env's DiscreteMetaAction ids of
// a comma-separated list of names or ids, or DiscreteAction's ids.
std::vector<int> parse_actions(const std::string& list, const sim::HighwayEnv& env) {
  const sim::ActionConfig& config = env.config().action;
  const sim::ActionSet& set = env.action_set();
  const int count = sim::discrete_action_count(config);
  std::string names;
  for (int a = 0; a < set.count; ++a) names += std::string(a ? ", " : "") + sim::action_name(set.meta[a]);
  std::vector<int> actions;
  std::stringstream in(list);
  std::string token;
  while (std::getline(in, token, ',')) {
    if (token.empty()) throw InputError("--actions: empty action in '" + list + "'");
    if (config.type == sim::ActionType::kDiscreteMeta) {
      const int meta = sim::parse_action(token);  // a name, or 0..4
      const int id = std::isdigit(static_cast<unsigned char>(token[0])) ? meta : set.id_of(meta);
      if (id < 0 || id >= set.count)
        throw InputError("--actions: '" + token + "' is not an action of this env (" + names + ", or 0.." +
                         std::to_string(set.count - 1) + ")");
      actions.push_back(id);
      continue;
    }
    size_t used = 0;
    int id = -1;
    try {
      id = std::stoi(token, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != token.size() || id < 0 || id >= count)
      throw InputError("--actions: '" + token + "' is not a DiscreteAction id 0.." + std::to_string(count - 1));
    actions.push_back(id);
  }
  return actions;
}

// A ContinuousAction env's --actions: steps separated by ',', each step's
// values by ':' ("0.5:-0.1,1:0"), every one in the env's action space.
std::vector<sim::ContinuousValues> parse_continuous_actions(const std::string& list, const sim::ActionConfig& config) {
  std::vector<sim::ContinuousValues> actions;
  std::stringstream in(list);
  std::string step;
  while (std::getline(in, step, ',')) {
    const std::string where = "--actions: step " + std::to_string(actions.size() + 1) + " '" + step + "'";
    sim::ContinuousValues action;
    std::stringstream values(step);
    std::string token;
    while (std::getline(values, token, ':')) {
      size_t used = 0;
      double v = 0;
      try {
        v = std::stod(token, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != token.size()) throw InputError(where + ": '" + token + "' is not a number");
      if (action.size == static_cast<int>(action.values.size()))
        throw InputError(where + ": a ContinuousAction has at most 2 values");
      action.values[action.size++] = v;
    }
    if (const std::string problem = sim::continuous_action_problem(config, action); !problem.empty())
      throw InputError(where + ": " + problem);
    actions.push_back(action);
  }
  if (actions.empty()) throw InputError("--actions: no action in '" + list + "'");
  return actions;
}

// A MultiAgentAction env's --actions: steps separated by ',', each step's
// agents by '/' ("FASTER/IDLE,SLOWER/FASTER"), one action of parse_actions per agent.
std::vector<std::vector<int>> parse_agent_actions(const std::string& list, const sim::HighwayEnv& env) {
  std::vector<std::vector<int>> steps;
  std::stringstream in(list);
  std::string step;
  const int agents = env.action_agents();
  while (std::getline(in, step, ',')) {
    const std::string where = "--actions: step " + std::to_string(steps.size() + 1) + " '" + step + "'";
    std::vector<int> actions;
    std::stringstream parts(step);
    std::string token;
    while (std::getline(parts, token, '/')) {
      if (token.empty()) throw InputError(where + ": an empty agent action");
      actions.push_back(parse_actions(token, env).at(0));
    }
    if (static_cast<int>(actions.size()) != agents)
      throw InputError(where + ": " + std::to_string(agents) + " agents take one action each, joined by '/' (e.g. " +
                       "IDLE/FASTER), got " + std::to_string(actions.size()));
    steps.push_back(std::move(actions));
  }
  if (steps.empty()) throw InputError("--actions: no action in '" + list + "'");
  return steps;
}

void reset_env(sim::HighwayEnv* env, const SimOptions& o) {
  if (o.init.empty()) {
    env->reset(o.seed);
  } else {
    env->reset(sim::load_scene(o.init));
  }
  if (!o.dump_scene.empty()) write_file_atomic(o.dump_scene, sim::scene_to_json(env->state()) + "\n");
}

void emit(const std::string& out_path, const std::string& text) {
  if (out_path.empty()) {
    std::fwrite(text.data(), 1, text.size(), stdout);
  } else {
    write_file_atomic(out_path, text);
  }
}

void run_trajectory(const SimOptions& o) {
  scene::TrajectoryOptions t;
  t.env_name = o.env;
  if (o.init.empty()) t.seed = o.seed;
  t.init = o.init;
  t.frames = o.frames;
  t.scene_text = o.scene_text;
  sim::HighwayEnv env(make_env_config(o.env, o.config));
  const bool continuous = env.config().action.type == sim::ActionType::kContinuous;
  if (env.config().multi_agent_action) {
    if (!o.render.empty()) throw InputError("--render: a MultiAgentAction trajectory cannot be rendered yet");
    if (o.scene_text) throw InputError("--scene-text: the scene text describes one ego, not a MultiAgentAction env's");
    t.agent_actions = parse_agent_actions(o.actions, env);
  } else if (continuous) {
    t.continuous_actions = parse_continuous_actions(o.actions, env.config().action);
  } else {
    t.actions = parse_actions(o.actions, env);
  }
  reset_env(&env, o);
  scene::TrajectoryWriter writer(env, t);
  std::optional<render::EpisodeRecorder> recorder;
  if (!o.render.empty()) recorder.emplace(&env, "sarad sim --seed " + std::to_string(o.seed) + " --actions");
  if (o.frames) {  // the recorder's own observer steps aside for one feeding both
    env.set_frame_observer([&](const sim::EnvState& s) {
      writer.add_frame(s);
      if (recorder) recorder->add_frame(s);
    });
  }
  for (size_t k = 0; continuous && k < t.continuous_actions.size(); ++k) {
    const sim::StepResult& r = env.step(t.continuous_actions[k]);
    if (recorder) {
      render::StepNote note;
      note.action_label = render::action_label(t.continuous_actions[k]);
      note.source = "scripted";
      recorder->end_step(std::move(note));
    }
    writer.add_step(static_cast<int>(k) + 1, t.continuous_actions[k], r);
    if (r.terminated || r.truncated) break;
  }
  for (size_t k = 0; k < t.agent_actions.size(); ++k) {
    const sim::StepResult& r = env.step(t.agent_actions[k]);
    writer.add_step(static_cast<int>(k) + 1, t.agent_actions[k], r);
    if (r.terminated || r.truncated) break;
  }
  for (size_t k = 0; k < t.actions.size(); ++k) {
    render::StepNote note;
    note.action = t.actions[k];
    if (env.config().action.type == sim::ActionType::kDiscrete) note.action_label = render::action_label(t.actions[k]);
    note.source = "scripted";
    if (o.scene_text) note.scene_text = scene::scene_text(env.config(), env.state(), env.available_actions());
    const sim::StepResult& r = env.step(t.actions[k]);
    if (recorder) recorder->end_step(std::move(note));
    writer.add_step(static_cast<int>(k) + 1, t.actions[k], r);
    if (r.terminated || r.truncated) break;
  }
  emit(o.out, writer.text());
  if (recorder) render::write_recording(recorder->recording(), o.render, o.render_options);
}

// Episodes under a simple policy: statistics and speed.
void run_episodes(const SimOptions& o) {
  const std::unique_ptr<policy::Policy> policy = policy::make_basic_policy(o.policy, o.seed);
  if (o.episodes < 1) throw InputError("--episodes: must be >= 1");
  sim::HighwayEnv env(make_env_config(o.env, o.config));
  // DiscreteMetaAction: the policy; the other types: random draws (uniform
  // ids or values in [-1, 1]), or idle (ContinuousAction's zeros)
  const sim::ActionConfig& action = env.config().action;
  const bool meta = action.type == sim::ActionType::kDiscreteMeta && !env.config().multi_agent_action;
  if (env.config().multi_agent_action && o.policy != "random")
    throw InputError("--policy " + o.policy + ": a MultiAgentAction env runs under random (uniform ids per agent)");
  if (!meta && o.policy != "random" && (o.policy != "idle" || action.type != sim::ActionType::kContinuous))
    throw InputError("--policy " + o.policy + ": a " + sim::action_type_name(action.type) + " env runs under " +
                     (action.type == sim::ActionType::kContinuous ? "random or idle" : "random"));
  if (env.config().multi_agent_action && !o.render.empty())
    throw InputError("--render: a MultiAgentAction episode cannot be rendered yet");
  std::mt19937_64 action_rng(o.seed);
  std::vector<int> agent_actions(env.action_agents());
  // Steps the env with the next drawn action and describes it in *note (when recording: not null).
  auto other_action = [&](render::StepNote* note) -> const sim::StepResult& {
    if (note) note->source = o.policy;
    if (env.config().multi_agent_action) {
      std::uniform_int_distribution<int> id(0, sim::discrete_action_count(action) - 1);
      for (int& a : agent_actions) a = id(action_rng);
      return env.step(agent_actions);
    }
    if (action.type == sim::ActionType::kDiscrete) {
      std::uniform_int_distribution<int> draw(0, sim::discrete_action_count(action) - 1);
      const int id = draw(action_rng);
      if (note) note->action_label = render::action_label(id);
      return env.step(id);
    }
    sim::ContinuousValues values;
    values.size = sim::continuous_size(action);
    std::uniform_real_distribution<double> uniform(-1.0, 1.0);
    for (int k = 0; k < values.size; ++k) values.values[k] = o.policy == "idle" ? 0.0 : uniform(action_rng);
    if (note) note->action_label = render::action_label(values);
    return env.step(values);
  };
  int64_t steps = 0, crashes = 0;
  double total_reward = 0, speed_sum = 0;
  const auto start = std::chrono::steady_clock::now();
  for (int e = 0; e < o.episodes; ++e) {
    if (e == 0) {
      reset_env(&env, o);
    } else if (o.init.empty()) {
      env.reset();
    } else {
      env.reset(sim::load_scene(o.init));
    }
    std::optional<render::EpisodeRecorder> recorder;  // the first episode, with --render
    if (e == 0 && !o.render.empty()) recorder.emplace(&env, "sarad sim --seed " + std::to_string(o.seed) + " --policy " + o.policy);
    while (true) {
      render::StepNote note;
      const sim::StepResult* step = nullptr;
      if (meta) {
        note = render::StepNote(policy->decide(env));
        step = &env.step(note.action);
      } else {
        step = &other_action(recorder ? &note : nullptr);
      }
      if (recorder) recorder->end_step(std::move(note));
      const sim::StepResult& r = *step;
      ++steps;
      total_reward += r.reward;
      speed_sum += r.speed;
      if (r.terminated || r.truncated) {
        crashes += r.crashed;
        break;
      }
    }
    if (recorder) render::write_recording(recorder->recording(), o.render, o.render_options);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  json summary = {{"env", o.env},
                  {"policy", o.policy},
                  {"seed", o.seed},
                  {"episodes", o.episodes},
                  {"mean_steps", static_cast<double>(steps) / o.episodes},
                  {"mean_total_reward", total_reward / o.episodes},
                  {"mean_reward_per_step", total_reward / static_cast<double>(steps)},
                  {"collision_rate", static_cast<double>(crashes) / o.episodes},
                  {"mean_speed", speed_sum / static_cast<double>(steps)},
                  {"steps", steps},
                  {"seconds", seconds},
                  {"steps_per_s", static_cast<double>(steps) / seconds}};
  emit(o.out, summary.dump() + "\n");
}

}  // namespace

void add_render_options(CLI::App* cmd, render::RenderOptions* options) {
  cmd->add_option("--width", options->width, "Rendered view width [px] (default: the env's screen_width)");
  cmd->add_option("--height", options->height, "Rendered view height [px] (default: the env's screen_height)");
  cmd->add_option("--scaling", options->scaling, "Rendered pixels per metre (default: the env's scaling)");
  cmd->add_option("--frame", options->frame, ".png: the simulation frame to draw (negative: from the end)")
      ->capture_default_str();
}

void register_sim_command(CLI::App& app) {
  auto options = std::make_shared<SimOptions>();
  CLI::App* cmd = app.add_subcommand("sim", "Run the highway simulator: a reference trajectory or episodes");
  cmd->add_option("--env", options->env, preset_help())->capture_default_str();
  cmd->add_option("--config", options->config, "highway-env config overrides: JSON text or a JSON file");
  cmd->add_option("--seed", options->seed, "reset(seed=...) of the first episode")->capture_default_str();
  cmd->add_option("--init", options->init, "Start from this scene file instead of a seeded scene");
  cmd->add_option("--actions", options->actions,
                  "Comma-separated actions (names or ids 0..4; DiscreteAction: ids; ContinuousAction: "
                  "each step's values joined by ':', e.g. 0.5:-0.1,1:0; MultiAgentAction: each step's agents' "
                  "actions joined by '/', e.g. FASTER/IDLE,IDLE/SLOWER): write a reference trajectory");
  cmd->add_flag("--frames", options->frames, "With --actions: record every simulation sub-step");
  cmd->add_flag("--scene-text", options->scene_text, "With --actions: add the LLM expert's scene text to each line");
  cmd->add_option("--out", options->out, "Write the output to this file instead of stdout");
  cmd->add_option("--dump-scene", options->dump_scene, "Write the initial scene to this scene file");
  cmd->add_option("--policy", options->policy, "Without --actions: random or idle")->capture_default_str();
  cmd->add_option("--episodes", options->episodes, "Without --actions: episodes to run")->capture_default_str();
  cmd->add_option("--render", options->render,
                  "Also render the trajectory (or the first episode): .png, .gif, .mp4 or .html");
  add_render_options(cmd, &options->render_options);
  cmd->callback([options] {
    if (!options->render.empty()) {
      render::check_render_path(options->render);
      render::validate(options->render_options);
    }
    if (options->actions.empty()) {
      run_episodes(*options);
    } else {
      run_trajectory(*options);
    }
  });
}

}  // namespace sarad::cli
