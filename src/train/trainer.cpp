#include "train/trainer.h"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "base/binary_io.h"
#include "base/blob_file.h"
#include "base/error.h"
#include "base/files.h"
#include "base/rng.h"
#include "base/thread_pool.h"
#include "expert/llm_expert.h"
#include "expert/rule_expert.h"
#include "expert/scene_text.h"
#include "llm/client.h"
#include "imitation/discriminator.h"
#include "rl/dqn.h"
#include "rl/replay_buffer.h"
#include "memory/embedder.h"
#include "memory/memory.h"
#include "expert/memory_guidance.h"
#include "safety/shield.h"
#include "sim/highway_env.h"
#include "sim/state_io.h"
#include "train/metrics.h"
#include "train/run_directory.h"

namespace sarad::train {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kCheckpointMagic = "SARADCKPT";
std::atomic<bool> g_stop{false};

double now_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

template <typename Rng>
std::string rng_text(const Rng& rng) {
  std::ostringstream out;
  out << rng;
  return out.str();
}

template <typename Rng>
void rng_from_text(const std::string& text, Rng* rng) {
  std::istringstream in(text);
  in >> *rng;
  if (!in) throw CorruptData("random generator state");
}

json summary_json(const Summary& s) {
  return {{"episodes", s.episodes},           {"from_step", s.from_step},
          {"mean_steps", s.mean_steps},       {"mean_reward_per_step", s.mean_reward_per_step},
          {"mean_total_reward", s.mean_total_reward}, {"collision_rate", s.collision_rate},
          {"mean_speed", s.mean_speed}};
}

// Linear decay from the initial rate to `final_eps` over the first
// `exploration_fraction` of the run (SB3's schedule).
double decayed(const AgentConfig& a, double final_eps, int64_t step, int64_t total) {
  const double span = a.exploration_fraction * static_cast<double>(total);
  const double progress = span > 0 ? std::min(1.0, static_cast<double>(step) / span) : 1.0;
  return a.exploration_initial_eps + progress * (final_eps - a.exploration_initial_eps);
}

double epsilon_at(const AgentConfig& a, int64_t step, int64_t total) {
  return decayed(a, a.exploration_final_eps, step, total);
}

// The imitation part of a run: the expert's pairs and the discriminator.
struct Imitation {
  Imitation(const TrainConfig& c, int obs_dim)
      : pairs(c.agent.buffer_size, obs_dim),
        discriminator(c.agent.discriminator_options, c.env.observation.vehicles_count,
                      static_cast<int>(c.env.observation.features.size()), sim::kNumActions,
                      stream_seed(c.run.seed, kStreamTorch) + 1) {}
  rl::ReplayBuffer pairs;  // (state, expert action); next_obs unused
  imitation::Discriminator discriminator;
  rl::Batch expert_batch, agent_batch;
  double reward_sum = 0;  // imitation rewards of the DQN batches
  int64_t reward_count = 0;
  double accuracy_sum = 0;  // discriminator accuracy per training step
  int64_t steps = 0;
};

// One of the n_envs envs stepped in lockstep, with its episode bookkeeping.
struct EnvSlot {
  explicit EnvSlot(const sim::EnvConfig& config) : env(config) {}
  sim::HighwayEnv env;
  EpisodeTracker tracker;
  // The start states and actions of the last policy steps, oldest first
  // (runs with an expert: the frames of a reflection).
  std::deque<std::pair<sim::EnvState, int>> recent;
  // this round's choice
  int action = sim::kIdle;
  rl::ActionSource source = rl::ActionSource::kRandom;
  double epsilon = 0;
  // memory runs: the expert's decision of this round, and entries waiting
  // for their outcome (steps left in the horizon)
  std::optional<expert::DecisionContext> decided;
  std::string answer;
  std::vector<std::pair<memory::Entry, int>> pending;
};

constexpr int kOutcomeHorizon = 3;      // policy steps whose collision marks an entry
constexpr size_t kMemoryBatch = 64;     // entries per write transaction

constexpr size_t kReflectionFrames = 3;

// One training run: envs, agent, replay, random streams, counters.
class Trainer {
 public:
  Trainer(const TrainConfig& config, RunDirectory dir)
      : config_(config),
        dir_(std::move(dir)),
        agent_(config.agent.dqn, obs_dim(), sim::kNumActions, stream_seed(config.run.seed, kStreamTorch)),
        replay_(config.agent.buffer_size, obs_dim()),
        learners_(config.agent.discriminator ? config.run.learner_threads : 1),
        explore_rng_(stream_seed(config.run.seed, kStreamExploration)),
        replay_rng_(stream_seed(config.run.seed, kStreamReplay)) {
    rl::set_torch_threads(config.run.torch_threads);
    // the shield first: a bad predictor stops the run before anything (a memory) is created
    if (config.shield.mode != safety::ShieldMode::kOff)
      shield_ = safety::make_shield(config.shield, config.env, config.shield.llm_predictor ? &config.llm : nullptr);
    for (int i = 0; i < config.run.n_envs; ++i) slots_.push_back(std::make_unique<EnvSlot>(config.env));
    if (config.agent.expert_exploration) {
      const bool openai_embeddings = config.memory.enabled() && config.memory.embedder == "openai";
      if (config.expert.kind == "llm" || openai_embeddings) llm_ = std::make_unique<llm::Client>(config.llm);
      if (config.memory.enabled()) open_memory();
      if (config.expert.kind == "llm") {
        expert::LlmExpertOptions options;
        options.reask = config.expert.reask;
        auto llm_expert = std::make_unique<expert::LlmExpert>(*llm_, config.expert.rule, options);
        if (guidance_) llm_expert->set_few_shots([this](const expert::DecisionContext& c) { return guidance_->few_shots(c); });
        expert_ = std::move(llm_expert);
      } else if (guidance_) {
        expert_ = std::make_unique<expert::MemoryGuidedRuleExpert>(config.expert.rule, *guidance_);
      } else {
        expert_ = std::make_unique<expert::RuleExpert>(config.expert.rule);
      }
    }
    if (config.agent.discriminator) imitation_ = std::make_unique<Imitation>(config, obs_dim());
  }

