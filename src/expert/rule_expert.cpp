#include "expert/rule_expert.h"

#include <algorithm>
#include <cstdio>

#include "sim/traffic_view.h"

namespace sarad::expert {
namespace {

std::string format(const char* pattern, double a, double b) {
  char buf[160];
  std::snprintf(buf, sizeof buf, pattern, a, b);
  return buf;
}

// Actions to try, safest first, when a proposal fails the lookahead.
constexpr int kFallbackOrder[] = {sim::kSlower, sim::kIdle, sim::kLaneRight, sim::kLaneLeft, sim::kFaster};

}  // namespace

RuleExpert::RuleExpert(RuleExpertOptions options) : options_(options) {}
RuleExpert::~RuleExpert() = default;

Decision RuleExpert::propose(const DecisionContext& context) const {
  const RuleExpertOptions& o = options_;
  const sim::TrafficView view = sim::view_of(*context.config, context.state);
  const sim::LaneGaps& own = view.own();
  const double v = view.speed;
  const double safe_gap = std::max(o.min_gap, o.time_gap * v);
  auto can = [&](int action) { return context.available.contains(action); };
  auto side_free = [&](const sim::LaneGaps& g) {
    return g.exists && g.gap_ahead >= std::max(o.side_gap_ahead, 0.75 * safe_gap) && g.gap_behind >= o.side_gap_behind &&
           g.ttc_behind >= o.side_ttc_behind && g.ttc_ahead >= o.ttc_brake;
  };
  Decision d;
  d.source = ActionSource::kExpert;
  const bool blocked = own.gap_ahead < safe_gap || own.ttc_ahead < o.ttc_brake;
  if (blocked) {
    // overtake where the adjacent lane is free and faster, the roomier side first
    int best = -1;
    double best_gap = 0;
    for (const auto& [action, lane] : {std::pair{sim::kLaneLeft, view.left()}, std::pair{sim::kLaneRight, view.right()}}) {
      const bool faster = lane.lead_speed > own.lead_speed + o.overtake_gain || lane.gap_ahead > 2 * safe_gap;
      if (can(action) && side_free(lane) && faster && lane.gap_ahead > best_gap) {
        best = action;
        best_gap = lane.gap_ahead;
      }
    }
    if (best >= 0) {
      d.action = best;
      d.rationale = std::string("leader ") + format("%.1f m ahead at %.1f m/s", own.gap_ahead, own.lead_speed) +
                    "; the " + (best == sim::kLaneLeft ? "left" : "right") + " lane is free and faster: overtake";
      return d;
    }
    d.action = can(sim::kSlower) ? sim::kSlower : sim::kIdle;
    d.rationale = format("leader %.1f m ahead, %.1f s to collision: slow down and keep the gap", own.gap_ahead,
                         std::min(own.ttc_ahead, 99.0));
    return d;
  }
  const sim::LaneGaps& right = view.right();
  if (o.return_right && can(sim::kLaneRight) && side_free(right) && right.gap_ahead >= 1.5 * safe_gap &&
      (right.lead_speed >= own.lead_speed - 0.5 || right.gap_ahead > 4 * safe_gap)) {
    d.action = sim::kLaneRight;
    d.rationale = format("the right lane is free for %.1f m (leader at %.1f m/s): return right", right.gap_ahead,
                         right.lead_speed);
    return d;
  }
  const double next_speed = v + 5;
  if (can(sim::kFaster) && own.gap_ahead > std::max(2 * o.time_gap * next_speed, 3 * o.min_gap) &&
      own.ttc_ahead > 2 * o.ttc_brake) {
    d.action = sim::kFaster;
    d.rationale = format("the lane is free for %.1f m: speed up from %.1f m/s", own.gap_ahead, v);
    return d;
  }
  d.action = sim::kIdle;
  d.rationale = format("safe gap of %.1f m to a leader at %.1f m/s: keep lane and speed", own.gap_ahead, own.lead_speed);
  return d;
}

sim::HighwayEnv& RuleExpert::scratch(const sim::EnvConfig& config) {
  if (scratch_ == nullptr || !(scratch_->config() == config)) scratch_ = std::make_unique<sim::HighwayEnv>(config);
  return *scratch_;
}

bool RuleExpert::survives(const sim::EnvConfig& config, const sim::EnvState& state, const std::vector<int>& prefix,
                          int steps) {
  sim::HighwayEnv& env = scratch(config);
  env.restore(state);
  for (int t = 0; t < steps; ++t) {
    int action;
    if (t < static_cast<int>(prefix.size())) {
      action = prefix[t];
    } else {
      action = propose(context_of(env, 0)).action;
    }
    const sim::StepResult& r = env.step(action);
    if (r.crashed) return false;
    if (r.truncated) return true;
  }
  return true;
}

Decision RuleExpert::decide(const DecisionContext& context) {
  Decision d = propose(context);
  const int steps = options_.lookahead_steps;
  if (steps <= 0 || survives(*context.config, context.state, {d.action}, steps)) return d;
  for (int action : kFallbackOrder) {
    if (action == d.action || !context.available.contains(action)) continue;
    if (survives(*context.config, context.state, {action}, steps)) {
      d.rationale += std::string("; but that crashes within ") + std::to_string(steps) + " s: " +
                     sim::action_name(action) + " instead";
      d.action = action;
      return d;
    }
  }
  d.rationale += "; no action avoids a crash";
  return d;
}

std::optional<Reflection> RuleExpert::reflect(const CollisionContext& context) {
  const int n = static_cast<int>(context.frames.size());
  if (n == 0 || static_cast<int>(context.actions.size()) != n) return std::nullopt;
  // from the latest frame back: the shortest change of the executed actions that avoids the crash
  for (int back = 1; back <= std::min(n, options_.reflect_depth); ++back) {
    const int frame = n - back;
    const int horizon = back + options_.reflect_horizon;
    std::vector<int> sequence(context.actions.begin() + frame, context.actions.end());
    int count = 1;
    for (int k = 0; k < back; ++k) count *= sim::kNumActions;
    for (int code = 0; code < count; ++code) {
      std::vector<int> candidate(back);
      for (int k = 0, c = code; k < back; ++k, c /= sim::kNumActions) candidate[k] = c % sim::kNumActions;
      if (candidate == sequence) continue;
      if (!survives(*context.config, context.frames[frame], candidate, horizon)) continue;
      const sim::Vehicle& ego = context.frames[frame].vehicles.front();
      Reflection r;
      r.frame = frame;
      r.corrected_action = candidate.front();
      char lesson[256];
      std::snprintf(lesson, sizeof lesson,
                    "In lane %d at %.1f m/s, %s led to a collision %d s later; %s would have avoided it.", ego.lane,
                    ego.speed, sim::action_name(sequence.front()), back, sim::action_name(candidate.front()));
      r.lesson = lesson;
      return r;
    }
  }
  return std::nullopt;
}

}  // namespace sarad::expert
