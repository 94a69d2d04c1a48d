#include "train/policy_registry.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <random>

#include <nlohmann/json.hpp>

#include "base/error.h"
#include "base/quantile.h"
#include "expert/expert_policy.h"
#include "expert/llm_expert.h"
#include "expert/memory_guidance.h"
#include "expert/planner.h"
#include "expert/rule_expert.h"
#include "llm/client.h"
#include "policy/basic.h"
#include "rl/algorithm.h"
#include "safety/shielded_policy.h"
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

// A rule expert of these options, --lookahead overriding their lookahead.
std::shared_ptr<expert::Expert> rule_expert(const PolicyOptions& o, expert::RuleExpertOptions options, const MemoryConfig& m) {
  if (o.lookahead) options.lookahead_steps = *o.lookahead;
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

// The LLM expert driving alone, with the client it holds on to; its report:
// decisions by source, parse mode and fallback reason, latency (p50, p95
// [s]) and the client's counters.
class LlmPolicy final : public expert::ExpertPolicy {
 public:
  struct Driver {
    Driver(const llm::Settings& settings, const expert::RuleExpertOptions& fallback, expert::LlmExpertOptions options)
        : client(settings), expert(client, fallback, options) {}
    llm::Client client;
    expert::LlmExpert expert;
  };
  explicit LlmPolicy(std::shared_ptr<Driver> driver)
      : ExpertPolicy(std::shared_ptr<expert::Expert>(driver, &driver->expert)), driver_(std::move(driver)) {}

  std::string report() const override {
    nlohmann::json j = nlohmann::json::parse(tally().to_json());
    j["latency_s"] = {{"p50", quantile(latencies_s(), 0.5)},
                      {"p95", quantile(latencies_s(), 0.95)},
                      {"decisions", latencies_s().size()}};
    j["client"] = nlohmann::json::parse(driver_->client.stats().to_json());
    j["model"] = driver_->client.settings().model;
    j["response_format"] = driver_->client.settings().response_format;
    return j.dump();
  }

 private:
  std::shared_ptr<Driver> driver_;
};

// The planner; its report: its cost per decision.
class PlannerPolicy final : public expert::ExpertPolicy {
 public:
  PlannerPolicy(std::shared_ptr<expert::Planner> planner, const expert::PlannerOptions& options)
      : ExpertPolicy(planner, "planner"), planner_(planner.get()), options_(options) {}

  std::string report() const override {
    const int64_t decisions = tally().decisions;
    const double n = static_cast<double>(std::max<int64_t>(decisions, 1));
    return nlohmann::json{{"horizon", options_.horizon}, {"budget", options_.budget}, {"margin", options_.margin}, {"samples", options_.samples},
                          {"decisions", decisions},
                          {"ms_per_decision", seconds() * 1000 / n},
                          {"steps_simulated_per_decision", static_cast<double>(planner_->steps_simulated()) / n}}
        .dump();
  }

 private:
  const expert::Planner* planner_;  // the expert's
  expert::PlannerOptions options_;
};

// A run's learner, greedy on the observation.
class GreedyPolicy final : public policy::Policy {
 public:
  explicit GreedyPolicy(std::unique_ptr<rl::Algorithm> agent) : agent_(std::move(agent)) {}
  policy::Decision decide(const sim::HighwayEnv& env) override {
    policy::Decision d;
    d.action = agent_->greedy_action(env.observation().data());
    d.source = "agent";
    return d;
  }

 private:
  std::unique_ptr<rl::Algorithm> agent_;
};

// What the registry's makers read: the options, and the run they name. A
// copy: policy_factory's factories outlive the caller's options.
struct Source {
  PolicyOptions options;
  std::optional<TrainConfig> run;  // the run's config, when options.run is set
  std::string checkpoint() const { return options.checkpoint.empty() ? latest_checkpoint(options.run) : options.checkpoint; }
};

// One instance; `rng` as in policy::Factory.
using Maker = std::unique_ptr<policy::Policy> (*)(const Source& s, std::mt19937_64* rng);

struct Entry {
  PolicyName name;
  Maker make;
};

std::unique_ptr<policy::Policy> make_rule(const Source& s, std::mt19937_64*) {
  return std::make_unique<expert::ExpertPolicy>(rule_expert(s.options, {}, s.run ? s.run->memory : MemoryConfig{}));
}

// The run's [expert] as it taught the run: the rule expert of its keys, or its planner.
std::unique_ptr<policy::Policy> make_teacher(const Source& s, std::mt19937_64*) {
  if (!s.run) throw InputError("--policy teacher needs --run DIR (the run whose [expert] drives)");
  const ExpertConfig& e = s.run->expert;
  if (e.kind == ExpertKind::kPlanner) return std::make_unique<PlannerPolicy>(std::make_shared<expert::Planner>(e.planner), e.planner);
  if (e.kind == ExpertKind::kLlm) throw InputError("--policy teacher: the run's teacher is its LLM; --policy llm --llm FILE drives one");
  return std::make_unique<expert::ExpertPolicy>(rule_expert(s.options, e.rule, s.run->memory));
}

const std::vector<Entry>& registry() {
  static const std::vector<Entry> entries = {
      {{"greedy", "the run's trained agent (--run)"},
       [](const Source& s, std::mt19937_64*) -> std::unique_ptr<policy::Policy> {
         if (!s.run) throw InputError("--policy greedy needs --run DIR (the trained agent)");
         return std::make_unique<GreedyPolicy>(load_checkpoint_learner(s.checkpoint(), *s.run));
       }},
      {{"rule", "the embedded rule expert (--lookahead, --memory)"}, make_rule},
      {{"teacher", "the run's [expert] as it taught the run (--run; a rule expert's lookahead: its lookahead_steps, or --lookahead)"}, make_teacher},
      {{"mixed", "per step 40 % a uniform random action, 20 % IDLE, else the rule expert"},
       [](const Source& s, std::mt19937_64* rng) -> std::unique_ptr<policy::Policy> {
         if (rng) return std::make_unique<policy::MixedPolicy>(make_rule(s, rng), rng, 0.4, 0.6);
         return std::make_unique<policy::MixedPolicy>(make_rule(s, rng), s.options.seed, 0.4, 0.6);
       }},
      {{"llm", "the LLM expert alone (--llm; the rule expert with --lookahead is its fallback)"},
       [](const Source& s, std::mt19937_64*) -> std::unique_ptr<policy::Policy> {
         if (s.options.llm.empty()) throw InputError("--policy llm needs --llm FILE (configs/llm/*.toml)");
         expert::RuleExpertOptions fallback;
         if (s.options.lookahead) fallback.lookahead_steps = *s.options.lookahead;
         expert::LlmExpertOptions options;
         options.reask = s.options.reask;
         return std::make_unique<LlmPolicy>(
             std::make_shared<LlmPolicy::Driver>(load_llm_settings(s.options.llm), fallback, options));
       }},
      {{"planner", "the oracle planner, the ceiling (--horizon, --budget, --margin, --samples)"},
       [](const Source& s, std::mt19937_64*) -> std::unique_ptr<policy::Policy> {
         return std::make_unique<PlannerPolicy>(std::make_shared<expert::Planner>(s.options.planner), s.options.planner);
       }},
      {{"random", "a uniform random action"},
       [](const Source& s, std::mt19937_64* rng) -> std::unique_ptr<policy::Policy> {
         if (rng) return std::make_unique<policy::RandomPolicy>(rng);
         return std::make_unique<policy::RandomPolicy>(s.options.seed);
       }},
      {{"idle", "IDLE at every step"},
       [](const Source&, std::mt19937_64*) -> std::unique_ptr<policy::Policy> { return std::make_unique<policy::IdlePolicy>(); }},
  };
  return entries;
}

const Entry& entry_of(const std::string& name) {
  for (const Entry& e : registry())
    if (name == e.name.name) return e;
  throw InputError("--policy: unknown policy '" + name + "'; policies: " + policy_names_text());
}

// The trained agent chooses among its env's actions, whatever their number,
// and the planner, random and idle among any DiscreteMetaAction set; the
// rule, mixed and LLM experts, and the shield, decide among its five.
void check_actions(const PolicyOptions& o, const sim::EnvConfig& env) {
  const bool meta = env.action.type == sim::ActionType::kDiscreteMeta;
  if (meta && sim::discrete_action_count(env.action) == sim::kNumActions) return;
  const bool any_meta_set = o.policy == "planner" || o.policy == "random" || o.policy == "idle";
  const bool any_count = o.policy == "greedy" || (any_meta_set && meta);
  const std::string what = !any_count ? "--policy " + o.policy : o.shield != ShieldUse::kOff ? std::string("the shield") : "";
  if (what.empty()) return;
  throw InputError(what + " decides among DiscreteMetaAction's five meta-actions, but the env has " +
                   std::to_string(sim::discrete_action_count(env.action)) + " " + sim::action_type_name(env.action.type) + " actions");
}

// The options' run, and the checks of options that only some policies read.
Source source_of(const PolicyOptions& o) {
  Source s{o, std::nullopt};
  if (!o.run.empty()) s.run = load_run_config(o.run);
  if (!o.llm.empty() && o.policy != "llm") throw InputError("--llm: only the llm policy asks a server");
  if (!o.reask && o.policy != "llm") throw InputError("--no-reask: only the llm policy re-asks");
  if (!o.memory.empty() && o.policy != "rule")
    throw InputError("--memory: only the rule policy consults a memory");
  return s;
}

}  // namespace

