#include "train/trainer.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "base/binary_io.h"
#include "base/blob_file.h"
#include "base/error.h"
#include "base/files.h"
#include "base/progress.h"
#include "base/rng.h"
#include "expert/llm_expert.h"
#include "expert/memory_guidance.h"
#include "expert/rule_expert.h"
#include "scene/scene_text.h"
#include "llm/client.h"
#include "rl/dqn.h"
#include "rl/dqn_learner.h"
#include "rl/ppo.h"
#include "safety/shield.h"
#include "sim/highway_env.h"
#include "sim/state_io.h"
#include "sim/vec_env.h"
#include "train/imitation_learner.h"
#include "train/memory_writer.h"
#include "train/metrics.h"
#include "train/run_directory.h"

namespace sarad::train {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kCheckpointMagic = "SARADCKPT";
// Bumped when the set or layout of the parts' sections changes.
constexpr const char* kCheckpointFormat = "3";
constexpr size_t kReflectionFrames = 3;  // policy steps a reflection looks back on
std::atomic<bool> g_stop{false};

double now_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

json summary_json(const Summary& s) {
  return {{"episodes", s.episodes},           {"from_step", s.from_step},
          {"mean_steps", s.mean_steps},       {"mean_reward_per_step", s.mean_reward_per_step},
          {"mean_total_reward", s.mean_total_reward}, {"collision_rate", s.collision_rate},
          {"mean_speed", s.mean_speed}};
}

int obs_dim_of(const TrainConfig& c) {
  return c.env.observation.vehicles_count * static_cast<int>(c.env.observation.features.size());
}

// What the run sets around its DQN learner.
rl::DqnRun dqn_run(const TrainConfig& c) {
  rl::DqnRun r;
  r.n_envs = c.run.n_envs;
  r.total_steps = c.run.total_timesteps;
  r.penalty_share = c.shield.penalty_share;
  r.learner_threads = c.run.learner_threads;
  return r;
}

// The config's learner, its weights from the run's torch stream and its
// draws from its own streams; `companion` (DQN only) may be null.
std::unique_ptr<rl::Algorithm> make_learner(const TrainConfig& c, rl::BatchCompanion* companion) {
  const uint64_t seed = c.run.seed;
  if (c.algorithm.name == AlgorithmName::kPpo)
    return std::make_unique<rl::PpoLearner>(c.algorithm.ppo, obs_dim_of(c), sim::kNumActions, c.run.n_envs,
                                            c.run.total_timesteps, stream_seed(seed, kStreamTorch),
                                            stream_seed(seed, kStreamExploration));
  return std::make_unique<rl::DqnLearner>(c.agent, dqn_run(c), obs_dim_of(c), sim::kNumActions,
                                          stream_seed(seed, kStreamTorch), stream_seed(seed, kStreamExploration),
                                          stream_seed(seed, kStreamReplay), companion);
}

// The bookkeeping of one of the n_envs envs (the env itself is in the VecEnv).
struct EnvSlot {
  EpisodeTracker tracker;
  // The start states and actions of the last policy steps, oldest first
  // (runs with an expert: the frames of a reflection).
  std::deque<std::pair<sim::EnvState, int>> recent;
  // this round's choice
  int action = sim::kIdle;
  rl::ActionSource source = rl::ActionSource::kRandom;
  double epsilon = 0;
  std::vector<float> observation;  // the observation it was chosen on
  bool penalized = false;          // the shield replaced the proposal: a penalty transition goes first
  int proposed = sim::kIdle;
  std::optional<double> potential; // risk shaping: Phi of the env's current state, once computed
};

// One training run: envs, the learner, the expert, the shield, counters.
class Trainer {
 public:
  Trainer(const TrainConfig& config, RunDirectory dir)
      : config_(config),
        dir_(std::move(dir)),
        envs_(config.env, config.run.n_envs, config.run.seed, config.run.env_threads),
        slots_(static_cast<size_t>(config.run.n_envs)) {
    rl::set_torch_threads(config.run.torch_threads);
    // the shield first: a bad predictor stops the run before anything (a memory) is created
    if (config.shield.mode != safety::ShieldMode::kOff)
      shield_ = safety::make_shield(config.shield, config.env, config.shield.llm_predictor ? &config.llm : nullptr);
    if (shield_ && config.shield.threshold_final) threshold_schedule_.emplace(shield_->options());
    if (config.agent.exploration.expert) {
      const bool openai_embeddings = config.memory.enabled() && config.memory.embedder == EmbedderKind::kOpenai;
      if (config.expert.kind == ExpertKind::kLlm || openai_embeddings) llm_ = std::make_unique<llm::Client>(config.llm);
      if (config.memory.enabled()) {
        std::error_code ec;
        memory_ = std::make_unique<MemoryWriter>(config, llm_.get(), config.run.n_envs,
                                                 has_files() ? fs::weakly_canonical(dir_.path(), ec).string() : "",
                                                 [this](const std::string& line) { log(line); });
      }
      expert::MemoryGuidance* guidance = memory_ ? &memory_->guidance() : nullptr;
      if (config.expert.kind == ExpertKind::kLlm) {
        expert::LlmExpertOptions options;
        options.reask = config.expert.reask;
        auto llm_expert = std::make_unique<expert::LlmExpert>(*llm_, config.expert.rule, options);
        if (guidance) llm_expert->set_few_shots([guidance](const expert::DecisionContext& c) { return guidance->few_shots(c); });
        expert_ = std::move(llm_expert);
      } else if (guidance) {
        expert_ = std::make_unique<expert::MemoryGuidedRuleExpert>(config.expert.rule, *guidance);
      } else {
        expert_ = std::make_unique<expert::RuleExpert>(config.expert.rule);
      }
    }
    if (config.agent.discriminator) imitation_ = std::make_unique<ImitationLearner>(config, obs_dim());
    learner_ = make_learner(config, imitation_.get());
  }

