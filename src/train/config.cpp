#include "train/config.h"

#include <cmath>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <toml++/toml.h>

#include "base/error.h"
#include "base/files.h"
#include "base/suggest.h"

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
  void apply(const toml::table& t, const std::map<std::string, std::function<void(const toml::node&)>>& setters) const {
    std::vector<std::string> names;
    for (const auto& [name, _] : setters) names.push_back(name);
    for (const auto& [key, value] : t) {
      const std::string k(key.str());
      const auto it = setters.find(k);
      if (it == setters.end()) fail(k, "unknown key" + did_you_mean(k, names));
      it->second(value);
    }
  }

 private:
  std::string source_, table_;
};

void apply_agent(const toml::table& t, const std::string& source, AgentConfig* a) {
  const TableReader r(source, "agent");
  constexpr int64_t kMaxInt = 1 << 30;
  r.apply(t, {
      {"learning_rate", [&](const toml::node& n) { a->dqn.learning_rate = r.positive("learning_rate", n); }},
      {"gamma", [&](const toml::node& n) { a->dqn.gamma = r.unit("gamma", n); }},
      {"max_grad_norm", [&](const toml::node& n) { a->dqn.max_grad_norm = r.positive("max_grad_norm", n); }},
      {"double_q", [&](const toml::node& n) { a->dqn.double_q = r.boolean("double_q", n); }},
      {"net_arch", [&](const toml::node& n) {
         const auto* arr = n.as_array();
         if (arr == nullptr || arr->empty()) r.fail("net_arch", "expected a list of layer widths, e.g. [256, 256]");
         a->dqn.net_arch.clear();
         for (const auto& e : *arr) a->dqn.net_arch.push_back(static_cast<int>(r.integer("net_arch", e, 1, 1 << 16)));
       }},
      {"buffer_size", [&](const toml::node& n) { a->buffer_size = static_cast<int>(r.integer("buffer_size", n, 1, kMaxInt)); }},
      {"learning_starts", [&](const toml::node& n) { a->learning_starts = static_cast<int>(r.integer("learning_starts", n, 0, kMaxInt)); }},
      {"batch_size", [&](const toml::node& n) { a->batch_size = static_cast<int>(r.integer("batch_size", n, 1, 1 << 16)); }},
      {"train_freq", [&](const toml::node& n) { a->train_freq = static_cast<int>(r.integer("train_freq", n, 1, kMaxInt)); }},
      {"gradient_steps", [&](const toml::node& n) { a->gradient_steps = static_cast<int>(r.integer("gradient_steps", n, 0, 1024)); }},
      {"target_update_interval", [&](const toml::node& n) { a->target_update_interval = static_cast<int>(r.integer("target_update_interval", n, 1, kMaxInt)); }},
      {"exploration_fraction", [&](const toml::node& n) { a->exploration_fraction = r.unit("exploration_fraction", n); }},
      {"exploration_initial_eps", [&](const toml::node& n) { a->exploration_initial_eps = r.unit("exploration_initial_eps", n); }},
      {"exploration_final_eps", [&](const toml::node& n) { a->exploration_final_eps = r.unit("exploration_final_eps", n); }},
      {"exploration", [&](const toml::node& n) {
         const auto* v = n.as_string();
         if (v == nullptr || (v->get() != "random" && v->get() != "expert"))
           r.fail("exploration", "expected \"random\" or \"expert\"");
         a->expert_exploration = v->get() == "expert";
       }},
      {"expert_final_eps", [&](const toml::node& n) { a->expert_final_eps = r.unit("expert_final_eps", n); }},
      {"discriminator", [&](const toml::node& n) { a->discriminator = r.boolean("discriminator", n); }},
      {"beta", [&](const toml::node& n) { a->beta = r.number("beta", n); }},
      {"eta", [&](const toml::node& n) { a->discriminator_options.eta = r.positive("eta", n); }},
      {"discriminator_lr", [&](const toml::node& n) { a->discriminator_options.learning_rate = r.positive("discriminator_lr", n); }},
  });
}

