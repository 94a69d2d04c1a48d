// A training run's configuration: a TOML file with eight tables.
//
//   [env]    highway-env's keys (preset = "sarad" | "highway-v0" | ...),
//            nested [env.observation] / [env.action] as in highway-env.
//   [algorithm] name = "dqn" (the default: its keys are [agent]'s) or
//            "ppo" with stable-baselines3's PPO names (n_steps, batch_size,
//            n_epochs, gamma, gae_lambda, clip_range, ...); a PPO run has
//            no [agent] table, a DQN run no other [algorithm] key.
//   [agent]  stable-baselines3's DQN names (learning_rate, buffer_size, ...),
//            exploration = "random" | "expert", expert_final_eps, the
//            discriminator's keys (discriminator, beta, eta, discriminator_lr)
//            and the levers beyond the paper (dueling, n_step,
//            prioritized_replay, margin_weight, ...).
//   [expert] kind = "rule" | "llm" and the rule expert's parameters (the
//            LLM expert's fallback).
//   [llm]    the OpenAI-compatible server, model and call settings.
//   [memory] retrieval = "none" | "hnsw-mmr", memory_path, embedder, MMR
//            parameters, memory_write_prob, memory_override_distance.
//   [shield] mode = "off" | "expert" | "all", the predictor file, thresholds
//            and the minimum-safe-distance parameters.
//   [run]    total_timesteps, seed, checkpoint and log intervals, threads.
//
// Every key has the paper's default; unknown keys are errors.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <optional>

#include "base/key_table.h"
#include "expert/planner.h"
#include "expert/rule_expert.h"
#include "imitation/discriminator.h"
#include "llm/settings.h"
#include "memory/memory.h"
#include "rl/dqn_learner.h"
#include "rl/dagger.h"
#include "rl/ppo.h"
#include "safety/shield.h"
#include "sim/config.h"