  // Env i starts from seed + i (SB3's vector-env convention).
  void start_fresh() {
    envs_.reset();
    for (size_t i = 0; i < slots_.size(); ++i)
      slots_[i].tracker.start(static_cast<int64_t>(i), 1, env(i).state().vehicles.front().lane, now_seconds());
  }

  TrainOutcome run();
  void set_variant(const VariantName& variant) { variant_ = variant; }
  void save_checkpoint();
  void load_checkpoint(const std::string& path, const Sections& sections);
  int64_t step() const { return counts_.step; }

 private:
  int obs_dim() const { return obs_dim_of(config_); }
  sim::HighwayEnv& env(size_t i) { return envs_.env(static_cast<int>(i)); }
  bool has_files() const { return dir_.has_files(); }
  bool logs_decisions() const { return has_files() && llm_ && config_.llm.decision_log; }
  void log(const std::string& line) const { dir_.log(line); }
  void append(const std::string& file, const std::string& lines) const { dir_.append(file, lines); }
  void choose_actions(size_t round, std::vector<size_t>* asking);
  void ask_expert(const std::vector<size_t>& slots);
  void screen(size_t index);
  void step_round(size_t round, double session_start, int64_t session_first_step);
  void record_step(size_t index, const sim::VecStep& r);
  double potential(size_t index);
  void reflect_on_crash(const EnvSlot& slot);
  void progress(const EnvSlot& slot, double session_start, int64_t session_first_step);
  void write_summary(bool interrupted, double seconds) const;

