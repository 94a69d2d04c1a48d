#include "expert/planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "base/error.h"
#include "sim/traffic_view.h"

namespace sarad::expert {

namespace {

struct Node {
  sim::EnvState state;
  int first_action = -1;  // the root's action this node descends from (-1: the root)
  int depth = 0;          // [policy steps] from the root
  double value = 0;       // discounted reward from the root to here
  bool terminal = false;  // crashed or truncated: nothing follows
  bool expanded = false;
};

}  // namespace

Planner::Planner(PlannerOptions options) : options_(options) {
  if (options_.horizon < 1) throw InputError("planner: horizon must be >= 1");
  if (options_.budget < 1) throw InputError("planner: budget must be >= 1");
  if (!(options_.gamma > 0 && options_.gamma < 1)) throw InputError("planner: gamma must be in (0, 1)");
  if (!(options_.margin >= 0)) throw InputError("planner: margin must be >= 0");
}

Planner::~Planner() = default;

Decision Planner::decide(const DecisionContext& context) {
  const sim::EnvConfig& config = *context.config;
  if (!config.normalize_reward) throw InputError("planner: needs normalize_reward = true (its bounds take rewards in [0, 1])");
  if (scratch_ == nullptr || !(scratch_->config() == config)) scratch_ = std::make_unique<sim::HighwayEnv>(config);
  sim::HighwayEnv& model = *scratch_;

  // The most the steps after depth d can add: sum over k >= d of gamma^k.
  const auto future_bound = [&](const Node& n) {
    return n.terminal || n.depth >= options_.horizon ? 0.0 : std::pow(options_.gamma, n.depth) / (1 - options_.gamma);
  };
  std::vector<Node> nodes;
  nodes.push_back({context.state, -1, 0, 0, false, false});
  for (int expansion = 0; expansion < options_.budget; ++expansion) {
    int best = -1;
    double best_bound = -1;
    for (int i = 0; i < static_cast<int>(nodes.size()); ++i) {
      const Node& n = nodes[static_cast<size_t>(i)];
      if (n.expanded || n.terminal || n.depth >= options_.horizon) continue;
      if (const double bound = n.value + future_bound(n); bound > best_bound) {
        best = i;
        best_bound = bound;
      }
    }
    if (best < 0) break;  // the whole tree to the horizon is searched
    nodes[static_cast<size_t>(best)].expanded = true;
    const Node parent = nodes[static_cast<size_t>(best)];
    model.restore(parent.state);
    const sim::AvailableActions available = model.available_actions();
    for (int action : available) {
      model.restore(parent.state);
      const sim::StepResult& r = model.step(action);
      ++steps_simulated_;
      // too close counts as the crash it would be: its step scores nothing and nothing follows
      const bool close_call = options_.margin > 0 && !r.terminated && sim::too_close(model.state(), options_.margin);
      const double reward = close_call ? 0.0 : r.reward;
      nodes.push_back({model.state(), parent.first_action < 0 ? action : parent.first_action, parent.depth + 1,
                       parent.value + std::pow(options_.gamma, parent.depth) * reward,
                       r.terminated || r.truncated || close_call, false});
    }
  }
  // The first action of the path with the highest discounted reward found.
  const Node* best = nullptr;
  for (const Node& n : nodes) {
    if (n.first_action >= 0 && (best == nullptr || n.value > best->value)) best = &n;
  }
  Decision d;
  d.action = best->first_action;
  d.action_values.assign(sim::kNumActions, -std::numeric_limits<double>::infinity());
  for (const Node& n : nodes) {
    if (n.first_action >= 0) d.action_values[n.first_action] = std::max(d.action_values[n.first_action], n.value);
  }
  for (double& v : d.action_values) {
    if (v == -std::numeric_limits<double>::infinity()) v = d.action_values[sim::kIdle];
  }
  d.rationale = "planned " + std::to_string(best->depth) + " steps ahead over " + std::to_string(nodes.size() - 1) +
                " simulated steps: discounted reward " + std::to_string(best->value);
  return d;
}

}  // namespace sarad::expert
