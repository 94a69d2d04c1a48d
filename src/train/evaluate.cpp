#include "train/evaluate.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

namespace sarad::train {

namespace {

// Whether the episode that `last` ended succeeded, on the roads that define
// success: exit's info["is_success"], intersection's arrival (has_arrived,
// 25 m along an exit lane; highway-env's info has no is_success there).
std::optional<bool> episode_success(const sim::EnvConfig& config, const sim::StepResult& last) {
  if (last.is_success) return last.is_success;
  if (config.scenario == sim::Scenario::kIntersection) return last.rewards.arrived > 0;
  return std::nullopt;
}

}  // namespace

EvalResult evaluate(const sim::EnvConfig& config, policy::Policy& policy, const std::string& policy_name, int episodes,
                    uint64_t seed) {
  sim::HighwayEnv env(config);
  EvalResult out;
  std::vector<double> successes;
  out.policy = policy_name;
  out.seed = seed;
  for (int e = 0; e < episodes; ++e) {
    env.reset(seed + static_cast<uint64_t>(e));
    EpisodeTracker tracker;
    tracker.start(e, 1, env.state().ego().lane, 0);
    int64_t t = 0;
    while (true) {
      const sim::StepResult& r = env.step(policy.decide(env).action);
      ++t;
      const sim::Vehicle& ego = env.state().ego();
      // highway: its forward speed, as in training; the other roads turn (a roundabout, a crossing): the speed
      const double speed = config.scenario == sim::Scenario::kHighway ? ego.speed * std::cos(ego.heading) : ego.speed;
      tracker.add_step(r.reward, speed, ego.lane, rl::ActionSource::kAgent);
      if (r.terminated || r.truncated) {
        out.episodes.push_back(tracker.finish(r.crashed, 0, t, 0));
        if (const std::optional<bool> success = episode_success(config, r)) successes.push_back(*success ? 1.0 : 0.0);
        break;
      }
    }
  }
  auto column = [&](auto field) {
    std::vector<double> v;
    for (const EpisodeRecord& r : out.episodes) v.push_back(field(r));
    return mean_ci(v);
  };
  out.collision = column([](const EpisodeRecord& r) { return r.collision ? 1.0 : 0.0; });
  out.steps = column([](const EpisodeRecord& r) { return static_cast<double>(r.steps); });
  out.total_reward = column([](const EpisodeRecord& r) { return r.total_reward; });
  out.mean_speed = column([](const EpisodeRecord& r) { return r.mean_speed; });
  out.lane_changes = column([](const EpisodeRecord& r) { return static_cast<double>(r.lane_changes); });
  if (!successes.empty()) out.success = mean_ci(successes);
  return out;
}

std::string eval_json(const EvalResult& r) {
  auto metric = [](const MeanCi& m) { return nlohmann::json{{"mean", m.mean}, {"ci95", m.half_width}}; };
  nlohmann::json j = {{"policy", r.policy},
                            {"episodes", r.episodes.size()},
                            {"seed", r.seed},
                            {"collision_rate", metric(r.collision)},
                            {"mean_steps", metric(r.steps)},
                            {"mean_total_reward", metric(r.total_reward)},
                            {"mean_forward_speed", metric(r.mean_speed)},
                            {"lane_changes_per_episode", metric(r.lane_changes)}};
  if (r.success) j["success_rate"] = metric(*r.success);
  return j.dump(2) + "\n";
}

}  // namespace sarad::train
