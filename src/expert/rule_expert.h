// RuleExpert: the embedded knowledge-based highway driver (no network).
//
// Keeps a safe time gap to its leader (slows down when the gap or the time
// to collision is short), overtakes on an adjacent lane that is reachable,
// free within safe gaps ahead and behind and faster, otherwise keeps its
// lane, returns right when safe, and uses only available actions. Each
// proposal is checked by simulating it a few steps ahead in a copy of the
// env; a proposal that crashes there is replaced by the first safe
// alternative. Its reflection is counterfactual: it replays the states
// before a crash with other short action sequences.
#pragma once

#include <memory>

#include "base/key_table.h"
#include "expert/expert.h"

namespace sarad::expert {

struct RuleExpertOptions {
  double time_gap = 1.5;         // [s] headway kept to the leader
  double min_gap = 10;           // [m] bumper gap never to go below
  double ttc_brake = 5;          // [s] slow down below this time to collision
  double side_gap_ahead = 15;    // [m] free space needed ahead in the target lane
  double side_gap_behind = 10;   // [m] free space needed behind in the target lane
  double side_ttc_behind = 3;    // [s] the target lane's follower must not close faster
  double overtake_gain = 1;      // [m/s] a side lane must be this much faster to overtake
  bool return_right = true;      // move back right when that lane is as good
  int lookahead_steps = 2;       // policy steps simulated to check a proposal (0: off)
  int reflect_depth = 3;         // policy steps searched back from a crash
  int reflect_horizon = 2;       // steps after the crash step that must stay clean
};

// The options' [expert] keys.
inline const KeyTable<RuleExpertOptions>& rule_expert_keys() {
  using R = RuleExpertOptions;
  static const KeyTable<R> keys = {
      real_key<R>("time_gap", [](auto& r) -> auto& { return r.time_gap; }, Range::kPositive, "2.0", "rule: headway kept to the leader [s]"),
      real_key<R>("min_gap", [](auto& r) -> auto& { return r.min_gap; }, Range::kPositive, "12.5", "rule: bumper gap never to go below [m]"),
      real_key<R>("ttc_brake", [](auto& r) -> auto& { return r.ttc_brake; }, Range::kPositive, "4.0", "rule: slow down below this time to collision [s]"),
      real_key<R>("side_gap_ahead", [](auto& r) -> auto& { return r.side_gap_ahead; }, Range::kPositive, "20.0", "rule: free space needed ahead in the target lane [m]"),
      real_key<R>("side_gap_behind", [](auto& r) -> auto& { return r.side_gap_behind; }, Range::kPositive, "12.0", "rule: free space needed behind in the target lane [m]"),
      real_key<R>("side_ttc_behind", [](auto& r) -> auto& { return r.side_ttc_behind; }, Range::kPositive, "4.0", "rule: the target lane's follower must not close faster [s]"),
      real_key<R>("overtake_gain", [](auto& r) -> auto& { return r.overtake_gain; }, Range::kAny, "2.0", "rule: a side lane must be this much faster to overtake [m/s]"),
      flag_key<R>("return_right", [](auto& r) -> auto& { return r.return_right; }, "rule: move back right when that lane is as good"),
      whole_key<R>("lookahead_steps", [](auto& r) -> auto& { return r.lookahead_steps; }, 0, 10, "0", "rule: policy steps simulated to check a proposal (0: the rules alone)"),
      whole_key<R>("reflect_depth", [](auto& r) -> auto& { return r.reflect_depth; }, 1, 4, "2", "rule: policy steps a reflection searches back from a crash"),
      whole_key<R>("reflect_horizon", [](auto& r) -> auto& { return r.reflect_horizon; }, 0, 10, "3", "rule: steps after the crash step that must stay clean"),
  };
  return keys;
}

class RuleExpert : public Expert {
 public:
  explicit RuleExpert(RuleExpertOptions options = {});
  ~RuleExpert() override;

  std::string name() const override { return "rule"; }
  Decision decide(const DecisionContext& context) override;
  std::optional<Reflection> reflect(const CollisionContext& context) override;

  // The rules alone, without the lookahead check.
  Decision propose(const DecisionContext& context) const;

 private:
  // Does `first` then the rule policy stay crash-free for `steps` policy steps?
  bool survives(const sim::EnvConfig& config, const sim::EnvState& state, const std::vector<int>& prefix, int steps);
  sim::HighwayEnv& scratch(const sim::EnvConfig& config);

  RuleExpertOptions options_;
  std::unique_ptr<sim::HighwayEnv> scratch_;  // a copy of the env for lookahead and reflection
};

}  // namespace sarad::expert
