// sarad llm ping: one tiny request to check an LLM config end to end.
// sarad llm decide: the LLM expert on fixed scenes, its decisions counted.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "apps/sarad/commands.h"
#include "base/error.h"
#include "base/quantile.h"
#include "expert/llm_expert.h"
#include "sim/highway_env.h"
#include "llm/client.h"
#include "llm/logprobs.h"
#include "train/config.h"

namespace sarad::cli {
namespace {

void run_ping(const std::string& config_path) {
  if (config_path.empty()) throw InputError("--config: required (e.g. configs/llm/ollama.toml)");
  llm::Settings settings = train::load_llm_settings(config_path);
  settings.cache_mode = llm::CacheMode::kOff;  // a ping always asks the server
  settings.max_retries = 0;
  llm::Client client(settings);
  llm::Completion answer;
  try {
    answer = client.chat({{{"user", "Reply with the single word yes."}}, 4, 0});
  } catch (const llm::Failure& f) {
    const std::string what = std::string("ping failed (") + llm::failure_kind_name(f.kind()) + "): " + f.what();
    // a key, model or request the server refuses is the config's fault; an
    // unreachable, failing or throttling server is the machine's
    if (llm::is_retryable(f.kind())) throw EnvironmentError(what);
    throw InputError(what);
  }
  std::printf("server   %s\nmodel    %s\nlatency  %.0f ms\nanswer   %s\n", settings.base_url.c_str(),
              answer.model.c_str(), answer.latency_s * 1000, answer.text.c_str());
  std::string logprobs = "no (the server sent none)";
  try {
    // asked as the collision predictor asks: its model, its endpoint
    const llm::Completion probe = llm::ask_yes_no(client, "", "Is the sky blue? Answer yes or no.", settings.predictor_model, 5);
    if (!probe.logprobs.empty() && !probe.logprobs.front().top.empty()) {
      const auto p = llm::yes_probability(probe);
      logprobs = p ? "yes (P(yes) = " + std::to_string(p->p_yes) + ")" : "yes (no yes/no token among them)";
    }
  } catch (const llm::Failure& f) {
    logprobs = std::string("no (") + f.what() + ")";
  }
  std::printf("logprobs %s\n", logprobs.c_str());
}

struct DecideOptions {
  std::string config;
  int scenes = 50;
  int batch = 1;  // scenes decided together, as n_envs envs in the training lockstep
  uint64_t seed = 3000000;
  std::string env = "sarad";
};

// Scene i: reset(seed + i), then i % 4 IDLE steps (scenes in motion, not
// only first frames); `batch` scenes at a time through decide_batch, the
// training lockstep. Always asks the server (no cache). Prints the
// decisions by source, parse mode and fallback reason, the latency per
// decision (mean, p50, p95 [s]), the prompt tokens per request and the
// decisions per second, as JSON.
void run_decide(const DecideOptions& o) {
  if (o.scenes < 1) throw InputError("--scenes: must be >= 1");
  if (o.batch < 1) throw InputError("--batch: must be >= 1");
  llm::Settings settings = train::load_llm_settings(o.config);
  settings.cache_mode = llm::CacheMode::kOff;
  llm::Client client(settings);
  expert::LlmExpert expert(client, expert::RuleExpertOptions{});
  std::vector<std::unique_ptr<sim::HighwayEnv>> envs;
  for (int b = 0; b < std::min(o.batch, o.scenes); ++b) envs.push_back(std::make_unique<sim::HighwayEnv>(sim::make_preset(o.env)));
  expert::DecisionTally tally;
  std::vector<double> latency_s;
  int unavailable = 0;
  const auto start = std::chrono::steady_clock::now();
  for (int first = 0; first < o.scenes; first += o.batch) {
    std::vector<expert::DecisionContext> contexts;
    for (int i = first; i < std::min(first + o.batch, o.scenes); ++i) {
      sim::HighwayEnv& env = *envs[static_cast<size_t>(i - first)];
      env.reset(o.seed + static_cast<uint64_t>(i));
      for (int k = 0; k < i % 4; ++k) {
        if (env.step(sim::kIdle).terminated) break;  // rare: the scene as the crash left it
      }
      contexts.push_back(expert::context_of(env, 0));
    }
    const std::vector<expert::Decision> decisions = expert.decide_batch(contexts);
    for (size_t k = 0; k < decisions.size(); ++k) {
      unavailable += !envs[k]->available_actions().contains(decisions[k].action);
      latency_s.push_back(decisions[k].latency_s);
      tally.add(decisions[k]);
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const llm::StatsSnapshot stats = client.stats();
  nlohmann::json j = nlohmann::json::parse(tally.to_json());
  j["scenes"] = o.scenes;
  j["batch"] = o.batch;
  j["model"] = settings.model;
  j["response_format"] = settings.response_format;
  j["unavailable_actions"] = unavailable;
  double total = 0;
  for (double l : latency_s) total += l;
  j["latency_s"] = {{"mean", total / o.scenes}, {"p50", quantile(latency_s, 0.5)}, {"p95", quantile(latency_s, 0.95)}};
  j["prompt_tokens_per_request"] = stats.requests ? static_cast<double>(stats.prompt_tokens) / static_cast<double>(stats.requests) : 0.0;
  j["decisions_per_s"] = o.scenes / seconds;
  std::printf("%s\n", j.dump(2).c_str());
}

}  // namespace

void register_llm_command(CLI::App& app) {
  CLI::App* llm = app.add_subcommand("llm", "Work with the LLM server of an [llm] config");
  llm->require_subcommand(1);
  auto config = std::make_shared<std::string>();
  CLI::App* ping = llm->add_subcommand("ping", "Send one tiny request; print the model, the latency and whether logprobs work");
  ping->add_option("--config", *config, "LLM config (configs/llm/*.toml)")->required();
  ping->callback([config] { run_ping(*config); });
  auto decide = std::make_shared<DecideOptions>();
  CLI::App* cmd = llm->add_subcommand("decide", "The LLM expert decides fixed scenes (no cache); prints its decisions by source, parse mode and fallback reason, latency and rate");
  cmd->add_option("--config", decide->config, "LLM config (configs/llm/*.toml)")->required();
  cmd->add_option("--scenes", decide->scenes, "Scenes: reset(seed + i), then i % 4 IDLE steps")->capture_default_str();
  cmd->add_option("--batch", decide->batch, "Scenes decided together (the training lockstep of n_envs envs)")->capture_default_str();
  cmd->add_option("--seed", decide->seed, "Seed of the first scene")->capture_default_str();
  cmd->add_option("--env", decide->env, "Env preset")->capture_default_str();
  cmd->callback([decide] { run_decide(*decide); });
}

}  // namespace sarad::cli
