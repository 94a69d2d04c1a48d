#include "train/config.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <toml++/toml.h>
#include <type_traits>

#include "base/error.h"
#include "base/files.h"
#include "base/suggest.h"
#include "safety/predictor.h"

namespace sarad::train {
namespace {

using nlohmann::json;

json to_json(const toml::node& node) {
  if (const auto* t = node.as_table()) {
    json out = json::object();
    for (const auto& [key, value] : *t) out[std::string(key.str())] = to_json(value);
    return out;
  }
  if (const auto* a = node.as_array()) {
    json out = json::array();
    for (const auto& value : *a) out.push_back(to_json(value));
    return out;
  }
  if (const auto* v = node.as_integer()) return v->get();
  if (const auto* v = node.as_floating_point()) return v->get();
  if (const auto* v = node.as_boolean()) return v->get();
  if (const auto* v = node.as_string()) return v->get();
  throw InputError("unsupported TOML value (dates are not config values)");
}

void insert_json(toml::table* table, const std::string& key, const json& value);

toml::array to_toml_array(const json& value) {
  toml::array out;
  for (const auto& e : value) {
    if (e.is_number_integer()) out.push_back(e.get<int64_t>());
    else if (e.is_number()) out.push_back(e.get<double>());
    else if (e.is_boolean()) out.push_back(e.get<bool>());
    else out.push_back(e.get<std::string>());
  }
  return out;
}

void insert_json(toml::table* table, const std::string& key, const json& value) {
  if (value.is_object()) {
    toml::table sub;
    for (const auto& [k, v] : value.items()) insert_json(&sub, k, v);
    table->insert_or_assign(key, std::move(sub));
  } else if (value.is_array()) {
    table->insert_or_assign(key, to_toml_array(value));
  } else if (value.is_number_integer()) {
    table->insert_or_assign(key, value.get<int64_t>());
  } else if (value.is_number()) {
    table->insert_or_assign(key, value.get<double>());
  } else if (value.is_boolean()) {
    table->insert_or_assign(key, value.get<bool>());
  } else if (value.is_string()) {
    table->insert_or_assign(key, value.get<std::string>());
  }
  // null (e.g. initial_lane_id = None) has no TOML form: the key is omitted
}

// Typed access to one table's values, naming "source: [table] key" in errors.
class TableReader {
 public:
  TableReader(std::string source, std::string table) : source_(std::move(source)), table_(std::move(table)) {}
  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw InputError(source_ + ": [" + table_ + "] " + key + ": " + what);
  }
  double number(const std::string& key, const toml::node& n) const {
    if (const auto* v = n.as_floating_point()) return v->get();
    if (const auto* v = n.as_integer()) return static_cast<double>(v->get());
    fail(key, "expected a number");
  }
  double positive(const std::string& key, const toml::node& n) const {
    const double x = number(key, n);
    if (!(x > 0) || !std::isfinite(x)) fail(key, "must be > 0, got " + std::to_string(x));
    return x;
  }
  double unit(const std::string& key, const toml::node& n) const {
    const double x = number(key, n);
    if (!(x >= 0 && x <= 1)) fail(key, "must be in [0, 1], got " + std::to_string(x));
    return x;
  }
  int64_t integer(const std::string& key, const toml::node& n, int64_t lo, int64_t hi) const {
    const auto* v = n.as_integer();
    if (v == nullptr) fail(key, "expected an integer");
    if (v->get() < lo || v->get() > hi)
      fail(key, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + std::to_string(v->get()));
    return v->get();
  }
  bool boolean(const std::string& key, const toml::node& n) const {
    const auto* v = n.as_boolean();
    if (v == nullptr) fail(key, "expected true or false");
    return v->get();
  }
  // A string among `allowed` (any string when empty).
  std::string choice(const std::string& key, const toml::node& n, const std::vector<std::string>& allowed) const {
    const auto* v = n.as_string();
    if (v == nullptr) fail(key, allowed.empty() ? "expected a string" : "expected " + quoted(allowed));
    if (allowed.empty() || std::find(allowed.begin(), allowed.end(), v->get()) != allowed.end()) return v->get();
    fail(key, "expected " + quoted(allowed) + ", got \"" + v->get() + "\"");
  }
  static std::string quoted(const std::vector<std::string>& names) {
    std::string out;
    for (size_t i = 0; i < names.size(); ++i)
      out += std::string(i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + "\"" + names[i] + "\"";
    return out;
  }

 private:
  std::string source_, table_;
};

// One declared key of a config table: its name, how it is read (checked)
// and written, a valid non-default example (tests) and its one-line doc
// (the README's tables). Each table below is the one place a key is declared.
template <typename Section>
struct Key {
  std::string name;
  std::string example;  // TOML value text
  std::string doc;
  std::function<void(Section&, const toml::node&, const TableReader&)> read;
  std::function<void(const Section&, toml::table*)> write;  // an unset optional writes nothing
};

enum class Range { kAny, kPositive, kUnit };

template <typename Section, typename Field>
Key<Section> real(std::string name, Field field, Range range, std::string example, std::string doc) {
  return {name, std::move(example), std::move(doc),
          [=](Section& s, const toml::node& n, const TableReader& r) {
            field(s) = range == Range::kUnit ? r.unit(name, n) : range == Range::kPositive ? r.positive(name, n) : r.number(name, n);
          },
          [=](const Section& s, toml::table* t) { t->insert(name, field(s)); }};
}

template <typename Section, typename Field>
Key<Section> whole(std::string name, Field field, int64_t lo, int64_t hi, std::string example, std::string doc) {
  return {name, std::move(example), std::move(doc),
          [=](Section& s, const toml::node& n, const TableReader& r) {
            using Value = std::remove_reference_t<decltype(field(s))>;
            field(s) = static_cast<Value>(r.integer(name, n, lo, hi));
          },
          [=](const Section& s, toml::table* t) { t->insert(name, static_cast<int64_t>(field(s))); }};
}

template <typename Section, typename Field>
Key<Section> flag(std::string name, Field field, std::string doc) {
  return {name, "", std::move(doc),  // the example is the default flipped
          [=](Section& s, const toml::node& n, const TableReader& r) { field(s) = r.boolean(name, n); },
          [=](const Section& s, toml::table* t) { t->insert(name, field(s)); }};
}

template <typename Section, typename Field>
Key<Section> text(std::string name, Field field, std::vector<std::string> allowed, std::string example, std::string doc) {
  return {name, std::move(example), std::move(doc),
          [=](Section& s, const toml::node& n, const TableReader& r) { field(s) = r.choice(name, n, allowed); },
          [=](const Section& s, toml::table* t) { t->insert(name, field(s)); }};
}

// A mode: one of `names`, each an enum value's TOML spelling.
template <typename Section, typename Field, typename Enum>
Key<Section> named(std::string name, Field field, std::vector<std::pair<std::string, Enum>> names, std::string example,
                   std::string doc) {
  std::vector<std::string> allowed;
  for (const auto& entry : names) allowed.push_back(entry.first);
  return {name, std::move(example), std::move(doc),
          [=](Section& s, const toml::node& n, const TableReader& r) {
            const std::string chosen = r.choice(name, n, allowed);
            for (const auto& [text, value] : names) {
              if (text == chosen) field(s) = value;
            }
          },
          [=](const Section& s, toml::table* t) {
            for (const auto& [text, value] : names) {
              if (value == field(s)) t->insert(name, text);
            }
          }};
}

// A non-empty list of layer widths.
template <typename Section, typename Field>
Key<Section> widths(std::string name, Field field, std::string example, std::string doc) {
  return {name, std::move(example), std::move(doc),
          [=](Section& s, const toml::node& n, const TableReader& r) {
            const auto* arr = n.as_array();
            if (arr == nullptr || arr->empty()) r.fail(name, "expected a list of layer widths, e.g. [256, 256]");
            field(s).clear();
            for (const auto& e : *arr) field(s).push_back(static_cast<int>(r.integer(name, e, 1, 1 << 16)));
          },
          [=](const Section& s, toml::table* t) {
            toml::array arch;
            for (int w : field(s)) arch.push_back(w);
            t->insert(name, arch);
          }};
}

constexpr int64_t kMaxInt = 1 << 30;
constexpr int64_t kMaxSteps = int64_t{1} << 40;

const std::vector<Key<AgentConfig>>& agent_keys() {
  using A = AgentConfig;
  static const std::vector<Key<A>> keys = {
      real<A>("learning_rate", [](auto& a) -> auto& { return a.dqn.learning_rate; }, Range::kPositive, "5e-4", "Adam's learning rate of the Q-network"),
      real<A>("gamma", [](auto& a) -> auto& { return a.dqn.gamma; }, Range::kUnit, "0.99", "discount"),
      real<A>("max_grad_norm", [](auto& a) -> auto& { return a.dqn.max_grad_norm; }, Range::kPositive, "5.0", "gradient-norm clip"),
      flag<A>("double_q", [](auto& a) -> auto& { return a.dqn.double_q; }, "Double DQN targets"),
      flag<A>("dueling", [](auto& a) -> auto& { return a.dqn.dueling; }, "a dueling head: Q = V(s) + A(s, a) - mean_a A(s, a)"),
      whole<A>("n_step", [](auto& a) -> auto& { return a.n_step; }, 1, 10, "3", "n-step targets: rewards summed over n env steps, bootstrapped gamma^n on"),
      flag<A>("prioritized_replay", [](auto& a) -> auto& { return a.prioritized_replay; }, "draw transitions in proportion to their TD error (Schaul et al.), importance-weighted"),
      real<A>("priority_alpha", [](auto& a) -> auto& { return a.priority.alpha; }, Range::kUnit, "0.7", "prioritized replay: how much priorities count (0: uniform)"),
      real<A>("priority_beta0", [](auto& a) -> auto& { return a.priority.beta0; }, Range::kUnit, "0.5", "prioritized replay: importance-weight exponent at the start, annealed to 1"),
      real<A>("margin_weight", [](auto& a) -> auto& { return a.dqn.margin_weight; }, Range::kAny, "1.0", "DQfD's large-margin loss on expert transitions, this weight (0: off)"),
      real<A>("risk_shaping", [](auto& a) -> auto& { return a.risk_shaping; }, Range::kAny, "0.5",
              "potential-based shaping: Phi(s) = -this * min_a P(collision | s, a) by the shield's predictor (0: off)"),
      real<A>("expert_margin", [](auto& a) -> auto& { return a.dqn.margin; }, Range::kPositive, "0.5", "the margin by which the expert's action must lead the others' Q"),
      widths<A>("net_arch", [](auto& a) -> auto& { return a.dqn.net_arch; }, "[128, 64]", "hidden layer widths of the Q-network (ReLU)"),
      whole<A>("buffer_size", [](auto& a) -> auto& { return a.buffer_size; }, 1, kMaxInt, "20000", "replay capacity [transitions]"),
      whole<A>("learning_starts", [](auto& a) -> auto& { return a.learning_starts; }, 0, kMaxInt, "500", "env steps of exploration only before learning"),
      whole<A>("batch_size", [](auto& a) -> auto& { return a.batch_size; }, 1, 1 << 16, "64", "transitions per gradient step"),
      whole<A>("train_freq", [](auto& a) -> auto& { return a.train_freq; }, 1, kMaxInt, "2",
               "rounds between gradient phases (a round steps each of run.n_envs envs once: SB3's train_freq in steps)"),
      whole<A>("gradient_steps", [](auto& a) -> auto& { return a.gradient_steps; }, -1, 1024, "-1",
               "gradient steps per phase (-1: as many as the phase's env steps, train_freq * n_envs)"),
      whole<A>("target_update_interval", [](auto& a) -> auto& { return a.target_update_interval; }, 1, kMaxInt, "100",
               "env steps between hard target updates (every max(this / n_envs, 1) rounds)"),
      real<A>("exploration_fraction", [](auto& a) -> auto& { return a.exploration.fraction; }, Range::kUnit, "0.2", "share of the run over which epsilon decays"),
      real<A>("exploration_initial_eps", [](auto& a) -> auto& { return a.exploration.initial_eps; }, Range::kUnit, "0.9", "epsilon at the start"),
      real<A>("exploration_final_eps", [](auto& a) -> auto& { return a.exploration.final_eps; }, Range::kUnit, "0.1", "epsilon after the decay"),
      {"exploration", "'expert'", "\"random\": epsilon-greedy; \"expert\": with probability epsilon the expert decides",
       [](A& a, const toml::node& n, const TableReader& r) { a.exploration.expert = r.choice("exploration", n, {"random", "expert"}) == "expert"; },
       [](const A& a, toml::table* t) { t->insert("exploration", a.exploration.expert ? "expert" : "random"); }},
      {"expert_final_eps", "0.01", "the expert's share decays to this floor instead (the rest of epsilon stays random); unset: all of epsilon",
       [](A& a, const toml::node& n, const TableReader& r) { a.exploration.expert_final_eps = r.unit("expert_final_eps", n); },
       [](const A& a, toml::table* t) {
         if (a.exploration.expert_final_eps) t->insert("expert_final_eps", *a.exploration.expert_final_eps);
       }},
      flag<A>("discriminator", [](auto& a) -> auto& { return a.discriminator; }, "the attention discriminator's imitation reward (needs exploration = \"expert\")"),
      real<A>("beta", [](auto& a) -> auto& { return a.beta; }, Range::kAny, "0.5", "weight of the imitation reward"),
      real<A>("eta", [](auto& a) -> auto& { return a.discriminator_options.eta; }, Range::kPositive, "1e-6", "keeps -log(1 - D + eta) finite"),
      real<A>("discriminator_lr", [](auto& a) -> auto& { return a.discriminator_options.learning_rate; }, Range::kPositive, "3e-4", "Adam's learning rate of the discriminator"),
  };
  return keys;
}

// [algorithm]: the learner's name, and PPO's keys (stable-baselines3's
// names and defaults, rl/ppo.h).
const std::vector<Key<AlgorithmConfig>>& algorithm_keys() {
  using G = AlgorithmConfig;
  static const std::vector<Key<G>> keys = {
      {"name", "'ppo'", "the learner: \"dqn\" (the paper's, configured by [agent]) or \"ppo\" (configured by the keys below)",
       [](G& g, const toml::node& n, const TableReader& r) {
         g.name = r.choice("name", n, {"dqn", "ppo"}) == "ppo" ? AlgorithmName::kPpo : AlgorithmName::kDqn;
       },
       [](const G& g, toml::table* t) { t->insert("name", algorithm_name(g.name)); }},
      whole<G>("n_steps", [](auto& g) -> auto& { return g.ppo.n_steps; }, 1, kMaxInt, "128", "PPO: rounds per rollout (env steps per env between updates)"),
      whole<G>("batch_size", [](auto& g) -> auto& { return g.ppo.batch_size; }, 1, kMaxInt, "32", "PPO: minibatch rows; must divide n_steps * n_envs"),
      whole<G>("n_epochs", [](auto& g) -> auto& { return g.ppo.n_epochs; }, 1, 1024, "4", "PPO: passes over each rollout"),
      real<G>("gamma", [](auto& g) -> auto& { return g.ppo.gamma; }, Range::kUnit, "0.9", "PPO: discount"),
      real<G>("gae_lambda", [](auto& g) -> auto& { return g.ppo.gae_lambda; }, Range::kUnit, "0.9", "PPO: GAE's lambda"),
      real<G>("clip_range", [](auto& g) -> auto& { return g.ppo.clip_range; }, Range::kPositive, "0.1", "PPO: the probability ratio is clipped to 1 +- this"),
      {"clip_range_vf", "0.2", "PPO: the value prediction stays within this of the rollout's [reward units]; unset: no value clipping",
       [](G& g, const toml::node& n, const TableReader& r) { g.ppo.clip_range_vf = r.positive("clip_range_vf", n); },
       [](const G& g, toml::table* t) {
         if (g.ppo.clip_range_vf) t->insert("clip_range_vf", *g.ppo.clip_range_vf);
       }},
      real<G>("ent_coef", [](auto& g) -> auto& { return g.ppo.ent_coef; }, Range::kAny, "0.01", "PPO: weight of the entropy bonus"),
      real<G>("vf_coef", [](auto& g) -> auto& { return g.ppo.vf_coef; }, Range::kAny, "1.0", "PPO: weight of the value loss"),
      real<G>("max_grad_norm", [](auto& g) -> auto& { return g.ppo.max_grad_norm; }, Range::kPositive, "1.0", "PPO: gradient-norm clip"),
      real<G>("learning_rate", [](auto& g) -> auto& { return g.ppo.learning_rate; }, Range::kPositive, "5e-4", "PPO: Adam's learning rate (at the start with the linear schedule)"),
      {"learning_rate_schedule", "'linear'", "PPO: \"constant\", or \"linear\": falls to 0 over run.total_timesteps (SB3's progress_remaining)",
       [](G& g, const toml::node& n, const TableReader& r) {
         g.ppo.linear_schedule = r.choice("learning_rate_schedule", n, {"constant", "linear"}) == "linear";
       },
       [](const G& g, toml::table* t) { t->insert("learning_rate_schedule", g.ppo.linear_schedule ? "linear" : "constant"); }},
      flag<G>("normalize_advantage", [](auto& g) -> auto& { return g.ppo.normalize_advantage; }, "PPO: advantages normalized per minibatch"),
      widths<G>("net_arch", [](auto& g) -> auto& { return g.ppo.net_arch; }, "[256, 256]", "PPO: hidden layer widths (tanh) of the policy and of the value network"),
      flag<G>("shared_network", [](auto& g) -> auto& { return g.ppo.shared_network; }, "PPO: one net_arch trunk under the policy and value heads (false: two networks)"),
  };
  return keys;
}

const std::vector<Key<ExpertConfig>>& expert_keys() {
  using E = ExpertConfig;
  static const std::vector<Key<E>> keys = {
      named<E>("kind", [](auto& e) -> auto& { return e.kind; }, std::vector<std::pair<std::string, ExpertKind>>{{"rule", ExpertKind::kRule}, {"llm", ExpertKind::kLlm}}, "'llm'", "\"rule\": the embedded rule expert; \"llm\": the [llm] model (the rule expert is its fallback)"),
      flag<E>("reask", [](auto& e) -> auto& { return e.reask; }, "LLM: one bounded re-ask after an unusable answer"),
      real<E>("time_gap", [](auto& e) -> auto& { return e.rule.time_gap; }, Range::kPositive, "2.0", "rule: headway kept to the leader [s]"),
      real<E>("min_gap", [](auto& e) -> auto& { return e.rule.min_gap; }, Range::kPositive, "12.5", "rule: bumper gap never to go below [m]"),
      real<E>("ttc_brake", [](auto& e) -> auto& { return e.rule.ttc_brake; }, Range::kPositive, "4.0", "rule: slow down below this time to collision [s]"),
      real<E>("side_gap_ahead", [](auto& e) -> auto& { return e.rule.side_gap_ahead; }, Range::kPositive, "20.0", "rule: free space needed ahead in the target lane [m]"),
      real<E>("side_gap_behind", [](auto& e) -> auto& { return e.rule.side_gap_behind; }, Range::kPositive, "12.0", "rule: free space needed behind in the target lane [m]"),
      real<E>("side_ttc_behind", [](auto& e) -> auto& { return e.rule.side_ttc_behind; }, Range::kPositive, "4.0", "rule: the target lane's follower must not close faster [s]"),
      real<E>("overtake_gain", [](auto& e) -> auto& { return e.rule.overtake_gain; }, Range::kAny, "2.0", "rule: a side lane must be this much faster to overtake [m/s]"),
      flag<E>("return_right", [](auto& e) -> auto& { return e.rule.return_right; }, "rule: move back right when that lane is as good"),
      whole<E>("lookahead_steps", [](auto& e) -> auto& { return e.rule.lookahead_steps; }, 0, 10, "0", "rule: policy steps simulated to check a proposal (0: the rules alone)"),
      whole<E>("reflect_depth", [](auto& e) -> auto& { return e.rule.reflect_depth; }, 1, 4, "2", "rule: policy steps a reflection searches back from a crash"),
      whole<E>("reflect_horizon", [](auto& e) -> auto& { return e.rule.reflect_horizon; }, 0, 10, "3", "rule: steps after the crash step that must stay clean"),
  };
  return keys;
}

const std::vector<Key<llm::Settings>>& llm_keys() {
  using L = llm::Settings;
  static const std::vector<Key<L>> keys = {
      text<L>("base_url", [](auto& s) -> auto& { return s.base_url; }, {}, "'http://127.0.0.1:8000/v1'", "the server up to /v1"),
      text<L>("model", [](auto& s) -> auto& { return s.model; }, {}, "'qwen-plus'", "the model name"),
      text<L>("api_key_env", [](auto& s) -> auto& { return s.api_key_env; }, {}, "'DASHSCOPE_API_KEY'", "the *name* of the variable holding the key; the key is never logged or written (an api_key key is refused)"),
      real<L>("temperature", [](auto& s) -> auto& { return s.temperature; }, Range::kAny, "0.7", "sampling temperature"),
      whole<L>("max_tokens", [](auto& s) -> auto& { return s.max_tokens; }, 1, 1 << 20, "256", "tokens per decision's answer"),
      whole<L>("reflection_max_tokens", [](auto& s) -> auto& { return s.reflection_max_tokens; }, 1, 1 << 20, "512", "tokens per collision reflection"),
      {"seed", "7", "sampling seed sent with every request; unset: none",
       [](L& s, const toml::node& n, const TableReader& r) { s.seed = r.integer("seed", n, 0, kMaxSteps); },
       [](const L& s, toml::table* t) {
         if (s.seed) t->insert("seed", *s.seed);
       }},
      {"extra_body", "{ enable_thinking = false }", "fields merged into every request body",
       [](L& s, const toml::node& n, const TableReader& r) {
         if (!n.is_table()) r.fail("extra_body", "expected a table, e.g. extra_body = { enable_thinking = false }");
         s.extra_body_json = to_json(n).dump();
       },
       [](const L& s, toml::table* t) {
         toml::table extra;
         const json body = json::parse(s.extra_body_json);  // outlives the loop over its items
         for (const auto& [k, v] : body.items()) insert_json(&extra, k, v);
         t->insert("extra_body", std::move(extra));
       }},
      real<L>("connect_timeout_s", [](auto& s) -> auto& { return s.connect_timeout_s; }, Range::kPositive, "2.0", "per attempt [s]"),
      real<L>("read_timeout_s", [](auto& s) -> auto& { return s.read_timeout_s; }, Range::kPositive, "60.0", "per attempt, a decision's deadline [s]"),
      whole<L>("max_retries", [](auto& s) -> auto& { return s.max_retries; }, 0, 20, "5", "retries of connection errors, timeouts, 5xx/408/409 and throttling 429s"),
      real<L>("backoff_initial_s", [](auto& s) -> auto& { return s.backoff_initial_s; }, Range::kPositive, "1.0", "first retry delay, doubling with jitter [s]; Retry-After honoured"),
      real<L>("backoff_max_s", [](auto& s) -> auto& { return s.backoff_max_s; }, Range::kPositive, "16.0", "longest retry delay [s]"),
      whole<L>("max_in_flight", [](auto& s) -> auto& { return s.max_in_flight; }, 1, 256, "8", "requests at once, each on its own persistent connection"),
      {"cache", "'read-only'", "SQLite response cache of answers that parsed: \"read-write\", \"read-only\" (a miss is a failure) or \"off\"",
       [](L& s, const toml::node& n, const TableReader& r) {
         const std::string mode = r.choice("cache", n, {"read-write", "read-only", "off"});
         s.cache_mode = mode == "read-write" ? llm::CacheMode::kReadWrite : mode == "read-only" ? llm::CacheMode::kReadOnly : llm::CacheMode::kOff;
       },
       [](const L& s, toml::table* t) { t->insert("cache", llm::cache_mode_name(s.cache_mode)); }},
      text<L>("cache_path", [](auto& s) -> auto& { return s.cache_path; }, {}, "'cache.sqlite'", "the cache file, keyed by SHA-256 of (base_url, endpoint, body)"),
      flag<L>("decision_log", [](auto& s) -> auto& { return s.decision_log; }, "decisions.jsonl: per decision step, env, action, source, parse mode, fallback reason, re-ask, prompt hash, latency"),
      text<L>("predictor_model", [](auto& s) -> auto& { return s.predictor_model; }, {}, "'collision-lora'", "the yes/no collision model of the llm predictor"),
      text<L>("predictor_endpoint", [](auto& s) -> auto& { return s.predictor_endpoint; }, {"chat", "completions"}, "'completions'",
              "how the llm predictor asks: \"chat\" (system and user messages) or \"completions\" (one prompt ending in \"Answer:\", for pretrained models)"),
      text<L>("response_format", [](auto& s) -> auto& { return s.response_format; }, {"off", "json_schema", "json_object"}, "'json_schema'",
              "structured answers, the action an enum of the available ids: \"json_schema\" (OpenAI, vLLM), \"json_object\" (llama-cpp-python); \"off\": free text, parsed"),
      text<L>("system_role", [](auto& s) -> auto& { return s.system_role; }, {"system", "user"}, "'user'",
              "\"system\": system messages as they are; \"user\": at the head of the first user message (models without a system role, e.g. Gemma)"),
  };
  return keys;
}

const std::vector<Key<MemoryConfig>>& memory_keys() {
  using M = MemoryConfig;
  static const std::vector<Key<M>> keys = {
      named<M>("retrieval", [](auto& m) -> auto& { return m.retrieval; }, std::vector<std::pair<std::string, Retrieval>>{{"none", Retrieval::kNone}, {"hnsw-mmr", Retrieval::kHnswMmr}}, "'hnsw-mmr'", "\"hnsw-mmr\": retrieve and write; \"none\""),
      text<M>("memory_path", [](auto& m) -> auto& { return m.memory_path; }, {}, "'runs/shared.sqlite'", "the memory file, shared across runs (relative to the working directory)"),
      named<M>("embedder", [](auto& m) -> auto& { return m.embedder; }, std::vector<std::pair<std::string, EmbedderKind>>{{"scene", EmbedderKind::kScene}, {"openai", EmbedderKind::kOpenai}}, "'openai'", "\"scene\" (embedded) or \"openai\" (the [llm] server's /embeddings)"),
      text<M>("embedding_model", [](auto& m) -> auto& { return m.embedding_model; }, {}, "'text-embedding-v3'", "the openai embedder's model"),
      whole<M>("embedding_dimensions", [](auto& m) -> auto& { return m.embedding_dimensions; }, 1, 1 << 16, "1024", "the openai embedder's dimensions"),
      whole<M>("embedding_batch", [](auto& m) -> auto& { return m.embedding_batch; }, 1, 2048, "10", "texts per /embeddings request"),
      whole<M>("k", [](auto& m) -> auto& { return m.retrieval_options.k; }, 0, 64, "4", "entries retrieved per decision"),
      whole<M>("fetch_k", [](auto& m) -> auto& { return m.retrieval_options.fetch_k; }, 1, 4096, "40", "HNSW candidates MMR selects from (at least k)"),
      real<M>("lambda", [](auto& m) -> auto& { return m.retrieval_options.lambda; }, Range::kUnit, "0.7", "MMR's trade-off of relevance and diversity"),
      real<M>("memory_write_prob", [](auto& m) -> auto& { return m.memory_write_prob; }, Range::kUnit, "0.3", "chance a collision-free expert step is kept"),
      real<M>("memory_override_distance", [](auto& m) -> auto& { return m.memory_override_distance; }, Range::kUnit, "0.05", "rule expert: cosine distance within which a reflection decides"),
  };
  return keys;
}

const std::vector<Key<safety::ShieldOptions>>& shield_keys() {
  using S = safety::ShieldOptions;
  static const std::vector<Key<S>> keys = {
      {"mode", "'all'", "which actions it screens: \"off\", \"expert\" or \"all\"",
       [](S& o, const toml::node& n, const TableReader& r) {
         o.mode = safety::parse_shield_mode(r.choice("mode", n, {"off", "expert", "all"}));
       },
       [](const S& o, toml::table* t) { t->insert("mode", safety::shield_mode_name(o.mode)); }},
      text<S>("predictor", [](auto& o) -> auto& { return o.predictor; }, {}, "'models/neural.bin'", "the predictor file (sarad fit-predictor writes one)"),
      text<S>("predictor_kind", [](auto& o) -> auto& { return o.predictor_kind; }, {"gbdt-lr", "neural"}, "'neural'", "what the predictor file holds (sarad experiment fits this kind)"),
      flag<S>("llm_predictor", [](auto& o) -> auto& { return o.llm_predictor; }, "ask the [llm] predictor_model, the file as its fallback"),
      {"threshold", "'validated'", "P(collision) above which an action is replaced, or \"validated\": the predictor file's own (5 % FPR on its validation split)",
       [](S& o, const toml::node& n, const TableReader& r) {
         const auto* v = n.as_string();
         if (v != nullptr && v->get() != "validated")
           r.fail("threshold", "expected a number in [0, 1] or \"validated\" (the predictor file's own)");
         o.validated_threshold = v != nullptr;
         if (v == nullptr) o.threshold = r.unit("threshold", n);
       },
       [](const S& o, toml::table* t) {
         if (o.validated_threshold) {
           t->insert("threshold", "validated");
         } else {
           t->insert("threshold", o.threshold);
         }
       }},
      real<S>("high_risk_threshold", [](auto& o) -> auto& { return o.high_risk_threshold; }, Range::kUnit, "0.95", "above it the fallback is emergency braking"),
      flag<S>("calibrated", [](auto& o) -> auto& { return o.calibrated; }, "compare calibrated probabilities (the dataset's base rate)"),
      real<S>("reaction_time", [](auto& o) -> auto& { return o.reaction_time; }, Range::kAny, "0.8", "RSS: the ego's reaction time [s]"),
      real<S>("ego_brake", [](auto& o) -> auto& { return o.ego_brake; }, Range::kPositive, "4.0", "RSS: the ego's braking [m/s^2]"),
      real<S>("lead_brake", [](auto& o) -> auto& { return o.lead_brake; }, Range::kPositive, "8.0", "RSS: the leader's braking [m/s^2]"),
      real<S>("min_distance", [](auto& o) -> auto& { return o.min_distance; }, Range::kAny, "3.0", "RSS: the added margin [m]"),
      flag<S>("penalize_proposals", [](auto& o) -> auto& { return o.penalize_proposals; }, "training: a replaced proposal also enters the replay buffer as a terminal transition with penalty_reward"),
      real<S>("penalty_reward", [](auto& o) -> auto& { return o.penalty_reward; }, Range::kAny, "-0.5", "the penalty transition's reward (0: the lowest a real step scores)"),
      real<S>("penalty_share", [](auto& o) -> auto& { return o.penalty_share; }, Range::kUnit, "0.25", "training: share of each batch drawn from the penalty transitions, kept in their own buffer (0: in the replay buffer)"),
      {"threshold_final", "0.9", "training: the threshold anneals to this as the agent's own predicted risk falls below risk_reference; unset: fixed",
       [](S& o, const toml::node& n, const TableReader& r) { o.threshold_final = r.unit("threshold_final", n); },
       [](const S& o, toml::table* t) {
         if (o.threshold_final) t->insert("threshold_final", *o.threshold_final);
       }},
      real<S>("risk_reference", [](auto& o) -> auto& { return o.risk_reference; }, Range::kPositive, "0.2", "annealing: the agent's mean proposal risk at and above which the threshold is `threshold`"),
      whole<S>("risk_window", [](auto& o) -> auto& { return o.risk_window; }, 1, kMaxInt, "500", "annealing: agent proposals its mean risk averages over (exponentially)"),
  };
  return keys;
}

const std::vector<Key<RunConfig>>& run_keys() {
  using R = RunConfig;
  static const std::vector<Key<R>> keys = {
      whole<R>("total_timesteps", [](auto& r) -> auto& { return r.total_timesteps; }, 1, kMaxSteps, "40000", "env steps of the run"),
      whole<R>("seed", [](auto& r) -> auto& { return r.seed; }, 0, kMaxSteps, "3", "the run's seed (env i starts from seed + i)"),
      whole<R>("checkpoint_interval", [](auto& r) -> auto& { return r.checkpoint_interval; }, 1, kMaxSteps, "5000", "env steps between checkpoints"),
      whole<R>("log_interval", [](auto& r) -> auto& { return r.log_interval; }, 1, kMaxSteps, "1000", "env steps between plain progress lines in train.log"),
      whole<R>("torch_threads", [](auto& r) -> auto& { return r.torch_threads; }, 1, 64, "2", "LibTorch intra-op threads per learner"),
      whole<R>("learner_threads", [](auto& r) -> auto& { return r.learner_threads; }, 1, 2, "1", "with the discriminator: train it beside the Q-network (1: in turn)"),
      whole<R>("summary_window", [](auto& r) -> auto& { return r.summary_window; }, 1, kMaxSteps, "40000", "the \"last N steps\" of summary.json (half the run when shorter)"),
      whole<R>("n_envs", [](auto& r) -> auto& { return r.n_envs; }, 1, 256, "4", "envs stepped in lockstep; their expert calls go out together"),
      whole<R>("env_threads", [](auto& r) -> auto& { return r.env_threads; }, 1, 64, "2", "threads stepping the envs (the results do not depend on it)"),
  };
  return keys;
}

// Keys that exist only to be refused, with the reason.
const std::map<std::string, std::string>& refused_llm_keys() {
  static const std::map<std::string, std::string> refused = {
      {"api_key", "keys never go into config files: export the key and name the variable with api_key_env"}};
  return refused;
}

// Reads `t` into `section` by its key table; an unknown key is named with
// the closest declared one.
template <typename Section>
void read_table(const toml::table& t, const TableReader& r, const std::vector<Key<Section>>& keys, Section* section,
                const std::map<std::string, std::string>& refused = {}) {
  std::vector<std::string> names;
  for (const Key<Section>& k : keys) names.push_back(k.name);
  for (const auto& [key, value] : t) {
    const std::string name(key.str());
    if (refused.count(name)) r.fail(name, refused.at(name));
    const auto it = std::find_if(keys.begin(), keys.end(), [&](const Key<Section>& k) { return k.name == name; });
    if (it == keys.end()) r.fail(name, "unknown key" + did_you_mean(name, names));
    it->read(*section, value, r);
  }
}

template <typename Section>
toml::table write_table(const Section& section, const std::vector<Key<Section>>& keys) {
  toml::table t;
  for (const Key<Section>& k : keys) k.write(section, &t);
  return t;
}

// A TOML value as a config file would spell it after `key = ` (tables inline).
std::string toml_text(const toml::node& n) {
  toml::table holder{{"v", n}};
  if (toml::table* t = holder["v"].as_table()) t->is_inline(true);
  std::ostringstream out;
  out << toml::toml_formatter(holder, toml::toml_formatter::default_flags | toml::format_flags::relaxed_float_precision);
  const std::string line = out.str();
  return line.substr(line.find(" = ") + 3);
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
void describe(const std::string& table, const std::vector<Key<Section>>& keys, std::vector<ConfigKeyInfo>* out) {
  const toml::table defaults = write_table(Section{}, keys);
  for (const Key<Section>& k : keys) {
    ConfigKeyInfo info;
    info.table = table;
    info.key = k.name;
    info.default_toml = defaults.contains(k.name) ? toml_text(*defaults.get(k.name)) : "";
    info.example_toml = k.example.empty() ? (info.default_toml == "true" ? "false" : "true") : k.example;
    info.doc = k.doc;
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
// but name, a PPO run no [agent] key and none of DQN's shield levers; PPO's
// rollout splits into whole minibatches.
void check_algorithm(const toml::table& root, const TrainConfig& c, const std::string& source) {
  const TableReader algorithm(source, "algorithm");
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
  const bool ppo = name != nullptr && name->get() == "ppo";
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
    describe("shield", shield_keys(), &out);
    describe("memory", memory_keys(), &out);
    describe("llm", llm_keys(), &out);
    describe("algorithm", algorithm_keys(), &out);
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
    const std::vector<std::string> tables = {"env", "algorithm", "agent", "expert", "llm", "memory", "shield", "run"};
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
  if (const auto* t = root["agent"].as_table()) read_table(*t, TableReader(source, "agent"), agent_keys(), &c.agent);
  if (const auto* t = root["expert"].as_table()) read_table(*t, TableReader(source, "expert"), expert_keys(), &c.expert);
  if (const auto* t = root["run"].as_table()) read_table(*t, TableReader(source, "run"), run_keys(), &c.run);
  if (const auto* t = root["llm"].as_table()) read_table(*t, TableReader(source, "llm"), llm_keys(), &c.llm, refused_llm_keys());
  if (const auto* t = root["shield"].as_table()) read_table(*t, TableReader(source, "shield"), shield_keys(), &c.shield);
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
  read_table(*table, TableReader(path, "llm"), llm_keys(), &s, refused_llm_keys());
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
  const bool neural = config.shield.predictor_kind == "neural";
  const std::string name = neural ? "sarad-dnh" : "sarad-dgh";
  return {name, "sarad-dlh without an LLM predictor: the " + std::string(neural ? "neural" : "gbdt-lr") +
                    " predictor screens, so the run is " + name +
                    " (--llm FILE naming a predictor_model asks the LLM predictor)"};
}

const std::vector<std::string>& keys_resume_may_change() {
  // the budget, the output and logging, and where and how patiently the LLM
  // server is reached (a local server restarted on another port): nothing the
  // agent learns from (the model and every sampling key stay fixed)
  static const std::vector<std::string> keys = {
      "run.total_timesteps", "run.checkpoint_interval", "run.log_interval", "run.summary_window", "run.env_threads",
      "llm.decision_log",
      "llm.base_url",        "llm.api_key_env",         "llm.connect_timeout_s", "llm.read_timeout_s", "llm.max_retries",
      "llm.backoff_initial_s", "llm.backoff_max_s",     "llm.max_in_flight"};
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
  for (const auto& [name, node] : new_leaves) {
    if (!find(old_leaves, name)) compare(name, nullptr, node);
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
                   {"shield", write_table(c.shield, shield_keys())},
                   {"run", write_table(c.run, run_keys())}};
  if (c.expert.kind == ExpertKind::kLlm || c.shield.llm_predictor || c.memory.embedder == EmbedderKind::kOpenai)
    root.insert("llm", write_table(c.llm, llm_keys()));
  // the learner's own table: [agent] for DQN (so its file reads as before PPO), [algorithm] for PPO
  if (c.algorithm.name == AlgorithmName::kPpo) {
    root.insert("algorithm", write_table(c.algorithm, algorithm_keys()));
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
