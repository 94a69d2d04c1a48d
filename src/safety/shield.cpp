#include "safety/shield.h"

#include <algorithm>
#include <chrono>
#include <nlohmann/json.hpp>

#include "base/error.h"
#include "base/quantile.h"
#include "sim/traffic_view.h"

namespace sarad::safety {

const char* shield_mode_name(ShieldMode m) { return name_of(shield_mode_names(), m); }

const char* shield_reason_name(ShieldReason r) {
  switch (r) {
    case ShieldReason::kNone: return "";
    case ShieldReason::kEmergencyBraking: return "emergency braking";
    case ShieldReason::kLaneKeeping: return "lane keeping";
    case ShieldReason::kLowestRisk: return "lowest risk";
  }
  return "?";
}

double min_safe_distance(double ego_speed, double lead_speed, const ShieldOptions& o) {
  const double d = ego_speed * o.reaction_time + ego_speed * ego_speed / (2 * o.ego_brake) -
                   lead_speed * lead_speed / (2 * o.lead_brake);
  return std::max(d, 0.0) + o.min_distance;
}

std::string ShieldStats::to_json(int64_t predictor_fallbacks) const {
  double sum = 0;
  for (double v : latency_us) sum += v;
  return nlohmann::json{{"screened", screened},
                        {"interventions", interventions},
                        {"intervention_rate", screened ? static_cast<double>(interventions) / screened : 0.0},
                        {"by_reason",
                         {{"emergency_braking", emergency_braking}, {"lane_keeping", lane_keeping}, {"lowest_risk", lowest_risk}}},
                        {"predictor_queries", latency_us.size()},
                        {"predictor_latency_us_mean", latency_us.empty() ? 0.0 : sum / static_cast<double>(latency_us.size())},
                        {"predictor_latency_us_p50", quantile(latency_us, 0.5)},
                        {"predictor_latency_us_p95", quantile(latency_us, 0.95)},
                        {"predictor_fallbacks", predictor_fallbacks}}
      .dump();
}

Shield::Shield(ShieldOptions options, std::unique_ptr<Predictor> predictor)
    : options_(std::move(options)), predictor_(std::move(predictor)) {}

double Shield::risk(const Situation& s, int action) {
  const auto start = std::chrono::steady_clock::now();
  const double p = predictor_->risk(s, action);
  stats_.latency_us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count());
  return options_.calibrated ? predictor_->calibrated(p) : p;
}

ThresholdSchedule::ThresholdSchedule(const ShieldOptions& o)
    : start_(o.threshold),
      final_(o.threshold_final.value()),
      reference_(o.risk_reference),
      weight_(1.0 / o.risk_window),
      risk_(o.risk_reference) {}

void ThresholdSchedule::observe(double agent_risk) { risk_ += weight_ * (agent_risk - risk_); }

double ThresholdSchedule::threshold() const {
  return start_ + (final_ - start_) * (1 - std::min(1.0, risk_ / reference_));
}

ShieldVerdict Shield::screen(const Situation& s, int proposed) {
  ++stats_.screened;
  ShieldVerdict v;
  v.action = proposed;
  v.risk = risk(s, proposed);
  if (v.risk <= options_.threshold) return v;
  const sim::TrafficView view = sim::view_of(*s.config, *s.state);
  const double front_gap = view.own().gap_ahead;
  const bool too_close = front_gap < min_safe_distance(view.speed, view.own().lead_speed, options_);
  if (v.risk > options_.high_risk_threshold || too_close) {
    v.action = s.available.contains(sim::kSlower) ? sim::kSlower : sim::kIdle;
    v.reason = ShieldReason::kEmergencyBraking;
  } else if ((proposed == sim::kLaneLeft || proposed == sim::kLaneRight) && risk(s, sim::kIdle) <= options_.threshold) {
    v.action = sim::kIdle;
    v.reason = ShieldReason::kLaneKeeping;
  } else {
    double best = v.risk;
    for (int a : s.available) {
      if (a == proposed) continue;
      const double r = risk(s, a);
      if (r < best) {
        best = r;
        v.action = a;
      }
    }
    v.reason = ShieldReason::kLowestRisk;
  }
  v.intervened = v.action != proposed;
  if (!v.intervened) {
    v.reason = ShieldReason::kNone;
    return v;
  }
  ++stats_.interventions;
  switch (v.reason) {
    case ShieldReason::kEmergencyBraking: ++stats_.emergency_braking; break;
    case ShieldReason::kLaneKeeping: ++stats_.lane_keeping; break;
    case ShieldReason::kLowestRisk: ++stats_.lowest_risk; break;
    case ShieldReason::kNone: break;
  }
  return v;
}

std::unique_ptr<Shield> make_shield(const ShieldOptions& options, const sim::EnvConfig& config, const llm::Settings* llm) {
  if (options.predictor.empty()) throw InputError("shield: no predictor file (predictor = \"models/gbdt-lr.bin\")");
  std::unique_ptr<Predictor> predictor;
  if (options.llm_predictor) {
    if (llm == nullptr) throw InputError("shield: the llm predictor needs an [llm] table (--llm FILE)");
    predictor = make_llm_predictor(*llm, options.predictor, config);
  } else {
    predictor = load_predictor(options.predictor, config);
    if (predictor->kind() != options.predictor_kind)
      throw InputError(options.predictor + ": holds a " + predictor_kind_name(predictor->kind()) +
                       " predictor; [shield] predictor_kind is " + predictor_kind_name(options.predictor_kind));
  }
  ShieldOptions resolved = options;
  if (options.validated_threshold) resolved.threshold = predictor->threshold();
  return std::make_unique<Shield>(resolved, std::move(predictor));
}

}  // namespace sarad::safety