  const TrainConfig config_;
  VariantName variant_;  // as summary.json names the run ("" when not known: a checkpoint of before)
  const RunDirectory dir_;
  sim::VecEnv envs_;  // the n_envs envs, stepped in lockstep rounds
  std::vector<EnvSlot> slots_;
  std::unique_ptr<llm::Client> llm_;
  std::unique_ptr<MemoryWriter> memory_;  // memory runs
  std::unique_ptr<expert::Expert> expert_;
  std::unique_ptr<ImitationLearner> imitation_;  // the DQN learner's companion: declared before it
  std::unique_ptr<rl::Algorithm> learner_;
  std::unique_ptr<safety::Shield> shield_;
  std::optional<safety::ThresholdSchedule> threshold_schedule_;  // an annealed shield threshold
  std::vector<float> round_obs_;        // this round's observations, n_envs x obs_dim
  std::vector<rl::Choice> choices_;     // the learner's choices for them
  std::vector<int> actions_;  // this round's executed actions
  expert::DecisionTally tally_;
  TrainerCounts counts_;
  ExpertCounts expert_counts_;
  double session_start_ = 0;  // steady-clock time this session started
  ProgressLine progress_line_{0};  // in place on a terminal; the log lines serve other outputs
};

// The learner chooses for every slot in one batch; the slots it leaves to
// the expert are asked later, all at once.
void Trainer::choose_actions(size_t round, std::vector<size_t>* asking) {
  asking->clear();
  const size_t width = static_cast<size_t>(obs_dim());
  round_obs_.resize(round * width);
  choices_.resize(round);
  for (size_t i = 0; i < round; ++i) std::copy(env(i).observation().begin(), env(i).observation().end(), round_obs_.begin() + i * width);
  learner_->act(round_obs_.data(), static_cast<int>(round), counts_.step, choices_.data());
  for (size_t i = 0; i < round; ++i) {
    EnvSlot& slot = slots_[i];
    const rl::Choice& c = choices_[i];
    slot.epsilon = c.epsilon;
    slot.source = c.source;
    if (c.source == rl::ActionSource::kExpert) {
      asking->push_back(i);
    } else {
      slot.action = c.action;
    }
  }
}

// The expert's decisions for the slots that drew it, in one batch.
void Trainer::ask_expert(const std::vector<size_t>& asking) {
  std::vector<expert::DecisionContext> contexts;
  contexts.reserve(asking.size());
  for (size_t k = 0; k < asking.size(); ++k)
    contexts.push_back(expert::context_of(env(asking[k]), counts_.step + static_cast<int64_t>(asking[k])));
  const std::vector<expert::Decision> decisions = expert_->decide_batch(contexts);
  std::string lines;
  for (size_t k = 0; k < asking.size(); ++k) {
    const size_t i = asking[k];
    const expert::Decision& d = decisions[k];
    slots_[i].action = d.action;
    tally_.add(d);
    slots_[i].source = d.source;  // the expert's own answer, a memory's or a fallback
    const bool llm_answer = config_.expert.kind == ExpertKind::kLlm && d.source == ActionSource::kExpert;
    if (memory_) memory_->decided(static_cast<int>(i), contexts[k], llm_answer ? d.rationale : "");
    if (imitation_) imitation_->add_expert_pair(env(i).observation().data(), d.action);
    if (logs_decisions()) {
      lines += json{{"step", contexts[k].step + 1}, {"env", i}, {"action", d.action},
                    {"source", action_source_name(d.source)}, {"parse_mode", d.parse_mode},
                    {"fallback_reason", d.fallback_reason}, {"reasked", d.reasked},
                    {"prompt_hash", d.prompt_hash}, {"latency_s", d.latency_s}}.dump() + "\n";
    }
  }
  if (!lines.empty()) append("decisions.jsonl", lines);
}

// Lets the shield screen slot `index`'s action (by its mode); an
// intervention replaces it, is logged to shield.jsonl (at the env step it
// executes in) and becomes source kShield.
void Trainer::screen(size_t index) {
  EnvSlot& slot = slots_[index];
  slot.penalized = false;
  const bool screened = config_.shield.mode == safety::ShieldMode::kAll ||
                        (config_.shield.mode == safety::ShieldMode::kExpert && is_expert(slot.source));
  if (!screened) return;
  if (threshold_schedule_) shield_->set_threshold(threshold_schedule_->threshold());
  const safety::ShieldVerdict v = shield_->screen(safety::situation_of(env(index)), slot.action);
  if (threshold_schedule_ && slot.source == rl::ActionSource::kAgent) threshold_schedule_->observe(v.risk);
  if (!v.intervened) return;
  append("shield.jsonl", json{{"step", counts_.step + static_cast<int64_t>(index) + 1}, {"env", index},
                              {"source", action_source_name(slot.source)}, {"proposed", slot.action}, {"executed", v.action},
                              {"risk", v.risk}, {"reason", safety::shield_reason_name(v.reason)}}.dump() + "\n");
  slot.penalized = config_.shield.penalize_proposals;
  slot.proposed = slot.action;
  slot.action = v.action;
  slot.source = rl::ActionSource::kShield;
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
  ++expert_counts_.reflections;
  expert_counts_.reflection_fallbacks += r->source == ActionSource::kFallback;
  if (memory_) {
    const int64_t decision_step = counts_.step - static_cast<int64_t>(context.frames.size()) + r->frame;
    memory_->reflected(expert::context_of(view, decision_step), *r, counts_.step);
  }
  append("reflections.jsonl",
         json{{"step", counts_.step}, {"expert", expert_->name()}, {"source", action_source_name(r->source)},
              {"frame", r->frame},
              {"frames", context.frames.size()}, {"crash_action", context.actions[static_cast<size_t>(r->frame)]},
              {"corrected_action", r->corrected_action}, {"lesson", r->lesson},
              {"scene_text", scene::scene_text(config_.env, frame, view.available_actions())},
              {"scene_text_version", scene::kSceneTextVersion}}.dump() + "\n");
}

// Phi(s) of env `index`'s state for risk shaping: -w * the risk of its safest action.
double Trainer::potential(size_t index) {
  const safety::Situation s = safety::situation_of(env(index));
  double lowest = 1;
  for (int a : s.available) lowest = std::min(lowest, shield_->risk(s, a));
  return -config_.agent.risk_shaping * lowest;
}

// Slot `index`'s executed step: the learner's transition, metrics, the memory, and the episode's end (the VecEnv has reset the env
// already).
void Trainer::record_step(size_t index, const sim::VecStep& r) {
  EnvSlot& slot = slots_[index];
  const int i = static_cast<int>(index);
  ++counts_.step;
  if (slot.penalized) {
    // the proposal the shield replaced, as a terminal transition with the penalty reward
    rl::Transition penalty;
    penalty.env = i;
    penalty.obs = penalty.next_obs = slot.observation.data();
    penalty.action = slot.proposed;
    penalty.source = rl::ActionSource::kShield;
    penalty.reward = static_cast<float>(config_.shield.penalty_reward);
    penalty.terminated = penalty.penalty = true;
    learner_->observe(penalty);
  }
  double reward = r.reward[i];
  if (config_.agent.risk_shaping > 0) {
    // env(index) holds s' unless the episode ended (then it has reset): Phi = 0 there
    const double next = r.done(i) ? 0.0 : potential(index);
    reward += config_.agent.dqn.gamma * next - *slot.potential;
    slot.potential = r.done(i) ? std::nullopt : std::optional<double>(next);
  }
  rl::Transition t;
  t.env = i;
  t.obs = slot.observation.data();
  t.action = slot.action;
  t.source = slot.source;
  t.reward = static_cast<float>(reward);
  t.next_obs = r.next_observation(i, obs_dim());
  t.terminated = r.terminated[i];
  t.truncated = r.truncated[i];
  learner_->observe(t);
  slot.tracker.add_step(r.reward[i], r.forward_speed[i], r.lane[i], slot.source);
  if (memory_)
    memory_->stepped(i, is_expert(slot.source), slot.action, r.reward[i], r.crashed[i], r.done(i),
                     counts_.step);
  if (!r.done(i)) return;
  const double now = now_seconds();
  EpisodeRecord record = slot.tracker.finish(r.crashed[i], slot.epsilon, counts_.step, now);
  record.run_seconds = counts_.prior_seconds + (now - session_start_);
  append("episodes.csv", episodes_csv_row(record) + "\n");
  if (r.crashed[i] && expert_ && (has_files() || memory_)) reflect_on_crash(slot);
  slot.recent.clear();
  counts_.recent_reward = counts_.episodes == 0 ? record.total_reward : 0.95 * counts_.recent_reward + 0.05 * record.total_reward;
  counts_.recent_collision = counts_.episodes == 0 ? record.collision : 0.95 * counts_.recent_collision + 0.05 * record.collision;
  ++counts_.episodes;
  // episodes are numbered as they start: n_envs of them always run
  slot.tracker.start(counts_.episodes + static_cast<int64_t>(slots_.size()) - 1, counts_.step + 1,
                     env(index).state().vehicles.front().lane, now_seconds());
}

// One lockstep round over the first `round` envs: every env chooses, the
// expert answers all that drew it at once, the shield screens, the envs step
// together, then each env's step is recorded in order, then the learner
// trains if it is due.
void Trainer::step_round(size_t round, double session_start, int64_t session_first_step) {
  std::vector<size_t> asking;
  choose_actions(round, &asking);
  if (!asking.empty()) ask_expert(asking);
  actions_.assign(round, sim::kIdle);
  for (size_t i = 0; i < round; ++i) {
    if (shield_) screen(i);
    EnvSlot& slot = slots_[i];
    if (expert_) {
      slot.recent.emplace_back(env(i).state(), slot.action);
      if (slot.recent.size() > kReflectionFrames) slot.recent.pop_front();
    }
    slot.observation.assign(env(i).observation().begin(), env(i).observation().end());
    if (config_.agent.risk_shaping > 0 && !slot.potential) slot.potential = potential(i);
    actions_[i] = slot.action;
  }
  const sim::VecStep& r = envs_.step(actions_);
  for (size_t i = 0; i < round; ++i) {
    record_step(i, r);
    progress(slots_[i], session_start, session_first_step);
  }
  counts_.grad_steps += learner_->update(counts_.step);
}

// The progress line: in place on a terminal, a plain log line every log_interval steps.
void Trainer::progress(const EnvSlot& slot, double session_start, int64_t session_first_step) {
  const int64_t step = counts_.step, total = config_.run.total_timesteps;
  const bool log_due = step % config_.run.log_interval == 0;
  if (!log_due && !(has_files() && progress_line_.terminal())) return;
  const double rate = (step - session_first_step) / std::max(now_seconds() - session_start, 1e-9);
  char line[320];
  std::snprintf(line, sizeof line,
                "step %lld/%lld  eps %.3f  episodes %lld  reward %.2f  collisions %.2f  expert calls %lld  %.0f steps/s  %s",
                static_cast<long long>(step), static_cast<long long>(total), slot.epsilon,
                static_cast<long long>(counts_.episodes), counts_.recent_reward, counts_.recent_collision,
                static_cast<long long>(tally_.decisions), rate, eta_text(static_cast<double>(total - step), rate).c_str());
  if (log_due) {
    log(line);
  } else {
    progress_line_.show(line);
  }
}

TrainOutcome Trainer::run() {
  const int64_t total = config_.run.total_timesteps;
  session_start_ = now_seconds();
  const double session_start = session_start_;
  const int64_t session_first_step = counts_.step, session_first_grad = counts_.grad_steps;
  bool interrupted = false;
  try {
    while (counts_.step < total) {
      if (g_stop.load()) {
        interrupted = true;
        break;
      }
      const size_t round = static_cast<size_t>(std::min<int64_t>(static_cast<int64_t>(slots_.size()), total - counts_.step));
      const int64_t round_first = counts_.step;
      step_round(round, session_start, session_first_step);
      // checkpoints fall between rounds
      const int64_t interval = config_.run.checkpoint_interval;
      if (has_files() && counts_.step / interval > round_first / interval && counts_.step < total) save_checkpoint();
    }
  } catch (const EnvironmentError& e) {
    // a row could not be written (disk full, file-size limit, read-only):
    // stop at once; the last checkpoint and every row before it stay
    throw EnvironmentError(std::string(e.what()) + "; the run stopped at step " + std::to_string(counts_.step) +
                           "; fix it and continue from the last checkpoint with: sarad train --resume " + dir_.path());
  } catch (const llm::Failure& f) {
    // the server refuses for good (key, model, quota): stop with what is
    // written; the last checkpoint stays for a resume once it is fixed
    if (has_files()) {
      write_summary(true, now_seconds() - session_start);
      log("stopped at step " + std::to_string(counts_.step) + ": " + f.what());
    }
    throw InputError(std::string("LLM server: ") + f.what() + "; the run stopped at step " + std::to_string(counts_.step) +
                     (has_files() ? "; fix it and continue with: sarad train --resume " + dir_.path() : ""));
  }
  const double seconds = now_seconds() - session_start;
  TrainOutcome out;
  out.steps = counts_.step;
  out.grad_steps = counts_.grad_steps;
  out.interrupted = interrupted;
  out.env_steps_per_s = (counts_.step - session_first_step) / std::max(seconds, 1e-9);
  out.grad_steps_per_s = (counts_.grad_steps - session_first_grad) / std::max(seconds, 1e-9);
  if (memory_ && !interrupted) memory_->finish(counts_.step);
  if (has_files()) {
    save_checkpoint();
    write_summary(interrupted, seconds);
    if (expert_) log("expert: " + tally_.to_json());
    if (llm_) log("llm: " + llm_->stats().to_json());
    log(std::string(interrupted ? "interrupted" : "finished") + " at step " + std::to_string(counts_.step) +
        "; checkpoint " + dir_.latest_checkpoint());
  }
  return out;
}

void Trainer::write_summary(bool interrupted, double seconds) const {
  const std::vector<EpisodeRecord> episodes = read_episodes_csv(dir_.file("episodes.csv"));
  const int64_t total = counts_.step;
  const int64_t window = std::min(config_.run.summary_window, total / 2);
  const double all_seconds = counts_.prior_seconds + seconds;
  json out = {
      {"total_timesteps", config_.run.total_timesteps},
      {"steps", counts_.step},
      {"grad_steps", counts_.grad_steps},
      {"episodes", episodes.size()},
      {"interrupted", interrupted},
      {"whole_run", summary_json(summarize(episodes, 1))},
      {"last_window", summary_json(summarize(episodes, total - window + 1))},
      {"window_steps", window},
      {"wall_seconds", all_seconds},
      {"env_steps_per_s", counts_.step / std::max(all_seconds, 1e-9)},
      {"grad_steps_per_s", counts_.grad_steps / std::max(all_seconds, 1e-9)},
      {"algorithm", algorithm_name(config_.algorithm.name)},
      {"exploration", config_.algorithm.name == AlgorithmName::kPpo ? "policy" : config_.agent.exploration.expert ? "expert" : "random"},
  };
  if (!variant_.name.empty()) out["variant"] = variant_.name;
  if (!variant_.note.empty()) out["variant_note"] = variant_.note;
  if (imitation_) out["imitation"] = json::parse(imitation_->summary_json());
  if (expert_) {
    out["expert"] = json::parse(tally_.to_json());
    out["expert"]["kind"] = expert_->name();
    out["expert"]["reflections"] = expert_counts_.reflections;
    out["expert"]["reflection_fallbacks"] = expert_counts_.reflection_fallbacks;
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
    if (threshold_schedule_) {
      out["shield"]["annealed_threshold"] = threshold_schedule_->threshold();
      out["shield"]["agent_risk"] = threshold_schedule_->agent_risk();
    }
  }
  if (memory_) out["memory"] = json::parse(memory_->summary_json());
  out["n_envs"] = slots_.size();
  if (config_.algorithm.name == AlgorithmName::kPpo) {
    out["ppo"] = json::parse(learner_->summary_json());
  } else {
    out.update(json::parse(learner_->summary_json()));  // replay_size (and penalty_replay_size) at the top, as before
  }
  write_file_atomic(dir_.file("summary.json"), out.dump(2) + "\n");
}

// Every part writes its own sections; names carry their version.
void Trainer::save_checkpoint() {
  Sections s;
  s["format"] = kCheckpointFormat;
  s["config"] = to_toml(config_);
  if (!variant_.name.empty()) s["variant.v1"] = json{{"name", variant_.name}, {"note", variant_.note}}.dump();
  const double now = now_seconds();
  TrainerCounts counts = counts_;
  counts.prior_seconds += now - session_start_;
  s["trainer.v1.counts"] = pod_section(counts);
  for (size_t i = 0; i < slots_.size(); ++i) {
    const EnvSlot& slot = slots_[i];
    std::ostringstream e;
    sim::write_state(e, envs_.env(static_cast<int>(i)).state());
    write_pod(e, slot.tracker.with_flipped_clock(now));
    write_pod(e, static_cast<uint64_t>(slot.recent.size()));
    for (const auto& [state, action] : slot.recent) {
      sim::write_state(e, state);
      write_pod(e, action);
    }
    s["env.v1." + std::to_string(i)] = e.str();
  }
  if (shield_) s["shield.v1.counts"] = pod_section(static_cast<const safety::ShieldCounts&>(shield_->stats()));
  if (threshold_schedule_) s["shield.v1.agent_risk"] = pod_section(threshold_schedule_->agent_risk());
  if (expert_) {
    s["expert.v1.tally"] = tally_.to_json();
    s["expert.v1.counts"] = pod_section(expert_counts_);
  }
  learner_->save(&s);
  if (imitation_) imitation_->save(&s);
  if (memory_) memory_->save(&s, counts_.step);
  fs::create_directories(dir_.file("checkpoints"));
  write_sections(dir_.latest_checkpoint(), kCheckpointMagic, s);
}

// Throws InputError when `s` (read from `path`) is a checkpoint of another sarad version.
void check_checkpoint_format(const Sections& s, const std::string& path) {
  if (!s.count("format") || s.at("format") != kCheckpointFormat)
    throw InputError(path + ": a checkpoint of another sarad version (format " + (s.count("format") ? s.at("format") : "1") +
                     ", this sarad reads " + kCheckpointFormat + "); resume it with that version or start the run again");
}

// The keys of `config` that differ from the config the checkpoint `s` was
// trained with (its "config" section, to_toml's text), but for those a
// resume may change. Every checkpoint sarad has written records it (since
// the first format); one without the record would be resumed unchecked.
std::vector<std::string> changes_since(const Sections& s, const TrainConfig& config) {
  if (!s.count("config")) return {};
  return changed_config_keys(s.at("config"), to_toml(config));
}

std::string joined(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& item : items) out += (out.empty() ? "" : ", ") + item;
  return out;
}