const std::vector<PolicyName>& policy_names() {
  static const std::vector<PolicyName> names = [] {
    std::vector<PolicyName> out;
    for (const Entry& e : registry()) out.push_back(e.name);
    return out;
  }();
  return names;
}

std::string policy_names_text() {
  std::string text;
  for (const PolicyName& n : policy_names()) text += (text.empty() ? "" : ", ") + std::string(n.name);
  return text;
}

DrivingPolicy make_driving_policy(const PolicyOptions& o) {
  const Entry& entry = entry_of(o.policy);
  const Source s = source_of(o);
  DrivingPolicy p;
  p.name = o.policy;
  p.env = s.run ? s.run->env : sim::make_preset(o.env);
  check_actions(o, p.env);
  if (s.run) rl::set_torch_threads(s.run->run.torch_threads);
  p.policy = entry.make(s, nullptr);
  if (!o.memory.empty()) p.name += "+memory";
  if (o.shield == ShieldUse::kOff) return p;
  safety::ShieldOptions options = offline_shield_options(s.run ? &*s.run : nullptr, o.predictor, o.threshold);
  if (s.run && o.threshold < 0 && options.threshold_final) {  // an annealed shield screens where its run left it
    const std::optional<double> agent_risk = read_checkpoint_agent_risk(s.checkpoint());
    if (agent_risk) {
      safety::ThresholdSchedule schedule(options);
      schedule.restore(*agent_risk);
      options.threshold = schedule.threshold();
    }
  }
  p.predictor = options.predictor;
  p.shield = safety::make_shield(options, p.env, nullptr);
  p.name += "+shield";
  p.policy = std::make_unique<safety::ShieldedPolicy>(std::move(p.policy), p.shield);
  return p;
}

policy::Factory policy_factory(const PolicyOptions& o, sim::EnvConfig* env) {
  const Entry& entry = entry_of(o.policy);
  auto s = std::make_shared<const Source>(source_of(o));
  if (s->run) {
    *env = s->run->env;
    rl::set_torch_threads(1);
  }
  check_actions(o, *env);
  std::mt19937_64 probe;
  entry.make(*s, &probe);  // fails early on a bad run, checkpoint or option
  const bool greedy = o.policy == "greedy";
  const double epsilon = o.epsilon;
  return [s, make = entry.make, greedy, epsilon](std::mt19937_64* rng) -> std::unique_ptr<policy::Policy> {
    std::unique_ptr<policy::Policy> p = make(*s, rng);
    if (greedy) return std::make_unique<policy::MixedPolicy>(std::move(p), rng, epsilon, epsilon);
    return p;
  };
}

render::Recording record_driving_episode(DrivingPolicy& policy, uint64_t seed, const std::string& title) {
  sim::HighwayEnv env(policy.env);
  return render::record_episode(&env, seed, *policy.policy, title, -1, [](const sim::HighwayEnv& e) {
    return scene::scene_text(e.config(), e.state(), e.available_actions());
  });
}

}  // namespace sarad::train