void apply_expert(const toml::table& t, const std::string& source, ExpertConfig* e) {
  const TableReader r(source, "expert");
  expert::RuleExpertOptions& o = e->rule;
  r.apply(t, {
      {"kind", [&](const toml::node& n) {
         const auto* v = n.as_string();
         if (v == nullptr || (v->get() != "rule" && v->get() != "llm")) r.fail("kind", "expected \"rule\" or \"llm\"");
         e->kind = v->get();
       }},
      {"time_gap", [&](const toml::node& n) { o.time_gap = r.positive("time_gap", n); }},
      {"min_gap", [&](const toml::node& n) { o.min_gap = r.positive("min_gap", n); }},
      {"ttc_brake", [&](const toml::node& n) { o.ttc_brake = r.positive("ttc_brake", n); }},
      {"side_gap_ahead", [&](const toml::node& n) { o.side_gap_ahead = r.positive("side_gap_ahead", n); }},
      {"side_gap_behind", [&](const toml::node& n) { o.side_gap_behind = r.positive("side_gap_behind", n); }},
      {"side_ttc_behind", [&](const toml::node& n) { o.side_ttc_behind = r.positive("side_ttc_behind", n); }},
      {"overtake_gain", [&](const toml::node& n) { o.overtake_gain = r.number("overtake_gain", n); }},
      {"return_right", [&](const toml::node& n) { o.return_right = r.boolean("return_right", n); }},
      {"lookahead_steps", [&](const toml::node& n) { o.lookahead_steps = static_cast<int>(r.integer("lookahead_steps", n, 0, 10)); }},
      {"reflect_depth", [&](const toml::node& n) { o.reflect_depth = static_cast<int>(r.integer("reflect_depth", n, 1, 4)); }},
      {"reflect_horizon", [&](const toml::node& n) { o.reflect_horizon = static_cast<int>(r.integer("reflect_horizon", n, 0, 10)); }},
      {"reask", [&](const toml::node& n) { e->reask = r.boolean("reask", n); }},
  });
}

void apply_llm(const toml::table& t, const std::string& source, llm::Settings* s) {
  const TableReader r(source, "llm");
  constexpr int64_t kMax = int64_t{1} << 40;
  const auto text = [&](const std::string& key, const toml::node& n) {
    const auto* v = n.as_string();
    if (v == nullptr) r.fail(key, "expected a string");
    return v->get();
  };
  r.apply(t, {
      {"base_url", [&](const toml::node& n) { s->base_url = text("base_url", n); }},
      {"model", [&](const toml::node& n) { s->model = text("model", n); }},
      {"api_key_env", [&](const toml::node& n) { s->api_key_env = text("api_key_env", n); }},
      {"api_key", [&](const toml::node&) {
         r.fail("api_key", "keys never go into config files: export the key and name the variable with api_key_env");
       }},
      {"temperature", [&](const toml::node& n) { s->temperature = r.number("temperature", n); }},
      {"max_tokens", [&](const toml::node& n) { s->max_tokens = static_cast<int>(r.integer("max_tokens", n, 1, 1 << 20)); }},
      {"seed", [&](const toml::node& n) { s->seed = r.integer("seed", n, 0, kMax); }},
      {"extra_body", [&](const toml::node& n) {
         if (!n.is_table()) r.fail("extra_body", "expected a table, e.g. extra_body = { enable_thinking = false }");
         s->extra_body_json = to_json(n).dump();
       }},
      {"connect_timeout_s", [&](const toml::node& n) { s->connect_timeout_s = r.positive("connect_timeout_s", n); }},
      {"read_timeout_s", [&](const toml::node& n) { s->read_timeout_s = r.positive("read_timeout_s", n); }},
      {"max_retries", [&](const toml::node& n) { s->max_retries = static_cast<int>(r.integer("max_retries", n, 0, 20)); }},
      {"backoff_initial_s", [&](const toml::node& n) { s->backoff_initial_s = r.positive("backoff_initial_s", n); }},
      {"backoff_max_s", [&](const toml::node& n) { s->backoff_max_s = r.positive("backoff_max_s", n); }},
      {"max_in_flight", [&](const toml::node& n) { s->max_in_flight = static_cast<int>(r.integer("max_in_flight", n, 1, 256)); }},
      {"cache", [&](const toml::node& n) {
         const std::string mode = text("cache", n);
         if (mode == "read-write") s->cache_mode = llm::CacheMode::kReadWrite;
         else if (mode == "read-only") s->cache_mode = llm::CacheMode::kReadOnly;
         else if (mode == "off") s->cache_mode = llm::CacheMode::kOff;
         else r.fail("cache", "expected \"read-write\", \"read-only\" or \"off\", got \"" + mode + "\"");
       }},
      {"cache_path", [&](const toml::node& n) { s->cache_path = text("cache_path", n); }},
      {"decision_log", [&](const toml::node& n) { s->decision_log = r.boolean("decision_log", n); }},
      {"predictor_model", [&](const toml::node& n) { s->predictor_model = text("predictor_model", n); }},
  });
}