void Trainer::load_checkpoint(const std::string& path, const Sections& s) {
  check_checkpoint_format(s, path);
  try {
    counts_ = read_pod_section<TrainerCounts>(s, "trainer.v1.counts");
    const double now = now_seconds();
    for (size_t i = 0; i < slots_.size(); ++i) {
      EnvSlot& slot = slots_[i];
      const std::string name = "env.v1." + std::to_string(i);
      if (!s.count(name)) throw CorruptData("no " + name + " section (a run of another n_envs?)");
      std::istringstream e(s.at(name));
      envs_.env(static_cast<int>(i)).restore(sim::read_state(e));
      slot.tracker = read_pod<EpisodeTracker>(e).with_flipped_clock(now);
      const auto n = read_pod<uint64_t>(e);
      if (n > kReflectionFrames) throw CorruptData("implausible frame count");
      slot.recent.clear();
      for (uint64_t k = 0; k < n; ++k) {
        sim::EnvState state = sim::read_state(e);
        slot.recent.emplace_back(std::move(state), read_pod<int>(e));
      }
    }
    if (shield_)
      static_cast<safety::ShieldCounts&>(shield_->mutable_stats()) = read_pod_section<safety::ShieldCounts>(s, "shield.v1.counts");
    if (threshold_schedule_) threshold_schedule_->restore(read_pod_section<double>(s, "shield.v1.agent_risk"));
    if (expert_) {
      tally_ = expert::DecisionTally::from_json(section_of(s, "expert.v1.tally"));
      expert_counts_ = read_pod_section<ExpertCounts>(s, "expert.v1.counts");
    }
    learner_->load(s);
    if (imitation_) imitation_->load(s);
    if (memory_) memory_->load(s, counts_.step);
    if (s.count("variant.v1")) {  // checkpoints of before it keep no name
      try {
        const json v = json::parse(s.at("variant.v1"));
        variant_ = {v.at("name").get<std::string>(), v.at("note").get<std::string>()};
      } catch (const json::exception&) {
        throw CorruptData("variant section");
      }
    }
  } catch (const CorruptData& e) {
    throw InputError(path + ": corrupt (" + e.what() + ")");
  }
}

}  // namespace

