#include "train/driving_policy.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <random>

#include <nlohmann/json.hpp>

#include "base/error.h"
#include "base/quantile.h"
#include "expert/llm_expert.h"
#include "expert/memory_guidance.h"
#include "expert/planner.h"
#include "expert/rule_expert.h"
#include "llm/client.h"
#include "rl/algorithm.h"
#include "scene/scene_text.h"
#include "train/trainer.h"

namespace sarad::train {

namespace fs = std::filesystem;

namespace {

// The rule expert consulting a memory's reflections, with what it holds on to.
struct GuidedRule {
  std::unique_ptr<scene::Embedder> embedder;
  std::unique_ptr<memory::Memory> memory;
  std::unique_ptr<expert::MemoryGuidance> guidance;
  std::unique_ptr<expert::Expert> expert;
};

std::shared_ptr<expert::Expert> rule_expert(const PolicyOptions& o, const MemoryConfig& m) {
  expert::RuleExpertOptions options;
  options.lookahead_steps = o.lookahead;
  if (o.memory.empty()) return std::make_shared<expert::RuleExpert>(options);
  if (!fs::exists(o.memory)) throw InputError("--memory " + o.memory + ": no such file");
  auto g = std::make_shared<GuidedRule>();
  g->embedder = scene::make_scene_embedder();
  const auto [embedder, dimension] = memory::Memory::embedder_of(o.memory);
  if (embedder != g->embedder->name())
    throw InputError("--memory " + o.memory + ": embedded with '" + embedder + "'; only '" + g->embedder->name() +
                     "' memories can be consulted offline");
  g->memory = std::make_unique<memory::Memory>(o.memory, embedder, dimension);
  g->guidance = std::make_unique<expert::MemoryGuidance>(*g->memory, *g->embedder, m.retrieval_options,
                                                         m.memory_override_distance);
  g->expert = std::make_unique<expert::MemoryGuidedRuleExpert>(options, *g->guidance);
  return std::shared_ptr<expert::Expert>(g, g->expert.get());
}

// The LLM expert driving alone, with what it holds on to and counts.
struct LlmDriver {
  LlmDriver(const llm::Settings& settings, const expert::RuleExpertOptions& fallback, expert::LlmExpertOptions options)
      : client(settings), expert(client, fallback, options) {}
  llm::Client client;
  expert::LlmExpert expert;
  expert::DecisionTally tally;
  std::vector<double> latency_s;  // per decision that asked the server