void apply_shield(const toml::table& t, const std::string& source, safety::ShieldOptions* o) {
  const TableReader r(source, "shield");
  r.apply(t, {
      {"mode", [&](const toml::node& n) {
         const auto* v = n.as_string();
         if (v == nullptr) r.fail("mode", "expected \"off\", \"expert\" or \"all\"");
         try {
           o->mode = safety::parse_shield_mode(v->get());
         } catch (const InputError& e) {
           r.fail("mode", e.what());
         }
       }},
      {"predictor", [&](const toml::node& n) {
         const auto* v = n.as_string();
         if (v == nullptr) r.fail("predictor", "expected the path of a predictor file");
         o->predictor = v->get();
       }},
      {"llm_predictor", [&](const toml::node& n) { o->llm_predictor = r.boolean("llm_predictor", n); }},
      {"threshold", [&](const toml::node& n) {
         const auto* v = n.as_string();
         if (v != nullptr && v->get() != "validated")
           r.fail("threshold", "expected a number in [0, 1] or \"validated\" (the predictor file's own)");
         o->validated_threshold = v != nullptr;
         if (v == nullptr) o->threshold = r.unit("threshold", n);
       }},
      {"high_risk_threshold", [&](const toml::node& n) { o->high_risk_threshold = r.unit("high_risk_threshold", n); }},
      {"calibrated", [&](const toml::node& n) { o->calibrated = r.boolean("calibrated", n); }},
      {"reaction_time", [&](const toml::node& n) { o->reaction_time = r.number("reaction_time", n); }},
      {"ego_brake", [&](const toml::node& n) { o->ego_brake = r.positive("ego_brake", n); }},
      {"lead_brake", [&](const toml::node& n) { o->lead_brake = r.positive("lead_brake", n); }},
      {"min_distance", [&](const toml::node& n) { o->min_distance = r.number("min_distance", n); }},
      {"penalize_proposals", [&](const toml::node& n) { o->penalize_proposals = r.boolean("penalize_proposals", n); }},
  });
}

void apply_memory(const toml::table& t, const std::string& source, MemoryConfig* m) {
  const TableReader r(source, "memory");
  const auto text = [&](const std::string& key, const toml::node& n, std::initializer_list<const char*> allowed) {
    const auto* v = n.as_string();
    if (v == nullptr) r.fail(key, "expected a string");
    if (allowed.size() == 0) return v->get();
    std::string names;
    for (const char* a : allowed) {
      if (v->get() == a) return v->get();
      names += std::string(names.empty() ? "" : ", ") + "\"" + a + "\"";
    }
    r.fail(key, "expected " + names + ", got \"" + v->get() + "\"");
  };
  r.apply(t, {
      {"retrieval", [&](const toml::node& n) { m->retrieval = text("retrieval", n, {"none", "hnsw-mmr"}); }},
      {"memory_path", [&](const toml::node& n) { m->memory_path = text("memory_path", n, {}); }},
      {"embedder", [&](const toml::node& n) { m->embedder = text("embedder", n, {"scene", "openai"}); }},
      {"embedding_model", [&](const toml::node& n) { m->embedding_model = text("embedding_model", n, {}); }},
      {"embedding_dimensions", [&](const toml::node& n) { m->embedding_dimensions = static_cast<int>(r.integer("embedding_dimensions", n, 1, 1 << 16)); }},
      {"embedding_batch", [&](const toml::node& n) { m->embedding_batch = static_cast<int>(r.integer("embedding_batch", n, 1, 2048)); }},
      {"k", [&](const toml::node& n) { m->k = static_cast<int>(r.integer("k", n, 0, 64)); }},
      {"fetch_k", [&](const toml::node& n) { m->fetch_k = static_cast<int>(r.integer("fetch_k", n, 1, 4096)); }},
      {"lambda", [&](const toml::node& n) { m->lambda = r.unit("lambda", n); }},
      {"memory_write_prob", [&](const toml::node& n) { m->memory_write_prob = r.unit("memory_write_prob", n); }},
      {"memory_override_distance", [&](const toml::node& n) { m->memory_override_distance = r.unit("memory_override_distance", n); }},
  });
  if (m->fetch_k < m->k) r.fail("fetch_k", "must be at least k");
}

