// The safety shield: screens an action before it executes and replaces a
// risky one by a rule-based fallback (spec llm-rag-safety.md s.6).
//
// When P(collision | s, a) > threshold:
//   1. emergency braking (SLOWER; IDLE at the lowest target speed) when P >
//      high_risk_threshold or the front gap is under the minimum safe
//      distance;
//   2. lane keeping (IDLE instead of a lane change) when IDLE is not risky
//      itself;
//   3. otherwise the available action of lowest predicted risk.
// The minimum safe distance is RSS's longitudinal one (arXiv 1708.06374)
// with parameters tuned to highway-env: the ego reacts within `reaction_time`
// without speeding up, brakes at `ego_brake` (SLOWER's controller starts at
// 5/0.6 = 8.3 m/s^2 and fades), the leader brakes at `lead_brake` (IDM's
// limit is 6 m/s^2), plus `min_distance`: 32 m at 30/30 m/s, 25 m at
// 25/25 m/s, 55 m at 30 m/s behind a 25 m/s leader. It is a learned, post-posed shield (Alshiekh
// et al.), not a verified one.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "base/key_table.h"
#include "safety/predictor.h"

namespace sarad::safety {

enum class ShieldMode { kOff, kExpert, kAll };
inline const Names<ShieldMode>& shield_mode_names() {
  static const Names<ShieldMode> names = {{"off", ShieldMode::kOff}, {"expert", ShieldMode::kExpert}, {"all", ShieldMode::kAll}};
  return names;
}
const char* shield_mode_name(ShieldMode m);

struct ShieldOptions {
  ShieldMode mode = ShieldMode::kOff;
  std::string predictor;            // predictor file (fit-predictor); "llm" kinds use it as their fallback
  PredictorKind predictor_kind = PredictorKind::kGbdtLr;  // what the file holds: kGbdtLr or kNeural (the experiment fits it)
  bool llm_predictor = false;       // ask the [llm] predictor_model, this file as fallback
  double threshold = 0.5;           // on the balanced scale (or calibrated, below)
  // threshold = "validated" in a config: the predictor file's own threshold
  // (5 % false-positive rate on its validation split) replaces `threshold`
  bool validated_threshold = false;
  double high_risk_threshold = 0.9;
  bool calibrated = false;          // compare calibrated probabilities
  double reaction_time = 0.5;       // [s] rho
  double ego_brake = 5;             // [m/s^2] b_min
  double lead_brake = 6;            // [m/s^2] b_max
  double min_distance = 2;          // [m] added margin
  // Training only: when the shield replaces an action, the replay buffer
  // also gets (s, proposed, reward 0, terminal), so the agent learns what
  // the shield judged its proposal to be (Alshiekh et al.'s punishment of
  // unsafe actions): 0 is the lowest a step of highway-env's normalised
  // reward can score and ends the return there; a real crash step scores
  // (0.4 v_scaled + 0.1 right_lane) / 1.5 >= 0 before its own end. The
  // executed transition is stored as always.
  bool penalize_proposals = false;
  // The penalty transition's reward (penalty_reward; 0 by the reasoning above,
  // lower to punish harder than any real step).
  double penalty_reward = 0;
  // Training only: the share of each gradient step's batch drawn from the
  // penalty transitions, which then live in their own buffer of
  // penalty_share x buffer_size (the most recent ones); 0: they enter the
  // replay buffer with the rest and are drawn as often as any transition.
  double penalty_share = 0;
  // Training only: the threshold anneals from `threshold` to
  // `threshold_final` as the agent's own risk falls (ThresholdSchedule);
  // unset: it stays.
  std::optional<double> threshold_final;
  double risk_reference = 0.1;  // agent risk at and above which the threshold is `threshold`
  int risk_window = 1000;       // proposals the agent's risk averages over (exponentially)
};

// The options' [shield] keys.
inline const KeyTable<ShieldOptions>& shield_keys() {
  using S = ShieldOptions;
  static const Names<PredictorKind> file_kinds = [] {
    Names<PredictorKind> names = predictor_kind_names();
    std::erase_if(names, [](const auto& entry) { return entry.second == PredictorKind::kLlm; });  // not a file's
    return names;
  }();
  static const KeyTable<S> keys = {
      named_key<S>("mode", [](auto& o) -> auto& { return o.mode; }, shield_mode_names(), "'all'", "which actions it screens: \"off\", \"expert\" or \"all\""),
      text_key<S>("predictor", [](auto& o) -> auto& { return o.predictor; }, {}, "'models/neural.bin'", "the predictor file (sarad fit-predictor writes one)"),
      named_key<S>("predictor_kind", [](auto& o) -> auto& { return o.predictor_kind; }, file_kinds, "'neural'", "what the predictor file holds (sarad experiment fits this kind)"),
      flag_key<S>("llm_predictor", [](auto& o) -> auto& { return o.llm_predictor; }, "ask the [llm] predictor_model, the file as its fallback"),
      {"threshold", RealKind{Range::kUnit, "validated", "the predictor file's own"},
       [](const S& o) -> KeyValue {
         if (o.validated_threshold) return std::string("validated");
         return o.threshold;
       },
       [](S& o, const KeyValue& v) {
         o.validated_threshold = std::holds_alternative<std::string>(v);
         if (!o.validated_threshold) o.threshold = std::get<double>(v);
       },
       "'validated'", "P(collision) above which an action is replaced, or \"validated\": the predictor file's own (5 % FPR on its validation split)"},
      real_key<S>("high_risk_threshold", [](auto& o) -> auto& { return o.high_risk_threshold; }, Range::kUnit, "0.95", "above it the fallback is emergency braking"),
      flag_key<S>("calibrated", [](auto& o) -> auto& { return o.calibrated; }, "compare calibrated probabilities (the dataset's base rate)"),
      real_key<S>("reaction_time", [](auto& o) -> auto& { return o.reaction_time; }, Range::kAny, "0.8", "RSS: the ego's reaction time [s]"),
      real_key<S>("ego_brake", [](auto& o) -> auto& { return o.ego_brake; }, Range::kPositive, "4.0", "RSS: the ego's braking [m/s^2]"),
      real_key<S>("lead_brake", [](auto& o) -> auto& { return o.lead_brake; }, Range::kPositive, "8.0", "RSS: the leader's braking [m/s^2]"),
      real_key<S>("min_distance", [](auto& o) -> auto& { return o.min_distance; }, Range::kAny, "3.0", "RSS: the added margin [m]"),
      flag_key<S>("penalize_proposals", [](auto& o) -> auto& { return o.penalize_proposals; }, "training: a replaced proposal also enters the replay buffer as a terminal transition with penalty_reward"),
      real_key<S>("penalty_reward", [](auto& o) -> auto& { return o.penalty_reward; }, Range::kAny, "-0.5", "the penalty transition's reward (0: the lowest a real step scores)"),
      real_key<S>("penalty_share", [](auto& o) -> auto& { return o.penalty_share; }, Range::kUnit, "0.25", "training: share of each batch drawn from the penalty transitions, kept in their own buffer (0: in the replay buffer)"),
      real_key<S>("threshold_final", [](auto& o) -> auto& { return o.threshold_final; }, Range::kUnit, "0.9",
                  "training: the threshold anneals to this as the agent's own predicted risk falls below risk_reference; unset: fixed"),
      real_key<S>("risk_reference", [](auto& o) -> auto& { return o.risk_reference; }, Range::kPositive, "0.2", "annealing: the agent's mean proposal risk at and above which the threshold is `threshold`"),
      whole_key<S>("risk_window", [](auto& o) -> auto& { return o.risk_window; }, 1, kKeyMaxInt, "500", "annealing: agent proposals its mean risk averages over (exponentially)"),
  };
  return keys;
}

// RSS's minimum safe gap [m] behind a leader.
double min_safe_distance(double ego_speed, double lead_speed, const ShieldOptions& o);

// Why the shield replaced an action (kNone: it did not).
enum class ShieldReason { kNone, kEmergencyBraking, kLaneKeeping, kLowestRisk };
const char* shield_reason_name(ShieldReason r);  // "", "emergency braking", "lane keeping", "lowest risk"

struct ShieldVerdict {
  int action = 1;
  bool intervened = false;
  double risk = 0;  // of the proposed action
  ShieldReason reason = ShieldReason::kNone;
};

// Every count of a shield; saved whole in checkpoints.
struct ShieldCounts {
  int64_t screened = 0, interventions = 0;
  int64_t emergency_braking = 0, lane_keeping = 0, lowest_risk = 0;  // interventions by reason
};

struct ShieldStats : ShieldCounts {
  std::vector<double> latency_us;  // per predictor query (this session)
  std::string to_json(int64_t predictor_fallbacks) const;
};

class Shield {
 public:
  Shield(ShieldOptions options, std::unique_ptr<Predictor> predictor);
  ShieldVerdict screen(const Situation& s, int proposed);
  const ShieldOptions& options() const { return options_; }
  // Replaces the threshold (ThresholdSchedule's).
  void set_threshold(double threshold) { options_.threshold = threshold; }
  const ShieldStats& stats() const { return stats_; }
  ShieldStats& mutable_stats() { return stats_; }  // checkpoints restore the counts
  const Predictor& predictor() const { return *predictor_; }
  // P(collision | s, action) on the scale the thresholds apply to (calibrated
  // when the options say so); counted in the latency stats.
  double risk(const Situation& s, int action);

 private:
  ShieldOptions options_;
  std::unique_ptr<Predictor> predictor_;
  ShieldStats stats_;
};

// The annealed threshold of a training run: r, an exponential average of
// the predicted risk of the agent's own proposals (each weighing
// 1 / risk_window; r starts at risk_reference), sets
//   threshold(r) = threshold + (threshold_final - threshold) * (1 - min(1, r / risk_reference)):
// strict while the agent proposes risky actions, lenient once it does not.
class ThresholdSchedule {
 public:
  // REQUIRES options.threshold_final.
  explicit ThresholdSchedule(const ShieldOptions& options);
  void observe(double agent_risk);
  double threshold() const;
  double agent_risk() const { return risk_; }
  void restore(double agent_risk) { risk_ = agent_risk; }  // a checkpoint's

 private:
  double start_, final_, reference_, weight_;
  double risk_;
};

// The shield of `options` on `config`'s env (loads the predictor, which must
// be of predictor_kind; an LLM predictor needs `llm`; a validated threshold
// is read from the predictor). Throws InputError.
std::unique_ptr<Shield> make_shield(const ShieldOptions& options, const sim::EnvConfig& config,
                                    const llm::Settings* llm);

}  // namespace sarad::safety
