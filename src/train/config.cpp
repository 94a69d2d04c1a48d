#include "train/config.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <toml++/toml.h>
#include <type_traits>

#include "base/error.h"
#include "base/files.h"
#include "base/suggest.h"
#include "safety/predictor.h"
#include "sim/action.h"
#include "train/key_toml.h"

namespace sarad::train {
namespace {

using nlohmann::json;

// The sections' key tables: each module's, declared beside its options
// struct, and train's own keys around them.

const KeyTable<AgentConfig>& agent_keys() {
  using A = AgentConfig;
  static const KeyTable<A> keys = joined_keys<A>({
      nested_keys<A>(rl::dqn_learner_keys(), [](auto& a) -> auto& { return a; }),  // an AgentConfig is a DqnLearnerOptions
      {
          real_key<A>("risk_shaping", [](auto& a) -> auto& { return a.risk_shaping; }, Range::kAny, "0.5",
                      "potential-based shaping: Phi(s) = -this * min_a P(collision | s, a) by the shield's predictor (0: off)"),
          flag_key<A>("discriminator", [](auto& a) -> auto& { return a.discriminator; }, "the attention discriminator's imitation reward (needs exploration = \"expert\")"),
          real_key<A>("beta", [](auto& a) -> auto& { return a.beta; }, Range::kAny, "0.5", "weight of the imitation reward"),
      },
      nested_keys<A>(imitation::discriminator_keys(), [](auto& a) -> auto& { return a.discriminator_options; }),
  });
  return keys;
}

// [algorithm]: the learner's name, and PPO's keys.
const KeyTable<AlgorithmConfig>& algorithm_keys() {
  using G = AlgorithmConfig;
  static const KeyTable<G> keys = joined_keys<G>({
      {named_key<G>("name", [](auto& g) -> auto& { return g.name; }, algorithm_names(), "'ppo'",
                    "the learner: \"dqn\" (the paper's, configured by [agent]), \"ppo\" (configured by the keys below) or "
                    "\"dagger\" (a student imitating the expert on the states it visits, configured by [dagger])")},
      nested_keys<G>(rl::ppo_keys(), [](auto& g) -> auto& { return g.ppo; }),
  });
  return keys;
}

const KeyTable<ExpertConfig>& expert_keys() {
  using E = ExpertConfig;
  static const KeyTable<E> keys = joined_keys<E>({
      {
          named_key<E>("kind", [](auto& e) -> auto& { return e.kind; },
                       Names<ExpertKind>{{"rule", ExpertKind::kRule}, {"llm", ExpertKind::kLlm}, {"planner", ExpertKind::kPlanner}}, "'llm'",
                       "\"rule\": the embedded rule expert; \"llm\": the [llm] model (the rule expert is its fallback); "
                       "\"planner\": the oracle planner (reads the future: a privileged teacher)"),
          flag_key<E>("reask", [](auto& e) -> auto& { return e.reask; }, "LLM: one bounded re-ask after an unusable answer"),
      },
      nested_keys<E>(expert::rule_expert_keys(), [](auto& e) -> auto& { return e.rule; }),
      nested_keys<E>(expert::planner_keys(), [](auto& e) -> auto& { return e.planner; }),
  });
  return keys;
}

const KeyTable<MemoryConfig>& memory_keys() {
  using M = MemoryConfig;
  static const KeyTable<M> keys = joined_keys<M>({
      {
          named_key<M>("retrieval", [](auto& m) -> auto& { return m.retrieval; }, Names<Retrieval>{{"none", Retrieval::kNone}, {"hnsw-mmr", Retrieval::kHnswMmr}}, "'hnsw-mmr'", "\"hnsw-mmr\": retrieve and write; \"none\""),
          text_key<M>("memory_path", [](auto& m) -> auto& { return m.memory_path; }, {}, "'runs/shared.sqlite'", "the memory file, shared across runs (relative to the working directory)"),
          named_key<M>("embedder", [](auto& m) -> auto& { return m.embedder; }, Names<EmbedderKind>{{"scene", EmbedderKind::kScene}, {"openai", EmbedderKind::kOpenai}}, "'openai'", "\"scene\" (embedded) or \"openai\" (the [llm] server's /embeddings)"),
          text_key<M>("embedding_model", [](auto& m) -> auto& { return m.embedding_model; }, {}, "'text-embedding-v3'", "the openai embedder's model"),
          whole_key<M>("embedding_dimensions", [](auto& m) -> auto& { return m.embedding_dimensions; }, 1, 1 << 16, "1024", "the openai embedder's dimensions"),
          whole_key<M>("embedding_batch", [](auto& m) -> auto& { return m.embedding_batch; }, 1, 2048, "10", "texts per /embeddings request"),
      },
      nested_keys<M>(memory::retrieval_keys(), [](auto& m) -> auto& { return m.retrieval_options; }),
      {
          real_key<M>("memory_write_prob", [](auto& m) -> auto& { return m.memory_write_prob; }, Range::kUnit, "0.3", "chance a collision-free expert step is kept"),
          real_key<M>("memory_override_distance", [](auto& m) -> auto& { return m.memory_override_distance; }, Range::kUnit, "0.05", "rule expert: cosine distance within which a reflection decides"),
      },
  });
  return keys;
}

// [run]: a resume may change how long it runs and what it writes.
const KeyTable<RunConfig>& run_keys() {
  using R = RunConfig;
  static const KeyTable<R> keys = {
      resumable(whole_key<R>("total_timesteps", [](auto& r) -> auto& { return r.total_timesteps; }, 1, kKeyMaxSteps, "40000", "env steps of the run")),
      whole_key<R>("seed", [](auto& r) -> auto& { return r.seed; }, 0, kKeyMaxSteps, "3", "the run's seed (env i starts from seed + i)"),
      resumable(whole_key<R>("checkpoint_interval", [](auto& r) -> auto& { return r.checkpoint_interval; }, 1, kKeyMaxSteps, "5000", "env steps between checkpoints")),
      resumable(whole_key<R>("log_interval", [](auto& r) -> auto& { return r.log_interval; }, 1, kKeyMaxSteps, "1000", "env steps between plain progress lines in train.log")),
      whole_key<R>("torch_threads", [](auto& r) -> auto& { return r.torch_threads; }, 1, 64, "2", "LibTorch intra-op threads per learner"),
      whole_key<R>("learner_threads", [](auto& r) -> auto& { return r.learner_threads; }, 1, 2, "1", "with the discriminator: train it beside the Q-network (1: in turn)"),
      resumable(whole_key<R>("summary_window", [](auto& r) -> auto& { return r.summary_window; }, 1, kKeyMaxSteps, "40000", "the \"last N steps\" of summary.json (half the run when shorter)")),
      whole_key<R>("n_envs", [](auto& r) -> auto& { return r.n_envs; }, 1, 256, "4", "envs stepped in lockstep; their expert calls go out together"),
      resumable(whole_key<R>("env_threads", [](auto& r) -> auto& { return r.env_threads; }, 1, 64, "2", "threads stepping the envs (the results do not depend on it)")),
  };
  return keys;
}

// Keys that exist only to be refused, with the reason.
const std::map<std::string, std::string>& refused_llm_keys() {
  static const std::map<std::string, std::string> refused = {
      {"api_key", "keys never go into config files: export the key and name the variable with api_key_env"}};
  return refused;
}

// The leaves of `t` by their dotted names (arrays are leaves), in order.
void flatten(const toml::table& t, const std::string& prefix, std::vector<std::pair<std::string, const toml::node*>>* out) {
  for (const auto& [key, node] : t) {
    const std::string name = prefix + std::string(key.str());
    if (const auto* sub = node.as_table()) {
      flatten(*sub, name + ".", out);
    } else {
      out->emplace_back(name, &node);
    }
  }
}

// Are two TOML values the same (type and value; arrays element by element)?
bool same_value(const toml::node& a, const toml::node& b) {
  if (a.type() != b.type()) return false;
  return a.visit([&b](const auto& x) {
    using Node = std::remove_cv_t<std::remove_reference_t<decltype(x)>>;
    const auto* y = dynamic_cast<const Node*>(&b);
    return y != nullptr && x == *y;
  });
}


template <typename Section>
void describe(const std::string& table, const KeyTable<Section>& keys, std::vector<ConfigKeyInfo>* out) {
  const toml::table defaults = write_table(Section{}, keys);
  for (const Key<Section>& k : keys) {
    ConfigKeyInfo info;
    info.table = table;
    info.key = k.name;
    info.default_toml = defaults.contains(k.name) ? toml_text(*defaults.get(k.name)) : "";
    info.example_toml = k.example.empty() ? (info.default_toml == "true" ? "false" : "true") : k.example;
    info.doc = k.doc;
    info.resume_may_change = k.resume_may_change;
    out->push_back(std::move(info));
  }
}

toml::table parse_toml(const std::string& text, const std::string& source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw InputError(source + ":" + std::to_string(e.source().begin.line) + ": not valid TOML: " +
                     std::string(e.description()));
  }
}

// `over`'s keys on top of `base`: a table merges key by key (so
// [env.observation] can change one key of its base's), any other value
// replaces the base's.
void merge_into(toml::table* base, const toml::table& over) {
  for (const auto& [key, node] : over) {
    toml::table* base_table = (*base)[key].as_table();
    if (base_table && node.is_table()) {
      merge_into(base_table, *node.as_table());
    } else {
      base->insert_or_assign(key, node);
    }
  }
}

// The config `root` read from `source` with its `extends = "FILE"` chain
// resolved: FILE (relative to the directory of `source`) first, `root`'s
// keys over it. `chain` holds the files on the way, to name a cycle.
toml::table resolve_extends(toml::table root, const std::string& source, std::vector<std::string> chain) {
  const toml::node* extends = root.get("extends");
  if (extends == nullptr) return root;
  if (!extends->is_string()) throw InputError(source + ": extends: expected the file name of a config, as a string");
  const std::filesystem::path base_path =
      std::filesystem::path(source).parent_path() / std::string(*extends->value<std::string>());
  const std::string base = base_path.lexically_normal().string();
  chain.push_back(std::filesystem::path(source).lexically_normal().string());
  if (std::find(chain.begin(), chain.end(), base) != chain.end()) {
    std::string cycle;
    for (const std::string& file : chain) cycle += file + " -> ";
    throw InputError(source + ": extends " + base + ", a cycle: " + cycle + base);
  }
  if (!std::filesystem::exists(base_path)) throw InputError(source + ": extends " + base + ", which does not exist");
  toml::table merged = resolve_extends(parse_toml(read_file(base), base), base, chain);
  root.erase("extends");
  merge_into(&merged, root);
  return merged;
}

// Each learner's keys in its own table: a DQN run sets no [algorithm] key
// but name, a PPO run no [agent] key and none of DQN's shield levers, a
// DAgger run its keys in [dagger] only; PPO's rollout splits into whole
// minibatches.
// What the env must offer the run's parts: the learners read an observation
// of Kinematics rows (Kinematics, ExitObservation) and choose among discrete
// actions (any count); the expert, the shield's features and the
// discriminator reason in the five meta-actions of DiscreteMetaAction.
void check_env(const TrainConfig& c, const std::string& source) {
  using sim::ObservationType;
  const ObservationType observation = c.env.observation.type;
  if (observation != ObservationType::kKinematics && observation != ObservationType::kExit)
    TableReader(source, "env.observation").fail("type", "the learners read Kinematics rows: \"Kinematics\" or \"ExitObservation\"");
  if (c.env.action.type == sim::ActionType::kContinuous)
    TableReader(source, "env.action").fail("type", "the learners choose discrete actions: \"DiscreteMetaAction\" or \"DiscreteAction\"");
  const bool meta_actions = c.env.action.type == sim::ActionType::kDiscreteMeta && sim::discrete_action_count(c.env.action) == sim::kNumActions;
  if (meta_actions) return;
  const char* part = c.asks_expert() ? "an expert" : c.shield.mode != safety::ShieldMode::kOff ? "a shield" : c.agent.discriminator ? "the discriminator" : nullptr;
  if (part)
    TableReader(source, "env.action").fail("type", std::string(part) + " decides among DiscreteMetaAction's five meta-actions, but this env has " +
                                                        std::to_string(sim::discrete_action_count(c.env.action)) + " " + sim::action_type_name(c.env.action.type) + " actions");
}

void check_algorithm(const toml::table& root, const TrainConfig& c, const std::string& source) {
  const TableReader algorithm(source, "algorithm");
  const bool dagger = c.algorithm.name == AlgorithmName::kDagger;
  if (const auto* t = root["dagger"].as_table(); t != nullptr && !t->empty() && !dagger)
    TableReader(source, "dagger").fail(std::string(t->begin()->first.str()), "a DAgger key, but [algorithm] name is not \"dagger\"");
  if (dagger) {
    const char* why = "a DAgger run's keys are [dagger]'s";
    if (const auto* t = root["algorithm"].as_table()) {
      for (const auto& [key, _] : *t)
        if (key.str() != "name") algorithm.fail(std::string(key.str()), why);
    }
    if (const auto* t = root["agent"].as_table(); t != nullptr && !t->empty())
      TableReader(source, "agent").fail(std::string(t->begin()->first.str()), why);
    if (c.shield.penalize_proposals)
      TableReader(source, "shield").fail("penalize_proposals", "DQN only (penalty transitions enter its replay buffer), but [algorithm] name = \"dagger\"");
    if (c.expert.kind == ExpertKind::kLlm)
      TableReader(source, "expert").fail("kind", "DAgger asks its teacher at every step: \"rule\" or \"planner\", not \"llm\"");
    if (c.algorithm.dagger.regret_weight > 0 && c.expert.kind != ExpertKind::kPlanner)
      TableReader(source, "dagger").fail("regret_weight", "needs a teacher with action values: [expert] kind = \"planner\"");
    return;
  }
  const bool cloning = c.algorithm.name == AlgorithmName::kPpo && c.algorithm.ppo.bc_coef > 0;
  if (c.expert.kind == ExpertKind::kPlanner && !cloning)
    TableReader(source, "expert").fail("kind", "\"planner\" teaches DAgger or PPO's bc_coef only ([algorithm] name = \"dagger\", or \"ppo\" with bc_coef > 0)");
  if (cloning && c.expert.kind == ExpertKind::kLlm)
    algorithm.fail("bc_coef", "PPO asks its teacher at every step: [expert] kind = \"rule\" or \"planner\", not \"llm\"");
  if (c.algorithm.ppo.bc_coef_final > 0 && !c.algorithm.ppo.bc_linear_schedule)
    algorithm.fail("bc_coef_final", "the linear schedule's end, but bc_coef_schedule = \"constant\"");
  if (const std::optional<int64_t> label = c.algorithm.ppo.bc_label; label && c.algorithm.name == AlgorithmName::kPpo) {
    if (!cloning) algorithm.fail("bc_label", "weighs the teacher's labels, but bc_coef = 0 asks no teacher");
    const int actions = sim::discrete_action_count(c.env.action);
    if (*label >= actions) algorithm.fail("bc_label", "action " + std::to_string(*label) + ", but the env has " + std::to_string(actions) + " actions");
  }
  if (c.algorithm.name == AlgorithmName::kDqn) {
    if (const auto* t = root["algorithm"].as_table()) {
      for (const auto& [key, _] : *t) {
        if (key.str() != "name") algorithm.fail(std::string(key.str()), "a PPO key, but name = \"dqn\" (DQN's keys are [agent]'s)");
      }
    }
    return;
  }
  if (const auto* t = root["agent"].as_table(); t != nullptr && !t->empty())
    TableReader(source, "agent").fail(std::string(t->begin()->first.str()), "a DQN key, but [algorithm] name = \"ppo\" (PPO's keys are [algorithm]'s)");
  if (c.shield.penalize_proposals)
    TableReader(source, "shield").fail("penalize_proposals", "DQN only (penalty transitions enter its replay buffer), but [algorithm] name = \"ppo\"");
  const rl::PpoOptions& o = c.algorithm.ppo;
  const int64_t rollout = static_cast<int64_t>(o.n_steps) * c.run.n_envs;
  if (rollout % o.batch_size != 0)
    algorithm.fail("batch_size", "must divide n_steps * n_envs (" + std::to_string(o.n_steps) + " * " + std::to_string(c.run.n_envs) +
                                     " = " + std::to_string(rollout) + "), got " + std::to_string(o.batch_size));
  check_total_timesteps(c, source);
}

// The table that declares `key`, in the order a bare --set key is looked up
// ([algorithm] first when `root` names "ppo": its keys are PPO's).
std::string table_of_bare_key(const toml::table& root, const std::string& key) {
  const auto* name = root["algorithm"]["name"].as_string();
  const bool ppo = name != nullptr && value_of(algorithm_names(), name->get()) == AlgorithmName::kPpo;
  for (const ConfigKeyInfo& k : config_keys()) {
    if (k.key == key && ppo && k.table == "algorithm") return k.table;
  }
  for (const ConfigKeyInfo& k : config_keys()) {
    if (k.key == key) return k.table;
  }
  return "env";  // a highway-env key
}

// "agent.gamma=0.99" -> root["agent"]["gamma"] = 0.99 (TOML value syntax;
// a bare word is taken as a string). A bare key goes to the first table
// that declares it (agent, expert, run, shield, memory, llm), else env.
void apply_set(toml::table* root, const std::string& assignment) {
  const size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError("--set " + assignment + ": expected key=value, e.g. agent.learning_rate=5e-4");
  std::string key = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  if (key.find('.') == std::string::npos) key = table_of_bare_key(*root, key) + "." + key;
  toml::table value_holder;
  try {
    value_holder = toml::parse("v = " + text);
  } catch (const toml::parse_error&) {
    value_holder = toml::table{{"v", text}};
  }
  toml::table* table = root;
  std::stringstream path(key);
  std::vector<std::string> parts;
  for (std::string part; std::getline(path, part, '.');) parts.push_back(part);
  for (size_t k = 0; k + 1 < parts.size(); ++k) {
    if (!table->contains(parts[k])) table->insert(parts[k], toml::table{});
    table = (*table)[parts[k]].as_table();
    if (table == nullptr) throw InputError("--set " + assignment + ": " + parts[k] + " is not a table");
  }
  table->insert_or_assign(parts.back(), *value_holder["v"].node());
}

}  // namespace

