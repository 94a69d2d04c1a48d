#include "train/trainer.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "base/binary_io.h"
#include "base/blob_file.h"
#include "base/error.h"
#include "base/files.h"
#include "llm/client.h"
#include "rl/dqn.h"
#include "train/crash_reflection.h"
#include "train/env_driver.h"
#include "train/expert_stage.h"
#include "train/imitation_learner.h"
#include "train/learner.h"
#include "train/llm_client_part.h"
#include "train/memory_writer.h"
#include "train/metrics.h"
#include "train/progress_report.h"
#include "train/risk_shaping.h"
#include "train/run_directory.h"
#include "train/run_record.h"
#include "train/shield_stage.h"
#include "train/trainer_loop.h"

namespace sarad::train {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kCheckpointMagic = "SARADCKPT";
// Bumped when the set or layout of the parts' sections changes.
constexpr const char* kCheckpointFormat = "3";
std::atomic<bool> g_stop{false};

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

}  // namespace

double steady_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

Trainer::Trainer(const TrainConfig& config, RunDirectory dir, const VariantName& variant, std::function<double()> clock)
    : config_(config), dir_(std::move(dir)), run_{config_, dir_, {}, std::move(clock)} {
  rl::set_torch_threads(config_.run.torch_threads);
  run_.session_start = run_.clock();
  const bool expert = config_.asks_expert();
  record_ = std::make_unique<RunRecord>(run_, variant);
  driver_ = std::make_unique<EnvDriver>(run_, expert ? CrashReflection::kFrames : 0);
  if (config_.shield.mode != safety::ShieldMode::kOff) shield_ = std::make_unique<ShieldStage>(run_, *driver_);
  if (expert) {
    const bool openai_embeddings = config_.memory.enabled() && config_.memory.embedder == EmbedderKind::kOpenai;
    if (config_.expert.kind == ExpertKind::kLlm || openai_embeddings) llm_ = std::make_unique<LlmClientPart>(run_);
    llm::Client* llm = llm_ ? &llm_->client() : nullptr;
    if (config_.memory.enabled()) memory_ = std::make_unique<MemoryWriter>(run_, llm);
    expert_ = std::make_unique<ExpertStage>(run_, *driver_, llm, memory_ ? &memory_->guidance() : nullptr);
  }
  if (config_.agent.discriminator) imitation_ = std::make_unique<ImitationLearner>(config_, obs_dim_of(config_));
  learner_ = std::make_unique<Learner>(run_, imitation_.get());
  if (config_.agent.risk_shaping > 0) shaping_ = std::make_unique<RiskShaping>(run_, *driver_, shield_->shield());
  if (expert_) reflection_ = std::make_unique<CrashReflection>(run_, *driver_, expert_->expert(), memory_.get());
  progress_ = std::make_unique<ProgressReport>(run_, expert_.get());
  // the order the loop drives them in (train/part.h): the expert answers
  // before the imitation learner and the memory take its decisions and the
  // shield screens them; the env driver remembers the screened action; risk
  // shaping sets the reward the learner observes; the memory takes a step
  // before a reflection on it; the env driver ends an episode after the
  // reflection on its history; progress shows the counts of the whole step
  for (Part* part : {static_cast<Part*>(record_.get()), static_cast<Part*>(expert_.get()),
                     static_cast<Part*>(imitation_.get()), static_cast<Part*>(shield_.get()),
                     static_cast<Part*>(shaping_.get()), static_cast<Part*>(learner_.get()),
                     static_cast<Part*>(memory_.get()), static_cast<Part*>(reflection_.get()),
                     static_cast<Part*>(driver_.get()), static_cast<Part*>(llm_.get()),
                     static_cast<Part*>(progress_.get())}) {
    if (part) parts_.push_back(part);
  }
}

Trainer::~Trainer() = default;

void Trainer::start_fresh() { driver_->start_fresh(); }

// One lockstep round over the first `n` envs (train/part.h).
void Trainer::step_round(size_t n) {
  driver_->begin_round(n, &round_);
  learner_->act(&round_);
  for (Part* part : parts_) part->before_step(&round_);
  driver_->step(&round_);
  for (size_t i = 0; i < n; ++i) {
    ++run_.counts.step;
    for (Part* part : parts_) part->after_step(&round_, i);
  }
  run_.counts.grad_steps += learner_->update();
}

// Rounds until the budget is done or a stop is requested, with checkpoints
// between them.
void Trainer::train_rounds() {
  TrainerCounts& counts = run_.counts;
  const int64_t total = config_.run.total_timesteps, interval = config_.run.checkpoint_interval;
  while (counts.step < total) {
    if (g_stop.load()) {
      run_.interrupted = true;
      return;
    }
    const int64_t round_first = counts.step;
    step_round(static_cast<size_t>(std::min<int64_t>(static_cast<int64_t>(driver_->size()), total - counts.step)));
    if (dir_.has_files() && counts.step / interval > round_first / interval && counts.step < total) save_checkpoint();
  }
}