void request_stop() { g_stop.store(true); }

std::string latest_checkpoint(const std::string& run_dir) { return RunDirectory(run_dir).latest_checkpoint(); }

TrainOutcome train(const TrainConfig& config, const std::string& run_dir, const VariantName& variant) {
  const RunDirectory dir = RunDirectory::create(run_dir);
  write_file_atomic(dir.file("config.toml"), to_toml(config));
  write_file_atomic(dir.file("episodes.csv"), episodes_csv_header() + "\n");
  if (!variant.note.empty()) dir.log("variant " + variant.name + ": " + variant.note);
  Trainer trainer(config, dir);
  trainer.set_variant(variant);
  trainer.start_fresh();
  return trainer.run();
}

namespace {

// Keeps the lines of a step-stamped JSON-lines log (shield.jsonl, ...) at or
// before `step`: the resumed run writes the later ones again.
void drop_lines_after(const std::string& path, int64_t step) {
  if (!fs::exists(path)) return;
  std::istringstream in(read_file(path));
  std::string kept;
  int number = 0;
  for (std::string line; std::getline(in, line);) {
    ++number;
    int64_t at = 0;
    try {
      at = json::parse(line).at("step").get<int64_t>();
    } catch (const json::exception& e) {
      throw InputError(path + ":" + std::to_string(number) + ": not a log line with a step (" + e.what() + ")");
    }
    if (at <= step) kept += line + "\n";
  }
  write_file_atomic(path, kept);
}

}  // namespace