const std::vector<ConfigKeyInfo>& config_keys() {
  static const std::vector<ConfigKeyInfo> keys = [] {
    std::vector<ConfigKeyInfo> out;
    describe("agent", agent_keys(), &out);
    describe("expert", expert_keys(), &out);
    describe("run", run_keys(), &out);
    describe("shield", safety::shield_keys(), &out);
    describe("memory", memory_keys(), &out);
    describe("llm", llm::settings_keys(), &out);
    describe("algorithm", algorithm_keys(), &out);
    describe("dagger", rl::dagger_keys(), &out);
    return out;
  }();
  return keys;
}

std::string config_reference_markdown() {
  std::string md;
  std::string table;
  for (const ConfigKeyInfo& k : config_keys()) {
    if (k.table != table) {
      table = k.table;
      md += std::string(md.empty() ? "" : "\n") + "`[" + table + "]`\n\n| key | default | meaning |\n|---|---|---|\n";
    }
    md += "| `" + k.key + "` | " + (k.default_toml.empty() ? "unset" : "`" + k.default_toml + "`") + " | " + k.doc + " |\n";
  }
  return md;
}

TrainConfig parse_train_config(const std::string& toml_text, const std::string& source,
                               const std::vector<std::string>& sets) {
  toml::table root = resolve_extends(parse_toml(toml_text, source), source, {});
  for (const auto& s : sets) apply_set(&root, s);
  TrainConfig c;
  for (const auto& [key, node] : root) {
    const std::string table(key.str());
    if (!node.is_table()) throw InputError(source + ": " + table + ": expected a table ([env], [agent] or [run])");
    const std::vector<std::string> tables = {"env", "algorithm", "dagger", "agent", "expert", "llm", "memory", "shield", "run"};
    if (std::find(tables.begin(), tables.end(), table) == tables.end())
      throw InputError(source + ": [" + table + "]: unknown table" + did_you_mean(table, tables));
  }
  if (const auto* env = root["env"].as_table()) {
    json overrides = to_json(*env);
    if (overrides.contains("preset")) {
      if (!overrides["preset"].is_string()) throw InputError(source + ": [env] preset: expected a string");
      c.env_preset = overrides["preset"].get<std::string>();
      overrides.erase("preset");
    }
    c.env_overrides_json = overrides.dump();
  }
  try {
    c.env = sim::make_preset(c.env_preset);
  } catch (const InputError& e) {
    throw InputError(source + ": [env] preset: " + e.what());
  }
  sim::apply_config_json(&c.env, c.env_overrides_json, source + ": [env]");
  if (const auto* t = root["algorithm"].as_table()) read_table(*t, TableReader(source, "algorithm"), algorithm_keys(), &c.algorithm);
  if (const auto* t = root["dagger"].as_table()) read_table(*t, TableReader(source, "dagger"), rl::dagger_keys(), &c.algorithm.dagger);
  if (const auto* t = root["agent"].as_table()) read_table(*t, TableReader(source, "agent"), agent_keys(), &c.agent);
  if (const auto* t = root["expert"].as_table()) read_table(*t, TableReader(source, "expert"), expert_keys(), &c.expert);
  if (const auto* t = root["run"].as_table()) read_table(*t, TableReader(source, "run"), run_keys(), &c.run);
  if (const auto* t = root["llm"].as_table()) read_table(*t, TableReader(source, "llm"), llm::settings_keys(), &c.llm, refused_llm_keys());
  if (const auto* t = root["shield"].as_table()) read_table(*t, TableReader(source, "shield"), safety::shield_keys(), &c.shield);
  if (const auto* t = root["memory"].as_table()) read_table(*t, TableReader(source, "memory"), memory_keys(), &c.memory);
  if (c.memory.retrieval_options.fetch_k < c.memory.retrieval_options.k) TableReader(source, "memory").fail("fetch_k", "must be at least k");
  if (c.memory.enabled() && c.memory.embedder == EmbedderKind::kOpenai && c.llm.model.empty())
    throw InputError(source + ": [memory] embedder = \"openai\" needs an [llm] table naming the server");
  if (c.memory.enabled() && !c.agent.exploration.expert)
    throw InputError(source + ": [memory] retrieval = \"hnsw-mmr\" serves the expert, but exploration is not \"expert\"");
  if (c.shield.mode != safety::ShieldMode::kOff && c.shield.predictor.empty())
    throw InputError(source + ": [shield] mode = \"" + safety::shield_mode_name(c.shield.mode) +
                     "\" needs predictor = \"FILE\" (sarad fit-predictor writes one)");
  if (c.shield.mode == safety::ShieldMode::kExpert && !c.agent.exploration.expert)
    throw InputError(source + ": [shield] mode = \"expert\" screens expert actions, but exploration is not \"expert\"");
  if (c.shield.llm_predictor && c.llm.model.empty())
    throw InputError(source + ": [shield] llm_predictor = true needs an [llm] table with predictor_model");
  if (c.expert.kind == ExpertKind::kLlm && c.llm.model.empty())
    throw InputError(source + ": [expert] kind = \"llm\" needs an [llm] table with a model (or sarad train --llm FILE)");
  if (c.agent.discriminator && !c.agent.exploration.expert)
    throw InputError(source + ": [agent] discriminator = true needs exploration = \"expert\" (its positive pairs are the expert's decisions)");
  if (c.agent.discriminator && c.env.observation.vehicles_count < 5)
    throw InputError(source + ": [agent] discriminator needs at least 5 observation rows ([env.observation] vehicles_count)");
  if (c.shield.threshold_final && !c.shield.validated_threshold && *c.shield.threshold_final < c.shield.threshold)
    TableReader(source, "shield").fail("threshold_final", "anneals from threshold up: must be at least threshold (" + std::to_string(c.shield.threshold) + ")");
  if (c.shield.penalty_share >= 1) TableReader(source, "shield").fail("penalty_share", "must be below 1 (the rest of the batch is the replay buffer's)");
  if (c.shield.penalty_share > 0 && (c.shield.mode == safety::ShieldMode::kOff || !c.shield.penalize_proposals))
    throw InputError(source + ": [shield] penalty_share > 0 needs penalize_proposals = true (and a shield) to have penalty transitions");
  if (c.agent.risk_shaping < 0) TableReader(source, "agent").fail("risk_shaping", "must be >= 0");
  if (c.agent.risk_shaping > 0 && c.shield.mode == safety::ShieldMode::kOff)
    throw InputError(source + ": [agent] risk_shaping > 0 needs a [shield] (its predictor gives the risk)");
  if (c.agent.dqn.margin_weight < 0) TableReader(source, "agent").fail("margin_weight", "must be >= 0");
  if (c.agent.dqn.margin_weight > 0 && !c.agent.exploration.expert)
    throw InputError(source + ": [agent] margin_weight > 0 needs exploration = \"expert\" (the margin loss acts on the expert's transitions)");
  if (c.agent.batch_size > c.agent.buffer_size)
    throw InputError(source + ": [agent] batch_size (" + std::to_string(c.agent.batch_size) +
                     ") must not exceed buffer_size (" + std::to_string(c.agent.buffer_size) + ")");
  check_env(c, source);
  check_algorithm(root, c, source);
  return c;
}

