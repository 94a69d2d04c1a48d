#include "train/expert_stage.h"

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "expert/llm_expert.h"
#include "expert/memory_guidance.h"
#include "expert/planner.h"
#include "expert/rule_expert.h"

namespace sarad::train {

using nlohmann::json;

ExpertStage::ExpertStage(const Run& run, EnvDriver& envs, llm::Client* llm, expert::MemoryGuidance* guidance)
    : run_(run), envs_(envs), logs_decisions_(run.dir.has_files() && llm && run.config.llm.decision_log) {
  const TrainConfig& c = run.config;
  if (c.expert.kind == ExpertKind::kPlanner) {
    expert_ = std::make_unique<expert::Planner>(c.expert.planner);
  } else if (c.expert.kind == ExpertKind::kLlm) {
    expert::LlmExpertOptions options;
    options.reask = c.expert.reask;
    auto llm_expert = std::make_unique<expert::LlmExpert>(*llm, c.expert.rule, options);
    if (guidance) llm_expert->set_few_shots([guidance](const expert::DecisionContext& d) { return guidance->few_shots(d); });
    expert_ = std::move(llm_expert);
  } else if (guidance) {
    expert_ = std::make_unique<expert::MemoryGuidedRuleExpert>(c.expert.rule, *guidance);
  } else {
    expert_ = std::make_unique<expert::RuleExpert>(c.expert.rule);
  }
}

void ExpertStage::before_step(Round* round) {
  // the contexts of the turns that drew the expert or want its label, decided in one batch
  std::vector<size_t> asking;
  std::vector<expert::DecisionContext> contexts;
  for (size_t i = 0; i < round->turns.size(); ++i) {
    if (round->turns[i].source != rl::ActionSource::kExpert && !round->turns[i].label) continue;
    asking.push_back(i);
    contexts.push_back(expert::context_of(envs_.env(i), round->first_step + static_cast<int64_t>(i)));
  }
  if (asking.empty()) return;
  std::vector<expert::Decision> decisions = expert_->decide_batch(contexts);
  std::string lines;
  for (size_t k = 0; k < asking.size(); ++k) {
    const size_t i = asking[k];
    const expert::Decision& d = decisions[k];
    Turn& turn = round->turns[i];
    tally_.add(d);
    if (turn.label) {
      turn.teacher_action = d.action;
      turn.teacher_values = d.action_values;
    }
    if (turn.source != rl::ActionSource::kExpert) continue;  // a label only: the learner drives
    turn.action = d.action;
    turn.source = d.source;  // the expert's own answer, a memory's or a fallback
    if (logs_decisions_) {
      lines += json{{"step", contexts[k].step + 1}, {"env", i}, {"action", d.action},
                    {"source", action_source_name(d.source)}, {"parse_mode", d.parse_mode},
                    {"fallback_reason", d.fallback_reason}, {"reasked", d.reasked},
                    {"prompt_hash", d.prompt_hash}, {"latency_s", d.latency_s}}.dump() + "\n";
    }
    round->expert_calls.push_back({i, std::move(contexts[k]), std::move(decisions[k])});
  }
  if (!lines.empty()) run_.dir.append("decisions.jsonl", lines);
}

void ExpertStage::save(Sections* s) { (*s)["expert.v1.tally"] = tally_.to_json(); }

void ExpertStage::load(const Sections& s) { tally_ = expert::DecisionTally::from_json(section_of(s, "expert.v1.tally")); }

void ExpertStage::summary(json* out) const {
  json& e = (*out)["expert"];
  e = json::parse(tally_.to_json());
  e["kind"] = expert_->name();
}

void ExpertStage::log_totals() const { run_.dir.log("expert: " + tally_.to_json()); }

}  // namespace sarad::train