TrainOutcome resume(const std::string& run_dir, std::optional<int64_t> total_timesteps) {
  RunDirectory dir(run_dir);
  const std::string config_path = dir.file("config.toml");
  if (!fs::exists(config_path) || !fs::exists(dir.file("episodes.csv")))
    throw InputError(run_dir + ": not a run directory (no config.toml / episodes.csv)");
  dir.lock();  // one process at a time continues it
  const std::string checkpoint = dir.latest_checkpoint();
  if (!fs::exists(checkpoint)) throw InputError(checkpoint + ": missing; the run has no checkpoint to resume from");
  const Sections sections = read_sections(checkpoint, kCheckpointMagic);
  check_checkpoint_format(sections, checkpoint);
  TrainConfig config = load_train_config(config_path, {});
  if (total_timesteps) {
    config.run.total_timesteps = *total_timesteps;
    check_total_timesteps(config, "--steps");
  }
  // the run continues the config it was trained with: an edited config.toml is refused
  if (const std::vector<std::string> changed = changes_since(sections, config); !changed.empty()) {
    std::string at;
    try {
      at = " at step " + std::to_string(read_pod_section<TrainerCounts>(sections, "trainer.v1.counts").step);
    } catch (const CorruptData&) {
    }
    throw InputError(config_path + ": changed since the checkpoint" + at + " was written: " + joined(changed) +
                     "; a resume may change only " + joined(keys_resume_may_change()) +
                     " (undo the change, or train a new run with --out)");
  }
  Trainer trainer(config, dir);
  trainer.load_checkpoint(checkpoint, sections);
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
  for (const char* log : {"shield.jsonl", "reflections.jsonl", "decisions.jsonl"}) drop_lines_after(dir.file(log), trainer.step());
  if (total_timesteps) write_file_atomic(config_path, to_toml(config));
  dir.append("train.log", "resumed at step " + std::to_string(trainer.step()) + "\n");
  return trainer.run();
}