void check_total_timesteps(const TrainConfig& c, const std::string& source) {
  if (c.algorithm.name == AlgorithmName::kPpo && c.run.total_timesteps % c.run.n_envs != 0)
    TableReader(source, "run").fail("total_timesteps", "PPO steps every env each round: must be a multiple of n_envs (" +
                                                           std::to_string(c.run.n_envs) + "), got " +
                                                           std::to_string(c.run.total_timesteps));
}

TrainConfig load_train_config(const std::string& path, const std::vector<std::string>& sets) {
  return parse_train_config(read_file(path), path, sets);
}

TrainConfig load_run_config(const std::string& run_dir) {
  const std::string path = run_dir + "/config.toml";
  if (!std::filesystem::exists(path)) throw InputError(run_dir + ": not a run directory (no config.toml)");
  return load_train_config(path, {});
}

safety::ShieldOptions offline_shield_options(const TrainConfig* run, const std::string& predictor, double threshold) {
  safety::ShieldOptions options = run ? run->shield : safety::ShieldOptions{};
  options.mode = safety::ShieldMode::kAll;
  if (!predictor.empty()) {
    options.predictor = predictor;
    options.predictor_kind = safety::predictor_file_kind(predictor);  // whatever the named file holds
  }
  if (options.predictor.empty())
    throw InputError("--shield all needs --predictor FILE (sarad fit-predictor writes one; the run names none)");
  options.llm_predictor = false;  // offline: the predictor file
  if (threshold >= 0) options.threshold = threshold;
  return options;
}