  // Env i starts from seed + i (SB3's vector-env convention).
  void start_fresh() {
    for (size_t i = 0; i < slots_.size(); ++i) {
      EnvSlot& slot = *slots_[i];
      slot.env.reset(config_.run.seed + i);
      slot.tracker.start(static_cast<int64_t>(i), 1, slot.env.state().vehicles.front().lane, now_seconds());
    }
  }

  TrainOutcome run();
  void save_checkpoint();
  void load_checkpoint(const std::string& path);
  int64_t step() const { return step_; }

 private:
  int obs_dim() const { return config_.env.observation.vehicles_count * static_cast<int>(config_.env.observation.features.size()); }
  bool has_files() const { return dir_.has_files(); }
  bool logs_decisions() const { return has_files() && llm_ && config_.llm.decision_log; }
  void choose_action(EnvSlot* slot, int64_t step, bool* ask_expert);
  void ask_expert(const std::vector<size_t>& slots);
  void step_slot(EnvSlot* slot, size_t index);
  void reflect_on_crash(const EnvSlot& slot);
  void screen(EnvSlot* slot, size_t index);
  void open_memory();
  void remember(EnvSlot* slot, const sim::StepResult& r);
  void flush_memory();
  memory::Entry entry_of(const expert::DecisionContext& c, int action, const std::string& answer) const;
  std::vector<float> imitation_bonus(bool* train_discriminator);
  void train_discriminator();
  void learn();
  void log(const std::string& line) const { dir_.log(line); }
  void append(const std::string& file, const std::string& lines) const { dir_.append(file, lines); }
  void write_summary(bool interrupted, double seconds) const;

