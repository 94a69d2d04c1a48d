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

#include "safety/predictor.h"

namespace sarad::safety {

enum class ShieldMode { kOff, kExpert, kAll };
const char* shield_mode_name(ShieldMode m);
ShieldMode parse_shield_mode(const std::string& text);  // throws InputError

struct ShieldOptions {
  ShieldMode mode = ShieldMode::kOff;
  std::string predictor;            // predictor file (fit-predictor); "llm" kinds use it as their fallback
  std::string predictor_kind = "gbdt-lr";  // what the file holds: "gbdt-lr" or "neural" (the experiment fits it)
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