llm::Settings load_llm_settings(const std::string& path, const std::vector<std::string>& sets) {
  toml::table root = parse_toml(read_file(path), path);
  for (const std::string& s : sets) {
    if (s.rfind("llm.", 0) == 0) apply_set(&root, s);
  }
  const auto* table = root["llm"].as_table();
  if (table == nullptr) throw InputError(path + ": no [llm] table");
  for (const auto& [key, _] : root) {
    if (key.str() != "llm") throw InputError(path + ": [" + std::string(key.str()) + "]: an LLM config holds only [llm]");
  }
  llm::Settings s;
  read_table(*table, TableReader(path, "llm"), llm::settings_keys(), &s, refused_llm_keys());
  if (s.model.empty()) throw InputError(path + ": [llm] model: not set");
  return s;
}

void use_llm(TrainConfig* config, const std::string& llm_config_path, const std::vector<std::string>& sets) {
  config->llm = load_llm_settings(llm_config_path, sets);
  config->expert.kind = ExpertKind::kLlm;
}

TrainConfig resolve_train_request(const TrainRequest& request) {
  std::vector<std::string> sets = request.sets;
  if (request.steps > 0) sets.push_back("run.total_timesteps=" + std::to_string(request.steps));
  if (request.seed >= 0) sets.push_back("run.seed=" + std::to_string(request.seed));
  TrainConfig config = request.config_path.empty() ? parse_train_config("", "(defaults)", sets)
                                                   : load_train_config(request.config_path, sets);
  if (!request.llm.empty()) {
    use_llm(&config, request.llm, sets);
    if (!config.agent.exploration.expert)
      throw InputError("--llm " + request.llm + ": the config's exploration is not \"expert\" (e.g. configs/expert-d.toml)");
    if (variant_of(request.config_path) == "sarad-dlh" && config.shield.mode != safety::ShieldMode::kOff &&
        !config.llm.predictor_model.empty())
      config.shield.llm_predictor = true;
  }
  return config;
}