TrainOutcome train_in_memory(const TrainConfig& config) {
  Trainer trainer(config, RunDirectory());
  trainer.start_fresh();
  return trainer.run();
}

std::vector<std::string> config_changes_since_checkpoint(const std::string& run_dir, const TrainConfig& config) {
  const std::string checkpoint = latest_checkpoint(run_dir);
  if (!fs::exists(checkpoint)) return {};
  const Sections sections = read_sections(checkpoint, kCheckpointMagic);
  check_checkpoint_format(sections, checkpoint);
  return changes_since(sections, config);
}

RunCounters read_checkpoint_counters(const std::string& path) {
  const Sections s = read_sections(path, kCheckpointMagic);
  RunCounters c;
  try {
    c.trainer = read_pod_section<TrainerCounts>(s, "trainer.v1.counts");
    if (s.count("expert.v1.counts")) c.expert = read_pod_section<ExpertCounts>(s, "expert.v1.counts");
    if (s.count("imitation.v1.counts")) c.imitation = read_pod_section<ImitationCounts>(s, "imitation.v1.counts");
    if (s.count("shield.v1.counts")) c.shield = read_pod_section<safety::ShieldCounts>(s, "shield.v1.counts");
    if (s.count("memory_writer.v1.counts")) c.memory = read_pod_section<MemoryWriterCounts>(s, "memory_writer.v1.counts");
  } catch (const CorruptData& e) {
    throw InputError(path + ": corrupt (" + e.what() + ")");
  }
  return c;
}

