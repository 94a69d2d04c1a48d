#include "train/shield_stage.h"

#include <nlohmann/json.hpp>

namespace sarad::train {

using nlohmann::json;

ShieldStage::ShieldStage(const Run& run, EnvDriver& envs) : run_(run), envs_(envs) {
  const TrainConfig& c = run.config;
  shield_ = safety::make_shield(c.shield, c.env, c.shield.llm_predictor ? &c.llm : nullptr);
  if (c.shield.threshold_final) threshold_schedule_.emplace(shield_->options());
}

void ShieldStage::before_step(Round* round) {
  const safety::ShieldMode mode = run_.config.shield.mode;
  for (size_t i = 0; i < round->turns.size(); ++i) {
    Turn& turn = round->turns[i];
    const bool screened = mode == safety::ShieldMode::kAll || (mode == safety::ShieldMode::kExpert && is_expert(turn.source));
    if (!screened) continue;
    if (threshold_schedule_) shield_->set_threshold(threshold_schedule_->threshold());
    const safety::ShieldVerdict v = shield_->screen(safety::situation_of(envs_.env(i)), turn.action);
    if (threshold_schedule_ && turn.source == rl::ActionSource::kAgent) threshold_schedule_->observe(v.risk);
    if (!v.intervened) continue;
    // logged at the env step it executes in
    run_.dir.append("shield.jsonl", json{{"step", round->first_step + static_cast<int64_t>(i) + 1}, {"env", i},
                                         {"source", action_source_name(turn.source)}, {"proposed", turn.action},
                                         {"executed", v.action}, {"risk", v.risk},
                                         {"reason", safety::shield_reason_name(v.reason)}}.dump() + "\n");
    if (run_.config.shield.penalize_proposals) turn.penalized_proposal = turn.action;
    turn.action = v.action;
    turn.source = rl::ActionSource::kShield;
  }
}

void ShieldStage::save(Sections* s) {
  (*s)["shield.v1.counts"] = pod_section(static_cast<const safety::ShieldCounts&>(shield_->stats()));
  if (threshold_schedule_) (*s)["shield.v1.agent_risk"] = pod_section(threshold_schedule_->agent_risk());
}

void ShieldStage::load(const Sections& s) {
  static_cast<safety::ShieldCounts&>(shield_->mutable_stats()) = read_pod_section<safety::ShieldCounts>(s, "shield.v1.counts");
  if (threshold_schedule_) threshold_schedule_->restore(read_pod_section<double>(s, "shield.v1.agent_risk"));
}

void ShieldStage::summary(json* out) const {
  json& shield = (*out)["shield"];
  shield = json::parse(shield_->stats().to_json(shield_->predictor().fallbacks()));
  shield["mode"] = safety::shield_mode_name(run_.config.shield.mode);
  shield["predictor"] = shield_->predictor().kind();
  shield["latency_covers"] = "this session";
  if (threshold_schedule_) {
    shield["annealed_threshold"] = threshold_schedule_->threshold();
    shield["agent_risk"] = threshold_schedule_->agent_risk();
  }
}

}  // namespace sarad::train