std::string variant_of(const std::string& config_path) {
  return config_path.empty() ? "dqn" : std::filesystem::path(config_path).stem().string();
}

VariantName variant_name(const std::string& variant, const TrainConfig& config) {
  if (variant != "sarad-dlh" || config.shield.mode == safety::ShieldMode::kOff || config.shield.llm_predictor)
    return {variant, ""};
  const bool neural = config.shield.predictor_kind == safety::PredictorKind::kNeural;
  const std::string name = neural ? "sarad-dnh" : "sarad-dgh";
  return {name, "sarad-dlh without an LLM predictor: the " + std::string(safety::predictor_kind_name(config.shield.predictor_kind)) +
                    " predictor screens, so the run is " + name +
                    " (--llm FILE naming a predictor_model asks the LLM predictor)"};
}

const std::vector<std::string>& keys_resume_may_change() {
  static const std::vector<std::string> keys = [] {
    std::vector<std::string> out;
    for (const ConfigKeyInfo& k : config_keys()) {
      if (k.resume_may_change) out.push_back(k.table + "." + k.key);
    }
    return out;
  }();
  return keys;
}

std::vector<std::string> changed_config_keys(const std::string& before, const std::string& now) {
  std::vector<std::pair<std::string, const toml::node*>> old_leaves, new_leaves;
  const toml::table old_root = parse_toml(before, "(the checkpoint's config)"), new_root = parse_toml(now, "(the config)");
  flatten(old_root, "", &old_leaves);
  flatten(new_root, "", &new_leaves);
  const auto find = [](const std::vector<std::pair<std::string, const toml::node*>>& leaves, const std::string& name) {
    const auto it = std::find_if(leaves.begin(), leaves.end(), [&](const auto& leaf) { return leaf.first == name; });
    return it == leaves.end() ? nullptr : it->second;
  };
  const std::vector<std::string>& may_change = keys_resume_may_change();
  std::vector<std::string> changed;
  const auto compare = [&](const std::string& name, const toml::node* was, const toml::node* is) {
    if (std::find(may_change.begin(), may_change.end(), name) != may_change.end()) return;
    if (was && is && same_value(*was, *is)) return;
    changed.push_back(name + " (" + (was ? toml_text(*was) : "unset") + " -> " + (is ? toml_text(*is) : "unset") + ")");
  };
  for (const auto& [name, node] : old_leaves) compare(name, node, find(new_leaves, name));
  // a key the checkpoint's config lacks and that holds its default now was
  // added to sarad since: the run learned with that default
  const auto is_default = [](const std::string& name, const toml::node& node) {
    for (const ConfigKeyInfo& k : config_keys())
      if (k.table + "." + k.key == name) return !k.default_toml.empty() && k.default_toml == toml_text(node);
    return false;
  };
  for (const auto& [name, node] : new_leaves) {
    if (!find(old_leaves, name) && !is_default(name, *node)) compare(name, nullptr, node);
  }
  return changed;
}

