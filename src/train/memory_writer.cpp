#include "train/memory_writer.h"

#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "base/binary_io.h"
#include "base/rng.h"
#include "expert/memory_guidance.h"
#include "scene/scene_text.h"
#include "expert/openai_embedder.h"
#include "scene/embedder.h"
#include "sim/vec_env.h"

namespace sarad::train {

using nlohmann::json;

struct MemoryWriter::Waiting {
  std::optional<expert::DecisionContext> decided;  // this step's expert decision
  std::string answer;
  std::vector<std::pair<memory::Entry, int>> pending;  // entries and the policy steps left in their horizon
};

namespace {

// The run's id in the memory's rows: its directory's full path.
std::string run_id_of(const RunDirectory& dir) {
  std::error_code ec;
  return dir.has_files() ? std::filesystem::weakly_canonical(dir.path(), ec).string() : "";
}

}  // namespace

MemoryWriter::MemoryWriter(const Run& run, llm::Client* llm)
    : run_(run), config_(run.config), run_id_(run_id_of(run.dir)),
      rng_(stream_seed(config_.run.seed, kStreamMemory)), envs_(static_cast<size_t>(config_.run.n_envs)) {
  const MemoryConfig& m = config_.memory;
  embedder_ = m.embedder == EmbedderKind::kOpenai
                  ? expert::make_openai_embedder(*llm, m.embedding_model, m.embedding_dimensions, m.embedding_batch)
                  : scene::make_scene_embedder();
  memory_ = std::make_unique<memory::Memory>(m.memory_path, embedder_->name(), embedder_->dimension());
  guidance_ = std::make_unique<expert::MemoryGuidance>(*memory_, *embedder_, m.retrieval_options,
                                                       m.memory_override_distance);
  counts_.size_at_start = static_cast<int64_t>(memory_->size());
}

MemoryWriter::~MemoryWriter() = default;

// An entry for the scene of `c` with the action taken and the answer that chose it.
memory::Entry MemoryWriter::entry_of(const expert::DecisionContext& c, int action, const std::string& answer) const {
  memory::Entry e;
  const std::string description = scene::scene_description(*c.config, c.state);
  const std::string actions = scene::available_actions_text(c.available);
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

void MemoryWriter::before_step(Round* round) {
  for (const ExpertCall& call : round->expert_calls) {
    const bool llm_answer = config_.expert.kind == ExpertKind::kLlm && call.decision.source == ActionSource::kExpert;
    Waiting& w = envs_[call.env];
    w.decided = call.context;
    w.answer = llm_answer ? call.decision.rationale : "";
  }
}

void MemoryWriter::after_step(Round* round, size_t env) {
  const Turn& turn = round->turns[env];
  const sim::VecStep& r = *round->result;
  const int i = static_cast<int>(env);
  const bool expert_acted = is_expert(turn.source), crashed = r.crashed[i], episode_over = r.done(i);
  const int action = turn.action;
  const double reward = r.reward[i];
  Waiting& w = envs_[env];
  for (auto& [entry, steps_left] : w.pending) {
    entry.collision = entry.collision || crashed;
    --steps_left;
  }
  if (w.decided && expert_acted && !crashed) {
    ++counts_.candidates;
    if (std::uniform_real_distribution<double>(0, 1)(rng_) < config_.memory.memory_write_prob) {
      memory::Entry e = entry_of(*w.decided, action, w.answer);
      e.reward = reward;
      w.pending.emplace_back(std::move(e), kOutcomeHorizon - 1);
    }
  }
  w.decided.reset();
  for (auto it = w.pending.begin(); it != w.pending.end();) {
    if (episode_over || it->second <= 0) {
      batch_.push_back(std::move(it->first));
      it = w.pending.erase(it);
    } else {
      ++it;
    }
  }
  if (batch_.size() >= kWriteBatch) flush();
}

void MemoryWriter::reflected(const expert::DecisionContext& context, const expert::Reflection& r) {
  memory::Entry e = entry_of(context, r.corrected_action,
                             "Lesson: " + r.lesson + "\nResponse to user:#### " + std::to_string(r.corrected_action));
  e.kind = memory::Kind::kReflection;
  e.lesson = r.lesson;
  e.collision = true;
  batch_.push_back(std::move(e));
  ++counts_.reflections;
  flush();  // a reflection guides the next decisions at once
}

void MemoryWriter::finish() {
  if (run_.interrupted) return;  // they travel in the final checkpoint
  for (Waiting& w : envs_) {
    for (auto& [entry, steps_left] : w.pending) batch_.push_back(std::move(entry));
    w.pending.clear();
  }
  flush();
}

// Writes the batch in one transaction, committed at the run's step; a
// failure is counted and logged.
void MemoryWriter::flush() {
  if (batch_.empty()) return;
  for (memory::Entry& e : batch_) e.committed_step = run_.counts.step;
  try {
    memory_->insert(batch_);
    counts_.writes += static_cast<int64_t>(batch_.size());
  } catch (const std::runtime_error& e) {  // InputError or EnvironmentError: a counted fallback
    counts_.failures += static_cast<int64_t>(batch_.size());
    run_.dir.log("memory: " + std::to_string(batch_.size()) + " entries not written: " + e.what());
  }
  batch_.clear();
}

void MemoryWriter::save(Sections* s) {
  // everything decided before the checkpoint is in SQLite; entries still
  // waiting for their outcome travel in the checkpoint
  flush();
  memory_->save_index();
  std::ostringstream pending, rng;
  for (size_t i = 0; i < envs_.size(); ++i) {
    for (const auto& [entry, steps_left] : envs_[i].pending)
      pending << json{{"env", i}, {"steps_left", steps_left}, {"entry", json::parse(memory::entry_to_json(entry, true))}}.dump()
              << "\n";
  }
  rng << rng_;
  (*s)["memory_writer.v1.counts"] = pod_section(counts_);
  (*s)["memory_writer.v1.pending"] = pending.str();
  (*s)["memory_writer.v1.rng"] = rng.str();
}

void MemoryWriter::load(const Sections& s) {
  counts_ = read_pod_section<MemoryWriterCounts>(s, "memory_writer.v1.counts");
  std::istringstream rng(section_of(s, "memory_writer.v1.rng"));
  rng >> rng_;
  if (!rng) throw CorruptData("memory writer: random generator state");
  std::istringstream pending(section_of(s, "memory_writer.v1.pending"));
  for (std::string line; std::getline(pending, line);) {
    const json j = json::parse(line);
    const size_t env = j.at("env").get<size_t>();
    if (env >= envs_.size()) throw CorruptData("pending memory entry of a missing env");
    envs_[env].pending.emplace_back(memory::entry_from_json(j.at("entry").dump()), j.at("steps_left").get<int>());
  }
  // the killed run may have written past the checkpoint: those steps are replayed
  const int64_t dropped = memory_->erase_after(run_id_, run_.counts.step);
  if (dropped > 0) run_.dir.log("memory: dropped " + std::to_string(dropped) + " entries written after the checkpoint");
}

void MemoryWriter::summary(json* summary) const {
  json out = json::parse(guidance_->stats().to_json());
  out["path"] = memory_->path();
  out["embedder"] = embedder_->name();
  out["size_at_start"] = counts_.size_at_start;
  out["size_at_end"] = memory_->size();
  out["write_candidates"] = counts_.candidates;
  out["writes"] = counts_.writes;
  out["reflections_written"] = counts_.reflections;
  out["write_failures"] = counts_.failures;
  out["latency_covers"] = "this session";
  (*summary)["memory"] = out;
}

}  // namespace sarad::train