namespace sarad::train {

// [agent]: the DQN learner's options (rl/dqn_learner.h, where their
// defaults are declared: the Q-network, replay, SB3's schedule, the
// exploration) and what the trainer adds around it.
struct AgentConfig : rl::DqnLearnerOptions {
  // Potential-based shaping (Ng et al. 1999) by the shield's predictor: the
  // replayed reward is r + gamma * Phi(s') - Phi(s) with
  // Phi(s) = -risk_shaping * min_a P(collision | s, a), Phi = 0 after an
  // episode's end. 0: off.
  double risk_shaping = 0;
  // Attention discriminator: R = R_origin + beta * (-log(1 - D(s, a) + eta)).
  bool discriminator = false;
  double beta = 0.2;
  imitation::DiscriminatorOptions discriminator_options;  // learning_rate (discriminator_lr), eta
};

enum class AlgorithmName { kDqn, kPpo, kDagger };
inline const Names<AlgorithmName>& algorithm_names() {
  static const Names<AlgorithmName> names = {
      {"dqn", AlgorithmName::kDqn}, {"ppo", AlgorithmName::kPpo}, {"dagger", AlgorithmName::kDagger}};
  return names;
}
inline const char* algorithm_name(AlgorithmName a) { return name_of(algorithm_names(), a); }

// [algorithm]: which learner trains (rl/algorithm.h), and PPO's options.
struct AlgorithmConfig {
  AlgorithmName name = AlgorithmName::kDqn;  // kDqn: [agent] configures it; kDagger: [dagger]
  rl::PpoOptions ppo;                        // kPpo: SB3's defaults
  rl::DaggerOptions dagger;                  // kDagger: its [dagger] table
};

// "rule": the embedded RuleExpert; "llm": LlmExpert over [llm] (rule = its
// fallback); "planner": the oracle planner (a teacher that reads the future)
enum class ExpertKind { kRule, kLlm, kPlanner };

struct ExpertConfig {
  ExpertKind kind = ExpertKind::kRule;
  expert::RuleExpertOptions rule;
  expert::PlannerOptions planner;
  bool reask = true;          // LLM: one bounded re-ask after an unusable answer
};

enum class Retrieval { kNone, kHnswMmr };  // "hnsw-mmr": retrieve and write; "none"
enum class EmbedderKind { kScene, kOpenai };  // "scene" (embedded) or "openai" (the [llm] server's /embeddings)

// [memory]: the retrieval memory (spec llm-rag-safety.md s.3).
struct MemoryConfig {
  Retrieval retrieval = Retrieval::kNone;
  std::string memory_path = "memory.sqlite";  // shared across runs; relative to the working directory
  EmbedderKind embedder = EmbedderKind::kScene;
  std::string embedding_model = "text-embedding-v2";
  int embedding_dimensions = 1536;
  int embedding_batch = 25;              // texts per /embeddings request
  memory::RetrievalOptions retrieval_options;  // k, fetch_k, lambda (memory/memory.h)
  double memory_write_prob = 0.2;        // per collision-free expert step (the paper)
  double memory_override_distance = 0.02;  // rule expert: cosine distance within which a reflection decides
  bool enabled() const { return retrieval == Retrieval::kHnswMmr; }
};

struct RunConfig {
  int64_t total_timesteps = 160000;
  uint64_t seed = 0;
  int64_t checkpoint_interval = 20000;  // env steps
  int64_t log_interval = 10000;         // env steps between plain log lines
  int torch_threads = 1;                // LibTorch intra-op threads (per learner)
  int learner_threads = 2;              // with the discriminator: train it beside the Q-network (1: in turn)
  int64_t summary_window = 80000;       // "last N steps" of summary.json (half the run when shorter)
  int n_envs = 1;                       // envs stepped in lockstep; their expert calls go out together
  int env_threads = 1;                  // threads stepping the envs (the results do not depend on it)
};

struct TrainConfig {
  std::string env_preset = "sarad";
  std::string env_overrides_json = "{}";  // the [env] keys other than preset
  sim::EnvConfig env;                       // resolved
  AlgorithmConfig algorithm;
  AgentConfig agent;
  ExpertConfig expert;
  llm::Settings llm;  // [llm]: used when expert.kind = "llm" (or by the llm predictor)
  safety::ShieldOptions shield;  // [shield]
  MemoryConfig memory;           // [memory]
  RunConfig run;