std::string to_toml(const TrainConfig& c) {
  toml::table env;
  env.insert("preset", c.env_preset);
  const json resolved_env = json::parse(sim::config_to_json(c.env));
  for (const auto& [key, value] : resolved_env.items()) insert_json(&env, key, value);
  toml::table root{{"env", env},
                   {"expert", write_table(c.expert, expert_keys())},
                   {"memory", write_table(c.memory, memory_keys())},
                   {"shield", write_table(c.shield, safety::shield_keys())},
                   {"run", write_table(c.run, run_keys())}};
  if (c.expert.kind == ExpertKind::kLlm || c.shield.llm_predictor || c.memory.embedder == EmbedderKind::kOpenai)
    root.insert("llm", write_table(c.llm, llm::settings_keys()));
  // the learner's own table: [agent] for DQN (so its file reads as before PPO), [algorithm] for PPO
  if (c.algorithm.name == AlgorithmName::kPpo) {
    root.insert("algorithm", write_table(c.algorithm, algorithm_keys()));
  } else if (c.algorithm.name == AlgorithmName::kDagger) {
    toml::table algorithm{{"name", algorithm_name(c.algorithm.name)}};
    root.insert("algorithm", algorithm);
    root.insert("dagger", write_table(c.algorithm.dagger, rl::dagger_keys()));
  } else {
    root.insert("agent", write_table(c.agent, agent_keys()));
  }
  std::ostringstream out;
  out << "# sarad run configuration, fully resolved (every default written out)\n"
      << toml::toml_formatter(root, toml::toml_formatter::default_flags | toml::format_flags::relaxed_float_precision)
      << "\n";
  return out.str();
}

}  // namespace sarad::train