TrainOutcome Trainer::run() {
  const TrainerCounts& counts = run_.counts;
  run_.session_start = run_.clock();
  run_.session_first_step = counts.step;
  const int64_t session_first_grad = counts.grad_steps;
  try {
    train_rounds();
  } catch (const EnvironmentError& e) {
    // a row could not be written (disk full, file-size limit, read-only):
    // stop at once; the last checkpoint and every row before it stay
    throw EnvironmentError(std::string(e.what()) + "; the run stopped at step " + std::to_string(counts.step) +
                           "; fix it and continue from the last checkpoint with: sarad train --resume " + dir_.path());
  } catch (const llm::Failure& f) {
    // the server refuses for good (key, model, quota): stop with what is
    // written; the last checkpoint stays for a resume once it is fixed
    run_.interrupted = true;
    if (dir_.has_files()) {
      write_summary();
      dir_.log("stopped at step " + std::to_string(counts.step) + ": " + f.what());
    }
    throw InputError(std::string("LLM server: ") + f.what() + "; the run stopped at step " + std::to_string(counts.step) +
                     (dir_.has_files() ? "; fix it and continue with: sarad train --resume " + dir_.path() : ""));
  }
  const double seconds = run_.clock() - run_.session_start;
  TrainOutcome out;
  out.steps = counts.step;
  out.grad_steps = counts.grad_steps;
  out.interrupted = run_.interrupted;
  out.env_steps_per_s = (counts.step - run_.session_first_step) / std::max(seconds, 1e-9);
  out.grad_steps_per_s = (counts.grad_steps - session_first_grad) / std::max(seconds, 1e-9);
  end_session();
  return out;
}

// Every part's finish, then (with files) the final checkpoint, summary.json
// and the closing lines of train.log.
void Trainer::end_session() {
  for (Part* part : parts_) part->finish();
  if (!dir_.has_files()) return;
  save_checkpoint();
  write_summary();
  for (const Part* part : parts_) part->log_totals();
  dir_.log(std::string(run_.interrupted ? "interrupted" : "finished") + " at step " + std::to_string(run_.counts.step) +
           "; checkpoint " + dir_.latest_checkpoint());
}

void Trainer::write_summary() const {
  json out = json::object();
  for (const Part* part : parts_) part->summary(&out);
  write_file_atomic(dir_.file("summary.json"), out.dump(2) + "\n");
}

Sections Trainer::checkpoint() {
  Sections s;
  s["format"] = kCheckpointFormat;
  for (Part* part : parts_) {
    Sections own;
    part->save(&own);
    for (auto& [name, bytes] : own) {
      if (!s.emplace(name, std::move(bytes)).second) throw std::logic_error("checkpoint section " + name + " written by two parts");
    }
  }
  return s;
}

void Trainer::save_checkpoint() {
  const Sections s = checkpoint();
  fs::create_directories(dir_.file("checkpoints"));
  write_sections(dir_.latest_checkpoint(), kCheckpointMagic, s);
}

void Trainer::load_checkpoint(const std::string& path, const Sections& s) {
  check_checkpoint_format(s, path);
  try {
    for (Part* part : parts_) part->load(s);
  } catch (const CorruptData& e) {
    throw InputError(path + ": corrupt (" + e.what() + ")");
  }
}

void request_stop() { g_stop.store(true); }

std::string latest_checkpoint(const std::string& run_dir) { return RunDirectory(run_dir).latest_checkpoint(); }

TrainOutcome train(const TrainConfig& config, const std::string& run_dir, const VariantName& variant) {
  const RunDirectory dir = RunDirectory::create(run_dir);
  write_file_atomic(dir.file("config.toml"), to_toml(config));
  write_file_atomic(dir.file("episodes.csv"), episodes_csv_header() + "\n");
  if (!variant.note.empty()) dir.log("variant " + variant.name + ": " + variant.note);
  Trainer trainer(config, dir, variant);
  trainer.start_fresh();
  return trainer.run();
}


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
  dir.drop_rows_after(trainer.step());  // a killed run's, which the resumed run writes again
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
  auto agent = std::make_unique<rl::DqnAgent>(config.agent.dqn, obs_dim_of(config), action_count_of(config), 0);
  std::istringstream a(s.at("agent.v1"));
  try {
    agent->load(a);
  } catch (const CorruptData& e) {
    throw InputError(path + ": " + e.what());
  }
  return agent;
}

}  // namespace sarad::train