std::optional<double> read_checkpoint_agent_risk(const std::string& path) {
  const Sections s = read_sections(path, kCheckpointMagic);
  if (!s.count("shield.v1.agent_risk")) return std::nullopt;
  try {
    return read_pod_section<double>(s, "shield.v1.agent_risk");
  } catch (const CorruptData& e) {
    throw InputError(path + ": corrupt (" + e.what() + ")");
  }
}

std::unique_ptr<rl::Algorithm> load_checkpoint_learner(const std::string& path, const TrainConfig& config) {
  const Sections s = read_sections(path, kCheckpointMagic);
  std::unique_ptr<rl::Algorithm> learner = make_learner(config, nullptr);
  try {
    learner->load(s);
  } catch (const CorruptData& e) {
    throw InputError(path + ": corrupt (" + e.what() + ")");
  }
  return learner;
}

std::unique_ptr<rl::DqnAgent> load_checkpoint_agent(const std::string& path, const TrainConfig& config) {
  const Sections s = read_sections(path, kCheckpointMagic);
  if (!s.count("agent.v1")) throw InputError(path + ": corrupt (no agent section)");
  auto agent = std::make_unique<rl::DqnAgent>(config.agent.dqn, obs_dim_of(config), sim::kNumActions, 0);
  std::istringstream a(s.at("agent.v1"));
  try {
    agent->load(a);
  } catch (const CorruptData& e) {
    throw InputError(path + ": " + e.what());
  }
  return agent;
}

}  // namespace sarad::train
