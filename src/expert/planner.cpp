#include "expert/planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "base/error.h"
#include "sim/traffic.h"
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
  if (options_.samples < 1) throw InputError("planner: samples must be >= 1");
}

Planner::~Planner() = default;

Planner::Search Planner::search(const sim::EnvState& root) {
  sim::HighwayEnv& model = *scratch_;
  // The most the steps after depth d can add: sum over k >= d of gamma^k.
  const auto future_bound = [&](const Node& n) {
    return n.terminal || n.depth >= options_.horizon ? 0.0 : std::pow(options_.gamma, n.depth) / (1 - options_.gamma);
  };
  std::vector<Node> nodes;
  nodes.push_back({root, -1, 0, 0, false, false});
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
  constexpr double kNone = -std::numeric_limits<double>::infinity();
  Search out;
  out.values.assign(static_cast<size_t>(sim::discrete_action_count(model.config().action)), kNone);
  double best_value = kNone;
  for (const Node& n : nodes) {
    if (n.first_action < 0) continue;
    out.values[n.first_action] = std::max(out.values[n.first_action], n.value);
    out.depth = std::max(out.depth, n.depth);
    if (n.value > best_value) {  // the first path of the highest discounted reward found
      best_value = n.value;
      out.best_action = n.first_action;
    }
  }
  for (double& v : out.values) {
    if (v == kNone) v = out.values[sim::kIdle];
  }
  return out;
}

Decision Planner::decide(const DecisionContext& context) {
  // its model: the env with the reward normalised to [0, 1] (the bounds need it; the env may keep its raw reward)
  sim::EnvConfig config = *context.config;
  config.normalize_reward = true;
  if (scratch_ == nullptr || !(scratch_->config() == config)) scratch_ = std::make_unique<sim::HighwayEnv>(config);
  Decision d;
  int depth = 0;
  if (options_.samples == 1) {
    const Search s = search(context.state);
    d.action = s.best_action;
    d.action_values = s.values;
    depth = s.depth;
  } else {
    // the draws of a decision follow from its env step alone: a run stays deterministic
    std::mt19937_64 draws(static_cast<uint64_t>(context.step) * 0x9E3779B97F4A7C15ULL + 1);
    std::uniform_real_distribution<double> delta(sim::IdmParams::kDeltaMin, sim::IdmParams::kDeltaMax),
        timer(0, sim::IdmParams::kLaneChangeDelay);
    const int actions = sim::discrete_action_count(config.action);
    d.action_values.assign(static_cast<size_t>(actions), 0);
    for (int k = 0; k < options_.samples; ++k) {
      sim::EnvState state = context.state;
      for (sim::Vehicle& v : state.vehicles) {
        if (v.is_ego || v.is_obstacle) continue;
        v.delta = delta(draws);
        v.timer = timer(draws);
      }
      const Search s = search(state);
      for (int a = 0; a < actions; ++a) d.action_values[a] += s.values[a] / options_.samples;
      depth = std::max(depth, s.depth);
    }
    // the highest mean value among the available actions, the first in their order on ties
    d.action = *context.available.begin();
    for (int action : context.available) {
      if (d.action_values[action] > d.action_values[d.action]) d.action = action;
    }
  }
  d.rationale = "planned " + std::to_string(depth) + " steps ahead in " + std::to_string(options_.samples) +
                " draw(s): value " + std::to_string(d.action_values[d.action]);
  return d;
}

}  // namespace sarad::expert