toml::table memory_table(const MemoryConfig& m) {
  return toml::table{{"retrieval", m.retrieval},
                     {"memory_path", m.memory_path},
                     {"embedder", m.embedder},
                     {"embedding_model", m.embedding_model},
                     {"embedding_dimensions", m.embedding_dimensions},
                     {"embedding_batch", m.embedding_batch},
                     {"k", m.k},
                     {"fetch_k", m.fetch_k},
                     {"lambda", m.lambda},
                     {"memory_write_prob", m.memory_write_prob},
                     {"memory_override_distance", m.memory_override_distance}};
}

toml::table shield_table(const safety::ShieldOptions& o) {
  toml::table t{{"mode", safety::shield_mode_name(o.mode)},
                {"predictor", o.predictor},
                {"llm_predictor", o.llm_predictor},
                {"high_risk_threshold", o.high_risk_threshold},
                {"calibrated", o.calibrated},
                {"reaction_time", o.reaction_time},
                {"ego_brake", o.ego_brake},
                {"lead_brake", o.lead_brake},
                {"min_distance", o.min_distance},
                {"penalize_proposals", o.penalize_proposals}};
  if (o.validated_threshold) {
    t.insert("threshold", "validated");
  } else {
    t.insert("threshold", o.threshold);
  }
  return t;
}

toml::table llm_table(const llm::Settings& s) {
  toml::table t{{"base_url", s.base_url},
                {"model", s.model},
                {"api_key_env", s.api_key_env},
                {"temperature", s.temperature},
                {"max_tokens", s.max_tokens},
                {"connect_timeout_s", s.connect_timeout_s},
                {"read_timeout_s", s.read_timeout_s},
                {"max_retries", s.max_retries},
                {"backoff_initial_s", s.backoff_initial_s},
                {"backoff_max_s", s.backoff_max_s},
                {"max_in_flight", s.max_in_flight},
                {"cache", llm::cache_mode_name(s.cache_mode)},
                {"cache_path", s.cache_path},
                {"decision_log", s.decision_log},
                {"predictor_model", s.predictor_model}};
  if (s.seed) t.insert("seed", *s.seed);
  toml::table extra;
  const json extra_body = json::parse(s.extra_body_json);
  for (const auto& [k, v] : extra_body.items()) insert_json(&extra, k, v);
  t.insert("extra_body", std::move(extra));
  return t;
}

toml::table parse_toml(const std::string& text, const std::string& source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw InputError(source + ":" + std::to_string(e.source().begin.line) + ": not valid TOML: " +
                     std::string(e.description()));
  }
}

void apply_run(const toml::table& t, const std::string& source, RunConfig* run) {
  const TableReader r(source, "run");
  constexpr int64_t kMax = int64_t{1} << 40;
  r.apply(t, {
      {"total_timesteps", [&](const toml::node& n) { run->total_timesteps = r.integer("total_timesteps", n, 1, kMax); }},
      {"seed", [&](const toml::node& n) { run->seed = static_cast<uint64_t>(r.integer("seed", n, 0, kMax)); }},
      {"checkpoint_interval", [&](const toml::node& n) { run->checkpoint_interval = r.integer("checkpoint_interval", n, 1, kMax); }},
      {"log_interval", [&](const toml::node& n) { run->log_interval = r.integer("log_interval", n, 1, kMax); }},
      {"torch_threads", [&](const toml::node& n) { run->torch_threads = static_cast<int>(r.integer("torch_threads", n, 1, 64)); }},
      {"learner_threads", [&](const toml::node& n) { run->learner_threads = static_cast<int>(r.integer("learner_threads", n, 1, 2)); }},
      {"summary_window", [&](const toml::node& n) { run->summary_window = r.integer("summary_window", n, 1, kMax); }},
      {"n_envs", [&](const toml::node& n) { run->n_envs = static_cast<int>(r.integer("n_envs", n, 1, 256)); }},
  });
}