  const TrainConfig config_;
  const RunDirectory dir_;
  std::vector<std::unique_ptr<EnvSlot>> slots_;
  rl::DqnAgent agent_;
  rl::ReplayBuffer replay_;
  std::unique_ptr<llm::Client> llm_;
  std::unique_ptr<expert::Expert> expert_;
  std::unique_ptr<Imitation> imitation_;
  std::unique_ptr<safety::Shield> shield_;
  // the retrieval memory (memory runs)
  std::unique_ptr<memory::Memory> memory_;
  std::unique_ptr<memory::Embedder> embedder_;
  std::unique_ptr<expert::MemoryGuidance> guidance_;
  std::mt19937_64 memory_rng_;
  std::vector<memory::Entry> write_batch_;
  std::string run_id_;
  struct MemoryCounts {
    int64_t size_at_start = 0, candidates = 0, writes = 0, reflections = 0, failures = 0;
  } memory_counts_;
  ThreadPool learners_;  // runs the Q-network and discriminator updates side by side
  std::mt19937_64 explore_rng_, replay_rng_;
  rl::Batch batch_;
  std::vector<float> obs_;  // the observation an action was chosen on
  expert::DecisionTally tally_;
  int64_t reflections_ = 0;           // lines written to reflections.jsonl
  int64_t reflection_fallbacks_ = 0;  // of them, the rule expert's answering for an unusable LLM answer
  int64_t step_ = 0, episodes_ = 0, grad_steps_ = 0;
  double recent_reward_ = 0, recent_collision_ = 0;  // exponential averages over episodes
  double prior_seconds_ = 0;   // wall time of the run before this session (resume)
  double session_start_ = 0;   // steady-clock time this session started
};

// Draws the slot's action source; the agent's and random actions are set
// here, expert actions later for all slots at once.
void Trainer::choose_action(EnvSlot* slot, int64_t step, bool* ask_expert) {
  const AgentConfig& a = config_.agent;
  std::uniform_real_distribution<double> unit(0, 1);
  std::uniform_int_distribution<int> uniform_action(0, sim::kNumActions - 1);
  const int64_t total = config_.run.total_timesteps;
  slot->epsilon = epsilon_at(a, step, total);
  const bool warmup = step < a.learning_starts;
  const double u = unit(explore_rng_);
  const double expert_share =
      a.expert_exploration ? (a.expert_final_eps ? decayed(a, *a.expert_final_eps, step, total) : slot->epsilon) : 0;
  *ask_expert = a.expert_exploration && (warmup || u < expert_share);
  if (*ask_expert) {
    slot->source = rl::ActionSource::kExpert;
  } else if (warmup || u < slot->epsilon) {
    slot->action = uniform_action(explore_rng_);
    slot->source = rl::ActionSource::kRandom;
  } else {
    slot->action = agent_.greedy_action(slot->env.observation().data());
    slot->source = rl::ActionSource::kAgent;
  }
}

// The expert's decisions for the slots that drew it, in one batch.
void Trainer::ask_expert(const std::vector<size_t>& asking) {
  std::vector<expert::DecisionContext> contexts;
  contexts.reserve(asking.size());
  for (size_t k = 0; k < asking.size(); ++k)
    contexts.push_back(expert::context_of(slots_[asking[k]]->env, step_ + static_cast<int64_t>(asking[k])));
  const std::vector<expert::Decision> decisions = expert_->decide_batch(contexts);
  std::string lines;
  for (size_t k = 0; k < asking.size(); ++k) {
    EnvSlot& slot = *slots_[asking[k]];
    const expert::Decision& d = decisions[k];
    slot.action = d.action;
    tally_.add(d);
    if (memory_) {
      slot.decided = contexts[k];
      slot.answer = d.source == expert::DecisionSource::kLlm ? d.rationale : "";
    }
    if (imitation_) {
      const float* obs = slot.env.observation().data();
      imitation_->pairs.add(obs, d.action, 0, obs, false, rl::ActionSource::kExpert);
    }
    if (logs_decisions()) {
      lines += json{{"step", contexts[k].step + 1}, {"env", asking[k]}, {"action", d.action},
                    {"source", expert::decision_source_name(d.source)}, {"parse_mode", d.parse_mode},
                    {"fallback_reason", d.fallback_reason}, {"reasked", d.reasked},
                    {"prompt_hash", d.prompt_hash}, {"latency_s", d.latency_s}}.dump() + "\n";
    }
  }
  if (!lines.empty()) append("decisions.jsonl", lines);
}

// beta * R_imit of the DQN batch under the current discriminator (empty
// without one), and the pairs of its next training step.
std::vector<float> Trainer::imitation_bonus(bool* train_discriminator) {
  *train_discriminator = false;
  if (!imitation_) return {};
  Imitation& im = *imitation_;
  std::vector<float> bonus = im.discriminator.imitation_reward({batch_.obs.data(), batch_.action.data(), batch_.size});
  for (float& b : bonus) {
    im.reward_sum += b;
    b *= static_cast<float>(config_.agent.beta);
  }
  im.reward_count += batch_.size;
  const int n = config_.agent.batch_size;
  if (im.pairs.size() > 0 && replay_.sample_from(rl::ActionSource::kAgent, n, &replay_rng_, &im.agent_batch)) {
    im.pairs.sample(n, &replay_rng_, &im.expert_batch);
    *train_discriminator = true;
  }
  return bonus;
}

void Trainer::train_discriminator() {
  Imitation& im = *imitation_;
  const int n = config_.agent.batch_size;
  const imitation::DiscriminatorStats stats = im.discriminator.train_step(
      {im.expert_batch.obs.data(), im.expert_batch.action.data(), n}, {im.agent_batch.obs.data(), im.agent_batch.action.data(), n});
  im.accuracy_sum += stats.accuracy;
  ++im.steps;
}

void Trainer::learn() {
  const AgentConfig& a = config_.agent;
  if (step_ > a.learning_starts && step_ % a.train_freq == 0) {
    for (int g = 0; g < a.gradient_steps; ++g) {
      replay_.sample(a.batch_size, &replay_rng_, &batch_);
      bool discriminator_step = false;
      const std::vector<float> bonus = imitation_bonus(&discriminator_step);
      // the two learners share nothing: the Q-network and the discriminator
      // train at once on the learner threads (the results do not depend on it)
      learners_.run(discriminator_step ? 2 : 1, [&](int learner) {
        if (learner == 0) {
          agent_.update(batch_, bonus);
        } else {
          train_discriminator();
        }
      });
      ++grad_steps_;
    }
  }
  if (step_ % a.target_update_interval == 0) agent_.sync_target();
}

// The expert's reflection on the crash that ended the slot's episode, as a
// line of reflections.jsonl (the memory stores them).
void Trainer::reflect_on_crash(const EnvSlot& slot) {
  expert::CollisionContext context;
  context.config = &config_.env;
  for (const auto& [state, action] : slot.recent) {
    context.frames.push_back(state);
    context.actions.push_back(action);
  }
  const std::optional<expert::Reflection> r = expert_->reflect(context);
  if (!r) return;
  const sim::EnvState& frame = context.frames[static_cast<size_t>(r->frame)];
  sim::HighwayEnv view(config_.env);
  view.restore(frame);
  ++reflections_;
  reflection_fallbacks_ += r->source == expert::DecisionSource::kFallback;
  if (memory_) {
    expert::DecisionContext c = expert::context_of(view, step_ - static_cast<int64_t>(context.frames.size()) + r->frame);
    memory::Entry e = entry_of(c, r->corrected_action, "Lesson: " + r->lesson + "\nResponse to user:#### " +
                                                          std::to_string(r->corrected_action));
    e.kind = memory::Kind::kReflection;
    e.lesson = r->lesson;
    e.collision = true;
    write_batch_.push_back(std::move(e));
    ++memory_counts_.reflections;
    flush_memory();  // a reflection guides the next decisions at once
  }
  append("reflections.jsonl",
         json{{"step", step_}, {"expert", expert_->name()}, {"source", expert::decision_source_name(r->source)},
              {"frame", r->frame},
              {"frames", context.frames.size()}, {"crash_action", context.actions[static_cast<size_t>(r->frame)]},
              {"corrected_action", r->corrected_action}, {"lesson", r->lesson},
              {"scene_text", expert::scene_text(config_.env, frame, view.available_actions())},
              {"scene_text_version", expert::kSceneTextVersion}}.dump() + "\n");
}

void Trainer::open_memory() {
  const MemoryConfig& m = config_.memory;
  embedder_ = m.embedder == "openai"
                  ? memory::make_openai_embedder(*llm_, m.embedding_model, m.embedding_dimensions, m.embedding_batch)
                  : memory::make_scene_embedder();
  memory_ = std::make_unique<memory::Memory>(m.memory_path, embedder_->name(), embedder_->dimension());
  guidance_ = std::make_unique<expert::MemoryGuidance>(*memory_, *embedder_, m.retrieval_options(),
                                                       m.memory_override_distance);
  memory_rng_.seed(stream_seed(config_.run.seed, kStreamMemory));
  memory_counts_.size_at_start = static_cast<int64_t>(memory_->size());
  std::error_code ec;
  run_id_ = has_files() ? fs::weakly_canonical(dir_.path(), ec).string() : "";
}

// An entry for the scene of `c` with the action taken and the answer that chose it.
memory::Entry Trainer::entry_of(const expert::DecisionContext& c, int action, const std::string& answer) const {
  memory::Entry e;
  const std::string description = expert::scene_description(*c.config, c.state);
  const std::string actions = expert::available_actions_text(c.available);
  e.scene_text = description + "Available actions:\n" + actions;
  e.observation = c.observation;
  e.action = action;
  e.question = expert::decision_question(description, actions);
  e.answer = answer.empty() ? "Response to user:#### " + std::to_string(action) : answer;
  e.run_id = run_id_;
  e.env_step = c.step + 1;
  e.embedding = guidance_->embed(c);
  return e;
}

// The memory's 20 % rule: a collision-free expert step is kept with
// probability memory_write_prob, and written once its outcome over the next
// steps is known (or the episode ends).
void Trainer::remember(EnvSlot* slot, const sim::StepResult& r) {
  for (auto& [entry, steps_left] : slot->pending) {
    entry.collision = entry.collision || r.crashed;
    --steps_left;
  }
  const bool expert_step = slot->decided.has_value() && slot->source == rl::ActionSource::kExpert;
  if (expert_step && !r.crashed) {
    ++memory_counts_.candidates;
    if (std::uniform_real_distribution<double>(0, 1)(memory_rng_) < config_.memory.memory_write_prob) {
      memory::Entry e = entry_of(*slot->decided, slot->action, slot->answer);
      e.reward = r.reward;
      slot->pending.emplace_back(std::move(e), kOutcomeHorizon - 1);
    }
  }
  slot->decided.reset();
  const bool episode_over = r.terminated || r.truncated;
  for (auto it = slot->pending.begin(); it != slot->pending.end();) {
    if (episode_over || it->second <= 0) {
      write_batch_.push_back(std::move(it->first));
      it = slot->pending.erase(it);
    } else {
      ++it;
    }
  }
  if (write_batch_.size() >= kMemoryBatch) flush_memory();
}

// Writes the batch in one transaction; a failure is counted and logged.
void Trainer::flush_memory() {
  if (!memory_ || write_batch_.empty()) return;
  for (memory::Entry& e : write_batch_) e.committed_step = step_;
  try {
    memory_->insert(write_batch_);
    memory_counts_.writes += static_cast<int64_t>(write_batch_.size());
  } catch (const std::runtime_error& e) {  // InputError or EnvironmentError: a counted fallback
    memory_counts_.failures += static_cast<int64_t>(write_batch_.size());
    log("memory: " + std::to_string(write_batch_.size()) + " entries not written: " + e.what());
  }
  write_batch_.clear();
}

// Lets the shield screen the slot's action (by its mode); an intervention
// replaces it, is logged to shield.jsonl and becomes source kShield.
void Trainer::screen(EnvSlot* slot, size_t index) {
  const bool screened = config_.shield.mode == safety::ShieldMode::kAll ||
                        (config_.shield.mode == safety::ShieldMode::kExpert && slot->source == rl::ActionSource::kExpert);
  if (!screened) return;
  const safety::ShieldVerdict v = shield_->screen(safety::situation_of(slot->env), slot->action);
  if (!v.intervened) return;
  append("shield.jsonl", json{{"step", step_ + 1}, {"env", index}, {"source", rl::source_name(slot->source)},
                              {"proposed", slot->action}, {"executed", v.action}, {"risk", v.risk},
                              {"reason", v.reason}}.dump() + "\n");
  if (config_.shield.penalize_proposals) {
    const std::vector<float>& obs = slot->env.observation();
    replay_.add(obs.data(), slot->action, 0.0f, obs.data(), true, rl::ActionSource::kShield);
  }
  slot->action = v.action;
  slot->source = rl::ActionSource::kShield;
}

// Executes the slot's chosen action (after the shield): replay, metrics,
// one gradient phase, and the episode's end.
void Trainer::step_slot(EnvSlot* slot, size_t index) {
  sim::HighwayEnv& env = slot->env;
  if (shield_) screen(slot, index);
  if (expert_) {
    slot->recent.emplace_back(env.state(), slot->action);
    if (slot->recent.size() > kReflectionFrames) slot->recent.pop_front();
  }
  obs_.assign(env.observation().begin(), env.observation().end());
  const sim::StepResult& r = env.step(slot->action);
  ++step_;
  replay_.add(obs_.data(), slot->action, static_cast<float>(r.reward), r.observation->data(), r.terminated, slot->source);
  const sim::Vehicle& ego = env.state().vehicles.front();
  slot->tracker.add_step(r.reward, ego.speed * std::cos(ego.heading), ego.lane, slot->source);
  if (memory_) remember(slot, r);
  learn();
  if (!(r.terminated || r.truncated)) return;
  const EpisodeRecord record = slot->tracker.finish(r.crashed, slot->epsilon, step_, now_seconds());
  append("episodes.csv", episodes_csv_row(record) + "\n");
  if (r.crashed && expert_ && (has_files() || memory_)) reflect_on_crash(*slot);
  slot->recent.clear();
  recent_reward_ = episodes_ == 0 ? record.total_reward : 0.95 * recent_reward_ + 0.05 * record.total_reward;
  recent_collision_ = episodes_ == 0 ? record.collision : 0.95 * recent_collision_ + 0.05 * record.collision;
  ++episodes_;
  env.reset();
  // episodes are numbered as they start: n_envs of them always run
  slot->tracker.start(episodes_ + static_cast<int64_t>(slots_.size()) - 1, step_ + 1, env.state().vehicles.front().lane,
                      now_seconds());
}

TrainOutcome Trainer::run() {
  const int64_t total = config_.run.total_timesteps;
  session_start_ = now_seconds();
  const double session_start = session_start_;
  const int64_t session_first_step = step_, session_first_grad = grad_steps_;
  double last_progress = 0;
  bool interrupted = false;
  std::vector<size_t> asking;
  try {
    while (step_ < total) {
      if (g_stop.load()) {
        interrupted = true;
        break;
      }
      // one lockstep round: every env chooses, the expert answers all that
      // drew it at once, then the envs step in order (a gradient phase each)
      const size_t round = static_cast<size_t>(std::min<int64_t>(static_cast<int64_t>(slots_.size()), total - step_));
      asking.clear();
      for (size_t i = 0; i < round; ++i) {
        bool expert_decides = false;
        choose_action(slots_[i].get(), step_ + static_cast<int64_t>(i), &expert_decides);
        if (expert_decides) asking.push_back(i);
      }
      if (!asking.empty()) ask_expert(asking);
      const int64_t round_first = step_;
      for (size_t i = 0; i < round; ++i) {
        step_slot(slots_[i].get(), i);
        const double now = now_seconds();
        const bool log_due = step_ % config_.run.log_interval == 0;
        if (log_due || (::isatty(2) && has_files() && now - last_progress > 0.5)) {
          last_progress = now;
          const double rate = (step_ - session_first_step) / std::max(now - session_start, 1e-9);
          char line[320];
          std::snprintf(line, sizeof line,
                        "step %lld/%lld  eps %.3f  episodes %lld  reward %.2f  collisions %.2f  expert calls %lld  "
                        "%.0f steps/s  ETA %.0f s",
                        static_cast<long long>(step_), static_cast<long long>(total), slots_[i]->epsilon,
                        static_cast<long long>(episodes_), recent_reward_, recent_collision_,
                        static_cast<long long>(tally_.decisions), rate, (total - step_) / std::max(rate, 1e-9));
          if (log_due) {
            log(line);
          } else if (::isatty(2)) {
            std::fprintf(stderr, "\r%s\033[K", line);
          }
        }
      }
      // checkpoints fall between rounds
      const int64_t interval = config_.run.checkpoint_interval;
      if (has_files() && step_ / interval > round_first / interval && step_ < total) save_checkpoint();
    }
  } catch (const EnvironmentError& e) {
    // a row could not be written (disk full, file-size limit, read-only):
    // stop at once; the last checkpoint and every row before it stay
    throw EnvironmentError(std::string(e.what()) + "; the run stopped at step " + std::to_string(step_) +
                           "; fix it and continue from the last checkpoint with: sarad train --resume " + dir_.path());
  } catch (const llm::Failure& f) {
    // the server refuses for good (key, model, quota): stop with what is
    // written; the last checkpoint stays for a resume once it is fixed
    if (has_files()) {
      write_summary(true, now_seconds() - session_start);
      log("stopped at step " + std::to_string(step_) + ": " + f.what());
    }
    throw InputError(std::string("LLM server: ") + f.what() + "; the run stopped at step " + std::to_string(step_) +
                     (has_files() ? "; fix it and continue with: sarad train --resume " + dir_.path() : ""));
  }
  const double seconds = now_seconds() - session_start;
  TrainOutcome out;
  out.steps = step_;
  out.grad_steps = grad_steps_;
  out.interrupted = interrupted;
  out.env_steps_per_s = (step_ - session_first_step) / std::max(seconds, 1e-9);
  out.grad_steps_per_s = (grad_steps_ - session_first_grad) / std::max(seconds, 1e-9);
  if (memory_ && !interrupted) {
    // the run is over: entries still waiting are written with what is known
    for (auto& slot : slots_) {
      for (auto& [entry, steps_left] : slot->pending) write_batch_.push_back(std::move(entry));
      slot->pending.clear();
    }
    flush_memory();
  }
  if (has_files()) {
    save_checkpoint();
    write_summary(interrupted, seconds);
    if (expert_) log("expert: " + tally_.to_json());
    if (llm_) log("llm: " + llm_->stats().to_json());
    log(std::string(interrupted ? "interrupted" : "finished") + " at step " + std::to_string(step_) +
        "; checkpoint " + dir_.latest_checkpoint());
  }
  return out;
}

void Trainer::write_summary(bool interrupted, double seconds) const {
  const std::vector<EpisodeRecord> episodes = read_episodes_csv(dir_.file("episodes.csv"));
  const int64_t total = step_;
  const int64_t window = std::min(config_.run.summary_window, total / 2);
  const double all_seconds = prior_seconds_ + seconds;
  const json summary = {
      {"total_timesteps", config_.run.total_timesteps},
      {"steps", step_},
      {"grad_steps", grad_steps_},
      {"episodes", episodes.size()},
      {"interrupted", interrupted},
      {"whole_run", summary_json(summarize(episodes, 1))},
      {"last_window", summary_json(summarize(episodes, total - window + 1))},
      {"window_steps", window},
      {"wall_seconds", all_seconds},
      {"env_steps_per_s", step_ / std::max(all_seconds, 1e-9)},
      {"grad_steps_per_s", grad_steps_ / std::max(all_seconds, 1e-9)},
      {"exploration", config_.agent.expert_exploration ? "expert" : "random"},
  };
  json out = summary;
  if (imitation_) {
    const Imitation& im = *imitation_;
    out["imitation"] = {{"mean_imitation_reward", im.reward_count ? im.reward_sum / im.reward_count : 0.0},
                        {"discriminator_accuracy", im.steps ? im.accuracy_sum / im.steps : 0.0},
                        {"discriminator_steps", im.steps},
                        {"expert_pairs", im.pairs.size()}};
  }
  if (expert_) {
    out["expert"] = json::parse(tally_.to_json());
    out["expert"]["kind"] = expert_->name();
    out["expert"]["reflections"] = reflections_;
    out["expert"]["reflection_fallbacks"] = reflection_fallbacks_;
  }
  if (llm_) {
    out["llm"] = json::parse(llm_->stats().to_json());
    out["llm"]["covers"] = "this session";
    out["llm"]["model"] = config_.llm.model;
  }
  if (shield_) {
    out["shield"] = json::parse(shield_->stats().to_json(shield_->predictor().fallbacks()));
    out["shield"]["mode"] = safety::shield_mode_name(config_.shield.mode);
    out["shield"]["predictor"] = shield_->predictor().kind();
    out["shield"]["latency_covers"] = "this session";
  }
  if (memory_) {
    out["memory"] = json::parse(guidance_->stats().to_json());
    out["memory"]["path"] = memory_->path();
    out["memory"]["embedder"] = embedder_->name();
    out["memory"]["size_at_start"] = memory_counts_.size_at_start;
    out["memory"]["size_at_end"] = memory_->size();
    out["memory"]["write_candidates"] = memory_counts_.candidates;
    out["memory"]["writes"] = memory_counts_.writes;
    out["memory"]["reflections_written"] = memory_counts_.reflections;
    out["memory"]["write_failures"] = memory_counts_.failures;
    out["memory"]["latency_covers"] = "this session";
  }
  out["n_envs"] = slots_.size();
  out["replay_size"] = replay_.size();
  write_file_atomic(dir_.file("summary.json"), out.dump(2) + "\n");
}

void Trainer::save_checkpoint() {
  Sections s;
  if (memory_) {
    // everything decided before the checkpoint is in SQLite; entries still
    // waiting for their outcome travel in the checkpoint
    flush_memory();
    memory_->save_index();
    std::ostringstream c, pending;
    for (int64_t v : {memory_counts_.size_at_start, memory_counts_.candidates, memory_counts_.writes,
                      memory_counts_.reflections, memory_counts_.failures})
      write_pod(c, v);
    for (size_t i = 0; i < slots_.size(); ++i) {
      for (const auto& [entry, steps_left] : slots_[i]->pending)
        pending << json{{"slot", i}, {"steps_left", steps_left}, {"entry", json::parse(memory::entry_to_json(entry, true))}}.dump() << "\n";
    }
    s["memory.counters"] = c.str();
    s["memory.pending"] = pending.str();
    s["rng.memory"] = rng_text(memory_rng_);
  }
  s["config"] = to_toml(config_);
  {
    std::ostringstream c;
    write_pod(c, step_);
    write_pod(c, episodes_);
    write_pod(c, grad_steps_);
    write_pod(c, recent_reward_);
    write_pod(c, recent_collision_);
    const double now = now_seconds();
    write_pod(c, slots_.front()->tracker.with_flipped_clock(now));
    write_pod(c, prior_seconds_ + (now - session_start_));
    s["counters"] = c.str();
  }
  s["rng.explore"] = rng_text(explore_rng_);
  s["rng.replay"] = rng_text(replay_rng_);
  for (size_t i = 0; i < slots_.size(); ++i) {
    const EnvSlot& slot = *slots_[i];
    const std::string suffix = i == 0 ? "" : "." + std::to_string(i);
    std::ostringstream e;
    sim::write_state(e, slot.env.state());
    s["env" + suffix] = e.str();
    if (i > 0) {
      std::ostringstream t;
      write_pod(t, slot.tracker.with_flipped_clock(now_seconds()));
      s["tracker" + suffix] = t.str();
    }
    if (expert_) {
      std::ostringstream r;
      write_pod(r, static_cast<uint64_t>(slot.recent.size()));
      for (const auto& [state, action] : slot.recent) {
        sim::write_state(r, state);
        write_pod(r, action);
      }
      s["recent" + suffix] = r.str();
    }
  }
  if (shield_) {
    const safety::ShieldStats& st = shield_->stats();
    std::ostringstream c;
    for (int64_t v : {st.screened, st.interventions, st.emergency_braking, st.lane_keeping, st.lowest_risk}) write_pod(c, v);
    s["shield.counters"] = c.str();
  }
  if (expert_) {
    s["expert.tally"] = tally_.to_json();
    std::ostringstream c;
    write_pod(c, reflections_);
    s["expert.counters"] = c.str();
    std::ostringstream f;
    write_pod(f, reflection_fallbacks_);
    s["expert.reflection_fallbacks"] = f.str();
  }
  {
    std::ostringstream a;
    agent_.save(a);
    s["agent"] = a.str();
  }
  {
    std::ostringstream r;
    replay_.save(r);
    s["replay"] = r.str();
  }
  if (imitation_) {
    std::ostringstream d, p, c;
    imitation_->discriminator.save(d);
    imitation_->pairs.save(p);
    write_pod(c, imitation_->reward_sum);
    write_pod(c, imitation_->reward_count);
    write_pod(c, imitation_->accuracy_sum);
    write_pod(c, imitation_->steps);
    s["imitation.discriminator"] = d.str();
    s["imitation.pairs"] = p.str();
    s["imitation.counters"] = c.str();
  }
  fs::create_directories(dir_.file("checkpoints"));
  write_sections(dir_.latest_checkpoint(), kCheckpointMagic, s);
}

void Trainer::load_checkpoint(const std::string& path) {
  const Sections s = read_sections(path, kCheckpointMagic);
  for (const char* name : {"counters", "rng.explore", "rng.replay", "env", "agent", "replay"}) {
    if (!s.count(name)) throw InputError(path + ": corrupt (no " + name + " section)");
  }
  try {
    std::istringstream c(s.at("counters"));
    step_ = read_pod<int64_t>(c);
    episodes_ = read_pod<int64_t>(c);
    grad_steps_ = read_pod<int64_t>(c);
    recent_reward_ = read_pod<double>(c);
    recent_collision_ = read_pod<double>(c);
    slots_.front()->tracker = read_pod<EpisodeTracker>(c);
    prior_seconds_ = read_pod<double>(c);
    rng_from_text(s.at("rng.explore"), &explore_rng_);
    rng_from_text(s.at("rng.replay"), &replay_rng_);
    const auto section = [&](const std::string& name) -> const std::string& {
      if (!s.count(name)) throw CorruptData("no " + name + " section (a run of another n_envs?)");
      return s.at(name);
    };
    for (size_t i = 0; i < slots_.size(); ++i) {
      EnvSlot& slot = *slots_[i];
      const std::string suffix = i == 0 ? "" : "." + std::to_string(i);
      std::istringstream e(section("env" + suffix));
      slot.env.restore(sim::read_state(e));
      if (i > 0) {
        std::istringstream t(section("tracker" + suffix));
        slot.tracker = read_pod<EpisodeTracker>(t);
      }
      slot.tracker = slot.tracker.with_flipped_clock(now_seconds());
      if (expert_) {
        std::istringstream r(section("recent" + suffix));
        const auto n = read_pod<uint64_t>(r);
        if (n > kReflectionFrames) throw CorruptData("implausible frame count");
        slot.recent.clear();
        for (uint64_t k = 0; k < n; ++k) {
          sim::EnvState state = sim::read_state(r);
          slot.recent.emplace_back(std::move(state), read_pod<int>(r));
        }
      }
    }
    if (shield_) {
      std::istringstream c(section("shield.counters"));
      safety::ShieldStats& st = shield_->mutable_stats();
      for (int64_t* v : {&st.screened, &st.interventions, &st.emergency_braking, &st.lane_keeping, &st.lowest_risk})
        *v = read_pod<int64_t>(c);
    }
    if (memory_) {
      std::istringstream c(section("memory.counters"));
      for (int64_t* v : {&memory_counts_.size_at_start, &memory_counts_.candidates, &memory_counts_.writes,
                         &memory_counts_.reflections, &memory_counts_.failures})
        *v = read_pod<int64_t>(c);
      rng_from_text(section("rng.memory"), &memory_rng_);
      std::istringstream pending(section("memory.pending"));
      for (std::string line; std::getline(pending, line);) {
        const json j = json::parse(line);
        const size_t slot = j.at("slot").get<size_t>();
        if (slot >= slots_.size()) throw CorruptData("pending memory entry of a missing env");
        slots_[slot]->pending.emplace_back(memory::entry_from_json(j.at("entry").dump()), j.at("steps_left").get<int>());
      }
      // the killed run may have written past the checkpoint: those steps are replayed
      const int64_t dropped = memory_->erase_after(run_id_, step_);
      if (dropped > 0) log("memory: dropped " + std::to_string(dropped) + " entries written after the checkpoint");
    }
    if (expert_) {
      tally_ = expert::DecisionTally::from_json(section("expert.tally"));
      std::istringstream c(section("expert.counters"));
      reflections_ = read_pod<int64_t>(c);
      if (s.count("expert.reflection_fallbacks")) {  // absent in checkpoints of earlier versions
        std::istringstream f(s.at("expert.reflection_fallbacks"));
        reflection_fallbacks_ = read_pod<int64_t>(f);
      }
    }
    std::istringstream a(s.at("agent"));
    agent_.load(a);
    std::istringstream r(s.at("replay"));
    replay_.load(r);
    if (imitation_) {
      for (const char* name : {"imitation.discriminator", "imitation.pairs", "imitation.counters"}) {
        if (!s.count(name)) throw CorruptData(std::string("no ") + name + " section");
      }
      std::istringstream d(s.at("imitation.discriminator")), p(s.at("imitation.pairs")), c(s.at("imitation.counters"));
      imitation_->discriminator.load(d);
      imitation_->pairs.load(p);
      imitation_->reward_sum = read_pod<double>(c);
      imitation_->reward_count = read_pod<int64_t>(c);
      imitation_->accuracy_sum = read_pod<double>(c);
      imitation_->steps = read_pod<int64_t>(c);
    }
  } catch (const CorruptData& e) {
    throw InputError(path + ": corrupt (" + e.what() + ")");
  }
}

}  // namespace