  std::string report() const {
    nlohmann::json j = nlohmann::json::parse(tally.to_json());
    j["latency_s"] = {{"p50", quantile(latency_s, 0.5)}, {"p95", quantile(latency_s, 0.95)}, {"decisions", latency_s.size()}};
    j["client"] = nlohmann::json::parse(client.stats().to_json());
    j["model"] = client.settings().model;
    j["response_format"] = client.settings().response_format;
    return j.dump();
  }
};

render::StepNote choice(int action, const char* source) {
  render::StepNote note;
  note.action = action;
  note.source = source;
  return note;
}

}  // namespace

DrivingPolicy make_driving_policy(const PolicyOptions& o) {
  DrivingPolicy p;
  p.name = o.policy;
  p.env = sim::make_preset(o.env);
  std::optional<TrainConfig> config;
  if (!o.run.empty()) {
    config = load_run_config(o.run);
    p.env = config->env;
  }
  const auto checkpoint = [&o] { return o.checkpoint.empty() ? latest_checkpoint(o.run) : o.checkpoint; };
  if (o.policy == "greedy") {
    if (!config) throw InputError("--policy greedy needs --run DIR (the trained agent)");
    rl::set_torch_threads(config->run.torch_threads);
    std::shared_ptr<rl::Algorithm> agent = load_checkpoint_learner(checkpoint(), *config);
    p.decide = [agent](const sim::HighwayEnv& env) {
      return choice(agent->greedy_action(env.observation().data()), "agent");
    };
  } else if (o.policy == "random") {
    auto rng = std::make_shared<std::mt19937_64>(o.seed);
    p.decide = [rng](const sim::HighwayEnv&) { return choice(static_cast<int>((*rng)() % sim::kNumActions), "random"); };
  } else if (o.policy == "rule") {
    std::shared_ptr<expert::Expert> rule = rule_expert(o, config ? config->memory : MemoryConfig{});
    p.decide = [rule](const sim::HighwayEnv& env) {
      const expert::Decision d = rule->decide(expert::context_of(env, 0));
      render::StepNote note = choice(d.action, action_source_name(d.source));
      note.note = d.rationale;
      return note;
    };
  } else if (o.policy == "llm") {
    if (o.llm.empty()) throw InputError("--policy llm needs --llm FILE (configs/llm/*.toml)");
    expert::RuleExpertOptions fallback;
    fallback.lookahead_steps = o.lookahead;
    expert::LlmExpertOptions options;
    options.reask = o.reask;
    auto driver = std::make_shared<LlmDriver>(load_llm_settings(o.llm), fallback, options);
    p.decide = [driver](const sim::HighwayEnv& env) {
      const expert::Decision d = driver->expert.decide(expert::context_of(env, 0));
      driver->tally.add(d);
      if (d.latency_s > 0) driver->latency_s.push_back(d.latency_s);
      render::StepNote note = choice(d.action, action_source_name(d.source));
      note.note = d.rationale;
      return note;
    };
    p.report = [driver] { return driver->report(); };
  } else if (o.policy == "planner") {
    struct Timed {
      explicit Timed(expert::PlannerOptions options) : planner(options) {}
      expert::Planner planner;
      int64_t decisions = 0;
      double seconds = 0;
    };
    auto timed = std::make_shared<Timed>(o.planner);
    p.decide = [timed](const sim::HighwayEnv& env) {
      const auto start = std::chrono::steady_clock::now();
      const expert::Decision d = timed->planner.decide(expert::context_of(env, 0));
      timed->seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      ++timed->decisions;
      render::StepNote note = choice(d.action, "planner");
      note.note = d.rationale;
      return note;
    };
    p.report = [timed, o] {
      const double n = static_cast<double>(std::max<int64_t>(timed->decisions, 1));
      return nlohmann::json{{"horizon", o.planner.horizon}, {"budget", o.planner.budget}, {"decisions", timed->decisions},
                            {"ms_per_decision", timed->seconds * 1000 / n},
                            {"steps_simulated_per_decision", static_cast<double>(timed->planner.steps_simulated()) / n}}
          .dump();
    };
  } else if (o.policy == "idle") {
    p.decide = [](const sim::HighwayEnv&) { return choice(sim::kIdle, "idle"); };
  } else {
    throw InputError("--policy: unknown policy '" + o.policy + "'; policies: greedy, rule, llm, planner, random, idle");
  }
  if (!o.llm.empty() && o.policy != "llm") throw InputError("--llm: only the llm policy asks a server");
  if (!o.reask && o.policy != "llm") throw InputError("--no-reask: only the llm policy re-asks");
  if (!o.memory.empty()) {
    if (o.policy != "rule") throw InputError("--memory: only the rule policy consults a memory");
    p.name += "+memory";
  }
  if (o.shield == "off") return p;
  if (o.shield != "all") throw InputError("--shield: expected off or all (the shield screens every action of the policy)");
  safety::ShieldOptions options = offline_shield_options(config ? &*config : nullptr, o.predictor, o.threshold);
  if (config && o.threshold < 0 && options.threshold_final) {  // an annealed shield screens where its run left it
    const std::optional<double> agent_risk = read_checkpoint_agent_risk(checkpoint());
    if (agent_risk) {
      safety::ThresholdSchedule schedule(options);
      schedule.restore(*agent_risk);
      options.threshold = schedule.threshold();
    }
  }
  p.predictor = options.predictor;
  p.shield = safety::make_shield(options, p.env, nullptr);
  p.name += "+shield";
  p.decide = [shield = p.shield, inner = p.decide](const sim::HighwayEnv& env) {
    render::StepNote note = inner(env);
    const safety::ShieldVerdict verdict = shield->screen(safety::situation_of(env), note.action);
    note.risk = verdict.risk;
    if (verdict.intervened) {
      note.proposed = note.action;
      note.action = verdict.action;
      note.source = "shield";
      note.note = safety::shield_reason_name(verdict.reason);
    }
    return note;
  };
  return p;
}

safety::PolicyFactory greedy_behaviour_policy(const std::string& run_dir, double epsilon, sim::EnvConfig* env) {
  const TrainConfig config = load_run_config(run_dir);
  *env = config.env;
  rl::set_torch_threads(1);
  const std::string checkpoint = latest_checkpoint(run_dir);
  load_checkpoint_learner(checkpoint, config);  // fails early on a bad checkpoint
  return [config, checkpoint, epsilon] {
    std::shared_ptr<rl::Algorithm> agent = load_checkpoint_learner(checkpoint, config);
    return [agent, epsilon](const sim::HighwayEnv& env, std::mt19937_64& rng) {
      if (std::uniform_real_distribution<double>(0, 1)(rng) < epsilon) return static_cast<int>(rng() % sim::kNumActions);
      return agent->greedy_action(env.observation().data());
    };
  };
}

Policy actions_of(const DrivingPolicy& policy) {
  return [decide = policy.decide](const sim::HighwayEnv& env) { return decide(env).action; };
}

render::Recording record_driving_episode(const DrivingPolicy& policy, uint64_t seed, const std::string& title) {
  sim::HighwayEnv env(policy.env);
  const auto decide = [&policy](const sim::HighwayEnv& e) {
    render::StepNote note = policy.decide(e);
    note.scene_text = scene::scene_text(e.config(), e.state(), e.available_actions());
    return note;
  };
  return render::record_episode(&env, seed, decide, title);
}

}  // namespace sarad::train