const std::vector<std::string>& agent_keys() {
  static const std::vector<std::string> keys = {
      "learning_rate", "gamma", "max_grad_norm", "double_q", "net_arch", "buffer_size", "learning_starts",
      "batch_size", "train_freq", "gradient_steps", "target_update_interval", "exploration_fraction",
      "exploration_initial_eps", "exploration_final_eps", "exploration", "expert_final_eps", "discriminator", "beta",
      "eta", "discriminator_lr"};
  return keys;
}
const std::vector<std::string>& expert_keys() {
  static const std::vector<std::string> keys = {"kind", "time_gap", "min_gap", "ttc_brake", "side_gap_ahead",
                                                "side_gap_behind", "side_ttc_behind", "overtake_gain", "return_right",
                                                "lookahead_steps", "reflect_depth", "reflect_horizon", "reask"};
  return keys;
}
const std::vector<std::string>& run_keys() {
  static const std::vector<std::string> keys = {"total_timesteps", "seed", "checkpoint_interval", "log_interval",
                                                "torch_threads", "learner_threads", "summary_window", "n_envs"};
  return keys;
}

// "agent.gamma=0.99" -> root["agent"]["gamma"] = 0.99 (TOML value syntax;
// a bare word is taken as a string). A bare key goes to the table that has
// it: agent, run or expert, else env.
void apply_set(toml::table* root, const std::string& assignment) {
  const size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError("--set " + assignment + ": expected key=value, e.g. agent.learning_rate=5e-4");
  std::string key = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  if (key.find('.') == std::string::npos) {
    const auto has = [&](const std::vector<std::string>& keys) { return std::find(keys.begin(), keys.end(), key) != keys.end(); };
    key = (has(agent_keys()) ? "agent." : has(run_keys()) ? "run." : has(expert_keys()) ? "expert." : "env.") + key;
  }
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

TrainConfig parse_train_config(const std::string& toml_text, const std::string& source,
                               const std::vector<std::string>& sets) {
  toml::table root = parse_toml(toml_text, source);
  for (const auto& s : sets) apply_set(&root, s);
  TrainConfig c;
  for (const auto& [key, node] : root) {
    const std::string table(key.str());
    if (!node.is_table()) throw InputError(source + ": " + table + ": expected a table ([env], [agent] or [run])");
    const std::vector<std::string> tables = {"env", "agent", "expert", "llm", "memory", "shield", "run"};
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
  if (const auto* agent = root["agent"].as_table()) apply_agent(*agent, source, &c.agent);
  if (const auto* expert = root["expert"].as_table()) apply_expert(*expert, source, &c.expert);
  if (const auto* run = root["run"].as_table()) apply_run(*run, source, &c.run);
  if (const auto* llm = root["llm"].as_table()) apply_llm(*llm, source, &c.llm);
  if (const auto* shield = root["shield"].as_table()) apply_shield(*shield, source, &c.shield);
  if (const auto* memory = root["memory"].as_table()) apply_memory(*memory, source, &c.memory);
  if (c.memory.enabled() && c.memory.embedder == "openai" && c.llm.model.empty())
    throw InputError(source + ": [memory] embedder = \"openai\" needs an [llm] table naming the server");
  if (c.memory.enabled() && !c.agent.expert_exploration)
    throw InputError(source + ": [memory] retrieval = \"hnsw-mmr\" serves the expert, but exploration is not \"expert\"");
  if (c.shield.mode != safety::ShieldMode::kOff && c.shield.predictor.empty())
    throw InputError(source + ": [shield] mode = \"" + safety::shield_mode_name(c.shield.mode) +
                     "\" needs predictor = \"FILE\" (sarad fit-predictor writes one)");
  if (c.shield.mode == safety::ShieldMode::kExpert && !c.agent.expert_exploration)
    throw InputError(source + ": [shield] mode = \"expert\" screens expert actions, but exploration is not \"expert\"");
  if (c.shield.llm_predictor && c.llm.model.empty())
    throw InputError(source + ": [shield] llm_predictor = true needs an [llm] table with predictor_model");
  if (c.expert.kind == "llm" && c.llm.model.empty())
    throw InputError(source + ": [expert] kind = \"llm\" needs an [llm] table with a model (or sarad train --llm FILE)");
  if (c.agent.discriminator && !c.agent.expert_exploration)
    throw InputError(source + ": [agent] discriminator = true needs exploration = \"expert\" (its positive pairs are the expert's decisions)");
  if (c.agent.discriminator && c.env.observation.vehicles_count < 5)
    throw InputError(source + ": [agent] discriminator needs at least 5 observation rows ([env.observation] vehicles_count)");
  if (c.agent.batch_size > c.agent.buffer_size)
    throw InputError(source + ": [agent] batch_size (" + std::to_string(c.agent.batch_size) +
                     ") must not exceed buffer_size (" + std::to_string(c.agent.buffer_size) + ")");
  return c;
}

TrainConfig load_train_config(const std::string& path, const std::vector<std::string>& sets) {
  return parse_train_config(read_file(path), path, sets);
}

llm::Settings load_llm_settings(const std::string& path) {
  const toml::table root = parse_toml(read_file(path), path);
  const auto* table = root["llm"].as_table();
  if (table == nullptr) throw InputError(path + ": no [llm] table");
  for (const auto& [key, _] : root) {
    if (key.str() != "llm") throw InputError(path + ": [" + std::string(key.str()) + "]: an LLM config holds only [llm]");
  }
  llm::Settings s;
  apply_llm(*table, path, &s);
  if (s.model.empty()) throw InputError(path + ": [llm] model: not set");
  return s;
}

void use_llm(TrainConfig* config, const std::string& llm_config_path) {
  config->llm = load_llm_settings(llm_config_path);
  config->expert.kind = "llm";
}

std::string to_toml(const TrainConfig& c) {
  toml::table env;
  env.insert("preset", c.env_preset);
  const json resolved_env = json::parse(sim::config_to_json(c.env));
  for (const auto& [key, value] : resolved_env.items()) insert_json(&env, key, value);
  const auto& a = c.agent;
  toml::array arch;
  for (int w : a.dqn.net_arch) arch.push_back(w);
  toml::table agent{{"learning_rate", a.dqn.learning_rate},
                    {"gamma", a.dqn.gamma},
                    {"max_grad_norm", a.dqn.max_grad_norm},
                    {"double_q", a.dqn.double_q},
                    {"net_arch", arch},
                    {"buffer_size", a.buffer_size},
                    {"learning_starts", a.learning_starts},
                    {"batch_size", a.batch_size},
                    {"train_freq", a.train_freq},
                    {"gradient_steps", a.gradient_steps},
                    {"target_update_interval", a.target_update_interval},
                    {"exploration_fraction", a.exploration_fraction},
                    {"exploration_initial_eps", a.exploration_initial_eps},
                    {"exploration_final_eps", a.exploration_final_eps},
                    {"exploration", a.expert_exploration ? "expert" : "random"},
                    {"discriminator", a.discriminator},
                    {"beta", a.beta},
                    {"eta", a.discriminator_options.eta},
                    {"discriminator_lr", a.discriminator_options.learning_rate}};
  if (a.expert_final_eps) agent.insert("expert_final_eps", *a.expert_final_eps);
  const expert::RuleExpertOptions& o = c.expert.rule;
  toml::table expert{{"kind", c.expert.kind},
                     {"time_gap", o.time_gap},
                     {"min_gap", o.min_gap},
                     {"ttc_brake", o.ttc_brake},
                     {"side_gap_ahead", o.side_gap_ahead},
                     {"side_gap_behind", o.side_gap_behind},
                     {"side_ttc_behind", o.side_ttc_behind},
                     {"overtake_gain", o.overtake_gain},
                     {"return_right", o.return_right},
                     {"lookahead_steps", o.lookahead_steps},
                     {"reflect_depth", o.reflect_depth},
                     {"reflect_horizon", o.reflect_horizon},
                     {"reask", c.expert.reask}};
  const auto& r = c.run;
  toml::table run{{"total_timesteps", r.total_timesteps},
                  {"seed", static_cast<int64_t>(r.seed)},
                  {"checkpoint_interval", r.checkpoint_interval},
                  {"log_interval", r.log_interval},
                  {"torch_threads", r.torch_threads},
                  {"learner_threads", r.learner_threads},
                  {"summary_window", r.summary_window},
                  {"n_envs", r.n_envs}};
  toml::table root{{"env", env},
                   {"agent", agent},
                   {"expert", expert},
                   {"memory", memory_table(c.memory)},
                   {"shield", shield_table(c.shield)},
                   {"run", run}};
  if (c.expert.kind == "llm" || c.shield.llm_predictor || c.memory.embedder == "openai") root.insert("llm", llm_table(c.llm));
  std::ostringstream out;
  out << "# sarad run configuration, fully resolved (every default written out)\n"
      << toml::toml_formatter(root, toml::toml_formatter::default_flags | toml::format_flags::relaxed_float_precision)
      << "\n";
  return out.str();
}

}  // namespace sarad::train