void request_stop() { g_stop.store(true); }

std::string latest_checkpoint(const std::string& run_dir) { return RunDirectory(run_dir).latest_checkpoint(); }

TrainOutcome train(const TrainConfig& config, const std::string& run_dir) {
  const RunDirectory dir = RunDirectory::create(run_dir);
  write_file_atomic(dir.file("config.toml"), to_toml(config));
  write_file_atomic(dir.file("episodes.csv"), episodes_csv_header() + "\n");
  Trainer trainer(config, dir);
  trainer.start_fresh();
  return trainer.run();
}

TrainOutcome resume(const std::string& run_dir, std::optional<int64_t> total_timesteps) {
  const RunDirectory dir(run_dir);
  const std::string config_path = dir.file("config.toml");
  if (!fs::exists(config_path) || !fs::exists(dir.file("episodes.csv")))
    throw InputError(run_dir + ": not a run directory (no config.toml / episodes.csv)");
  const std::string checkpoint = dir.latest_checkpoint();
  if (!fs::exists(checkpoint)) throw InputError(checkpoint + ": missing; the run has no checkpoint to resume from");
  TrainConfig config = load_train_config(config_path, {});
  if (total_timesteps) config.run.total_timesteps = *total_timesteps;
  Trainer trainer(config, dir);
  trainer.load_checkpoint(checkpoint);
  if (config.run.total_timesteps < trainer.step())
    throw InputError("--steps " + std::to_string(config.run.total_timesteps) + " is below the checkpoint's step " +
                     std::to_string(trainer.step()));
  // episodes finished after the checkpoint (a killed run) are replayed: drop their rows
  std::vector<EpisodeRecord> rows = read_episodes_csv(dir.file("episodes.csv"));
  std::string csv = episodes_csv_header() + "\n";
  for (const EpisodeRecord& r : rows) {
    if (r.last_step <= trainer.step()) csv += episodes_csv_row(r) + "\n";
  }
  write_file_atomic(dir.file("episodes.csv"), csv);
  if (total_timesteps) write_file_atomic(config_path, to_toml(config));
  dir.append("train.log", "resumed at step " + std::to_string(trainer.step()) + "\n");
  return trainer.run();
}

TrainOutcome train_in_memory(const TrainConfig& config) {
  Trainer trainer(config, RunDirectory());
  trainer.start_fresh();
  return trainer.run();
}

std::unique_ptr<rl::DqnAgent> load_checkpoint_agent(const std::string& path, const TrainConfig& config) {
  const Sections s = read_sections(path, kCheckpointMagic);
  if (!s.count("agent")) throw InputError(path + ": corrupt (no agent section)");
  const int obs_dim = config.env.observation.vehicles_count * static_cast<int>(config.env.observation.features.size());
  auto agent = std::make_unique<rl::DqnAgent>(config.agent.dqn, obs_dim, sim::kNumActions, 0);
  std::istringstream a(s.at("agent"));
  try {
    agent->load(a);
  } catch (const CorruptData& e) {
    throw InputError(path + ": " + e.what());
  }
  return agent;
}

}  // namespace sarad::train