  // The run has an expert: epsilon-expert exploration, DAgger's teacher, or
  // PPO's behaviour-cloning teacher.
  bool asks_expert() const {
    return agent.exploration.expert || algorithm.name == AlgorithmName::kDagger ||
           (algorithm.name == AlgorithmName::kPpo && algorithm.ppo.bc_coef > 0);
  }
};

// Parses `path`, then applies each "key=value" of `sets` ("agent.gamma=0.99",
// or a bare key: see config_keys(); values in TOML syntax). A top-level
// `extends = "base.toml"` (relative to the file) reads that config first and
// this one's keys over it, table by table, before `sets`; bases may extend
// others. Throws InputError naming the file and key.
TrainConfig load_train_config(const std::string& path, const std::vector<std::string>& sets);
// Parses TOML text the same way; `source` names it in errors.
TrainConfig parse_train_config(const std::string& toml_text, const std::string& source,
                               const std::vector<std::string>& sets);
// The config of a run directory (RUN/config.toml). Throws InputError when
// RUN is not a run directory.
TrainConfig load_run_config(const std::string& run_dir);
// The shield `sarad eval --shield all` (and Python's Shield.load) puts in
// front of a policy: `run`'s [shield] settings (the defaults without a
// run) screening every action, with the predictor file `predictor` (when
// empty: the run's; a named file's own kind) and `threshold` (when >= 0),
// offline (an llm predictor answers from its fallback file). Throws
// InputError when no predictor is named anywhere.
safety::ShieldOptions offline_shield_options(const TrainConfig* run, const std::string& predictor, double threshold);
// Switches `config`'s expert to the LLM of `llm_config_path` (a file with
// an [llm] table, e.g. configs/llm/ollama.toml); the "llm.KEY=VALUE" items
// of `sets` override the file's keys (the other items are ignored here).
// Throws InputError.
void use_llm(TrainConfig* config, const std::string& llm_config_path, const std::vector<std::string>& sets = {});
// The [llm] table of a file, with the "llm.KEY=VALUE" items of `sets` applied.
// Throws InputError naming the file and key.
llm::Settings load_llm_settings(const std::string& path, const std::vector<std::string>& sets = {});

// The fully resolved config as TOML, every default written out. Parsing it
// gives the same config.
std::string to_toml(const TrainConfig& config);

// What `sarad train --config PATH --set ... --steps N --seed S --llm FILE`
// asks for.
struct TrainRequest {
  std::string config_path;        // "": the embedded defaults
  std::vector<std::string> sets;  // --set, in order
  int64_t steps = 0;              // --steps; 0: the config's total_timesteps
  int64_t seed = -1;              // --seed; -1: the config's seed
  std::string llm;                // --llm: an LLM config, the expert becomes the LLM
};
// The config `request` trains: the one way sarad train resolves its flags
// (the experiment resolves its runs with it too), sarad-dlh's rule
// included: with --llm naming a predictor_model its shield asks that model
// (llm_predictor), as the config's comment says. Throws InputError.
TrainConfig resolve_train_request(const TrainRequest& request);
// The variant of a config file: its stem (configs/sarad-dlh.toml:
// "sarad-dlh"), "dqn" for the embedded defaults.
std::string variant_of(const std::string& config_path);

// What a run of variant `variant` (variant_of its config) with `config` is
// called in its log, summary.json, its default run directory and the
// experiment's tables, and why when that is not `variant`. The one rule,
// for train and experiment alike: sarad-dlh is the variant of the LLM
// collision predictor; one whose shield does not ask an LLM (no
// llm_predictor: no --llm naming a predictor_model) is screened by its
// predictor file alone and is named by it, sarad-dnh for the neural file of
// configs/sarad-dlh.toml (sarad-dgh for a gbdt-lr file).
struct VariantName {
  std::string name;
  std::string note;  // "" when name is the variant
};
VariantName variant_name(const std::string& variant, const TrainConfig& config);

// Throws InputError naming `source` when the run's budget does not suit its
// algorithm: PPO steps every env each round, so run.total_timesteps must be
// a multiple of run.n_envs (parse_train_config checks it, and a resume with
// a new budget).
void check_total_timesteps(const TrainConfig& config, const std::string& source);

// The keys a resumed run may change (their tables mark them): how long it
// runs and what it writes (checkpoints, the log, summary.json's window, the
// decision log) and how the LLM server is reached, never what it learns
// from: run.total_timesteps, run.checkpoint_interval, run.log_interval,
// run.summary_window, run.env_threads, llm.base_url, llm.api_key_env, the
// connection's timeouts, retries and concurrency, and llm.decision_log.
const std::vector<std::string>& keys_resume_may_change();
// The keys in which config `now` differs from config `before` (both TOML
// texts of to_toml), each as "table.key (old -> new)", but for
// keys_resume_may_change(). Throws InputError when a text is not TOML.
std::vector<std::string> changed_config_keys(const std::string& before, const std::string& now);

// Every key of [agent], [expert], [run], [shield], [memory], [llm] and
// [algorithm], in that order (a bare --set key goes to the first table
// declaring it; to [algorithm] first when the config names "ppo"). Each
// is declared once, in the key table beside its options struct
// (base/key_table.h), which config.cpp assembles, reads, checks and writes.
struct ConfigKeyInfo {
  std::string table, key;
  std::string default_toml;  // TOML value text; "" when unset by default
  std::string example_toml;  // a valid value other than the default
  std::string doc;           // one line
  bool resume_may_change = false;  // keys_resume_may_change() holds it
};
const std::vector<ConfigKeyInfo>& config_keys();
// The README's configuration tables: per table | key | default | meaning |.
std::string config_reference_markdown();

}  // namespace sarad::train
