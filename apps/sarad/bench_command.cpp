// sarad bench: throughput measurements printed as one JSON line each.
//
// bench sim: uniform random actions, reset on done (reset time included).
// (bench train lives with the training commands.)
// One env stepped directly, or --envs K stepped through a VecEnv on
// --threads T threads; "steps" counts env steps over all envs.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>

#include "apps/sarad/commands.h"
#include "base/error.h"
#include "sim/highway_env.h"
#include "sim/vec_env.h"

namespace sarad::cli {
namespace {

// The highway presets' benchmark road: the recordings' base config (4 lanes, 10 other vehicles).
constexpr const char* kHighwayBenchConfig =
    R"({"lanes_count": 4, "vehicles_count": 10, "duration": 40, "observation": {"type": "Kinematics", "vehicles_count": 10, "features": ["x", "y", "vx", "vy"]}})";

struct BenchSimOptions {
  std::string env = "highway-v0";
  std::string config;  // empty: kHighwayBenchConfig on highway presets, the preset itself otherwise
  int64_t steps = 200000;
  int envs = 1;
  int threads = 1;
  uint64_t seed = 0;
};

// Uniform actions: ids of a discrete type (MultiAgentAction: one per agent), ContinuousAction's values in [-1, 1].
double bench_single(const sim::EnvConfig& config, const BenchSimOptions& o) {
  sim::HighwayEnv env(config);
  std::mt19937_64 rng(o.seed);
  const int count = sim::discrete_action_count(config.action);
  std::uniform_int_distribution<int> action(0, std::max(count, 1) - 1);
  std::uniform_real_distribution<double> value(-1.0, 1.0);
  sim::ContinuousValues values;
  values.size = sim::continuous_size(config.action);
  std::vector<int> agent_actions(env.action_agents());
  const auto start = std::chrono::steady_clock::now();
  env.reset(o.seed);
  for (int64_t t = 0; t < o.steps; ++t) {
    const sim::StepResult* r = nullptr;
    if (config.multi_agent_action) {
      for (int& a : agent_actions) a = action(rng);
      r = &env.step(agent_actions);
    } else if (count) {
      r = &env.step(action(rng));
    } else {
      for (int k = 0; k < values.size; ++k) values.values[k] = value(rng);
      r = &env.step(values);
    }
    if (r->terminated || r->truncated) env.reset();
  }
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

double bench_vector(const sim::EnvConfig& config, const BenchSimOptions& o) {
  sim::VecEnv envs(config, o.envs, o.seed, o.threads);
  std::mt19937_64 rng(o.seed);
  std::uniform_int_distribution<int> action(0, sim::discrete_action_count(config.action) - 1);
  std::vector<int> actions(static_cast<size_t>(o.envs) * envs.action_agents());  // MultiAgentAction: ids per agent
  const int64_t batches = (o.steps + o.envs - 1) / o.envs;
  const auto start = std::chrono::steady_clock::now();
  envs.reset();
  for (int64_t t = 0; t < batches; ++t) {
    for (int& a : actions) a = action(rng);
    envs.step(actions);
  }
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void run_bench_sim(const BenchSimOptions& o) {
  if (o.steps < 1) throw InputError("--steps: must be >= 1");
  if (o.envs < 1) throw InputError("--envs: must be >= 1");
  if (o.threads < 1) throw InputError("--threads: must be >= 1");
  const bool highway = sim::make_preset(o.env).scenario == sim::Scenario::kHighway;
  const sim::EnvConfig config = make_env_config(o.env, o.config.empty() && highway ? kHighwayBenchConfig : o.config);
  const bool vector = o.envs > 1 || o.threads > 1;
  if (vector && config.action.type != sim::ActionType::kDiscreteMeta)
    throw InputError(std::string("--envs/--threads: a ") + sim::action_type_name(config.action.type) +
                     " env is benchmarked one env at a time (the vector bench draws action ids)");
  const double seconds = vector ? bench_vector(config, o) : bench_single(config, o);
  const int64_t steps = vector ? (o.steps + o.envs - 1) / o.envs * o.envs : o.steps;
  nlohmann::json line = {{"bench", "sim"},          {"env", o.env},
                         {"envs", o.envs},          {"threads", o.threads},
                         {"steps", steps},          {"seconds", seconds},
                         {"steps_per_s", static_cast<double>(steps) / seconds}};
  if (highway) line["vehicles_count"] = config.vehicles_count;  // the other roads' scenes are fixed
  std::printf("%s\n", line.dump().c_str());
}

}  // namespace

void register_bench_command(CLI::App& app) {
  CLI::App* bench = app.add_subcommand("bench", "Measure throughput");
  bench->require_subcommand(1);
  auto sim_options = std::make_shared<BenchSimOptions>();
  CLI::App* sim = bench->add_subcommand("sim", "Simulator policy steps per second under random actions");
  sim->add_option("--env", sim_options->env, preset_help())->capture_default_str();
  sim->add_option("--config", sim_options->config,
                  std::string("highway-env config overrides (JSON text or file); default on highway presets: ") +
                      kHighwayBenchConfig);
  sim->add_option("--steps", sim_options->steps, "Policy steps in all")->capture_default_str();
  sim->add_option("--envs", sim_options->envs, "Envs in a VecEnv")->capture_default_str();
  sim->add_option("--threads", sim_options->threads, "VecEnv threads")->capture_default_str();
  sim->add_option("--seed", sim_options->seed, "Seed of the envs and the actions")->capture_default_str();
  sim->callback([sim_options] { run_bench_sim(*sim_options); });
}

}  // namespace sarad::cli
