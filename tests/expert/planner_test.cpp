// The oracle planner: its budget, its determinism, and that it out-drives
// the rule expert on a crafted scene and on highway-env's recorded crash.
#include <gtest/gtest.h>

#include "base/error.h"
#include "expert/planner.h"
#include "expert/rule_expert.h"
#include "sim/highway_env.h"
#include "sim/scene.h"

namespace sarad {
namespace {

struct Episode {
  double total_reward = 0;
  bool crashed = false;
};

// From the env's current state to the end of the episode under `expert`.
Episode drive(sim::HighwayEnv* env, expert::Expert& expert) {
  Episode e;
  while (true) {
    const sim::StepResult& r = env->step(expert.decide(expert::context_of(*env, 0)).action);
    e.total_reward += r.reward;
    if (r.terminated || r.truncated) {
      e.crashed = r.crashed;
      return e;
    }
  }
}

// The ego, in the right lane at 25 m/s, closes on a car at 20 m/s 30 m
// ahead; in the lane to its left a faster car is 12 m ahead (closer than the
// rule expert's 15 m side gap), so the rules brake and follow.
sim::Scene crafted_scene() {
  sim::Scene s;
  s.ego.x = 200;
  s.ego.lane = 3;
  s.ego.speed = 25;
  s.ego.target_speed = 25;
  sim::SceneVehicle ahead, left;
  ahead.x = 230;
  ahead.lane = 3;
  ahead.speed = 20;
  ahead.target_speed = 20;
  left.x = 212;
  left.lane = 2;
  left.speed = 27;
  left.target_speed = 27;
  s.others = {ahead, left};
  return s;
}

TEST(PlannerTest, OutDrivesTheRuleExpertOnACraftedScene) {
  const sim::EnvConfig config = sim::make_preset("sarad");
  sim::HighwayEnv env(config);
  env.reset(crafted_scene());
  expert::Planner planner;
  const Episode planned = drive(&env, planner);
  for (int lookahead : {0, 2}) {
    env.reset(crafted_scene());
    expert::RuleExpertOptions options;
    options.lookahead_steps = lookahead;
    expert::RuleExpert rule(options);
    const Episode ruled = drive(&env, rule);
    EXPECT_GT(planned.total_reward, ruled.total_reward) << "lookahead " << lookahead;
  }
  EXPECT_FALSE(planned.crashed);
}

TEST(PlannerTest, DrivesThroughTheRecordedCrash) {
  // tests/data/highway-env/ref4: reset(seed = 1) of highway-v0, where a scripted driver crashes
  sim::HighwayEnv env(sim::make_preset("highway-v0"));
  env.reset(1);
  expert::Planner planner;
  const Episode planned = drive(&env, planner);
  EXPECT_FALSE(planned.crashed);
  env.reset(1);
  expert::RuleExpert rule;
  EXPECT_GE(planned.total_reward, drive(&env, rule).total_reward);
}

TEST(PlannerTest, SpendsItsBudgetAndDecidesAlikeTwice) {
  sim::HighwayEnv env(sim::make_preset("sarad"));
  env.reset(crafted_scene());
  const expert::DecisionContext context = expert::context_of(env, 0);
  const int root_actions = env.available_actions().count;
  expert::Planner one_expansion({8, 1, 0.9});
  one_expansion.decide(context);
  EXPECT_EQ(one_expansion.steps_simulated(), root_actions);  // the root's children only
  expert::Planner whole_tree({2, 1000, 0.9});  // every node to depth 2: at most 5 + 25 steps
  const int action = whole_tree.decide(context).action;
  EXPECT_GT(whole_tree.steps_simulated(), root_actions);
  EXPECT_LE(whole_tree.steps_simulated(), 30);
  EXPECT_EQ(whole_tree.decide(context).action, action);
  EXPECT_TRUE(env.available_actions().contains(action));
}

// Its values: the chosen action has the highest, an unavailable action has
// IDLE's. With samples they are means over redrawn hidden parameters, which
// repeat for the same env step and, where the other drivers' exponents and
// timers decide a crash, differ from the true state's (the ego's own reward
// does not depend on them otherwise).
TEST(PlannerTest, GivesActionValuesAndAveragesThemOverHiddenDraws) {
  sim::HighwayEnv env(sim::make_preset("sarad"));
  env.reset(crafted_scene());
  ASSERT_FALSE(env.available_actions().contains(sim::kLaneRight));  // the right lane already
  expert::Planner planner({8, 20, 0.9});
  const expert::Decision d = planner.decide(expert::context_of(env, 0));
  ASSERT_EQ(d.action_values.size(), static_cast<size_t>(sim::kNumActions));
  EXPECT_EQ(d.action_values[sim::kLaneRight], d.action_values[sim::kIdle]);
  for (int action : env.available_actions()) EXPECT_LE(d.action_values[action], d.action_values[d.action]);
  expert::Planner sampled({8, 20, 0.9, 0.0, 4});
  int differing = 0;
  for (uint64_t seed = 0; seed < 5 && differing == 0; ++seed) {
    env.reset(seed);
    for (int64_t step = 0; step < 40; ++step) {
      const expert::DecisionContext context = expert::context_of(env, step);
      const expert::Decision truth = planner.decide(context), mean = sampled.decide(context);
      ASSERT_EQ(sampled.decide(context).action_values, mean.action_values) << "seed " << seed << " step " << step;
      differing += truth.action_values != mean.action_values;
      const sim::StepResult& r = env.step(truth.action);
      if (r.terminated || r.truncated) break;
    }
  }
  EXPECT_GT(differing, 0);
  EXPECT_GT(sampled.steps_simulated(), 3 * planner.steps_simulated() / 2);
}

// With a margin, a plan that ends a step too near another car ends there:
// the crafted scene's tailgating is worth less.
TEST(PlannerTest, AMarginCountsCloseCallsAsCrashes) {
  sim::HighwayEnv env(sim::make_preset("sarad"));
  env.reset(crafted_scene());
  const expert::DecisionContext context = expert::context_of(env, 0);
  const expert::Decision plain = expert::Planner({8, 50, 0.9}).decide(context);
  const expert::Decision careful = expert::Planner({8, 50, 0.9, 20.0}).decide(context);
  EXPECT_LT(careful.action_values[sim::kFaster], plain.action_values[sim::kFaster]);
}

TEST(PlannerTest, BadOptionsAreInputErrors) {
  EXPECT_THROW(expert::Planner({0, 10, 0.9}), InputError);
  EXPECT_THROW(expert::Planner({4, 10, 1.0}), InputError);
  EXPECT_THROW(expert::Planner({4, 0, 0.9}), InputError);
  EXPECT_THROW(expert::Planner({4, 10, 0.9, -1.0}), InputError);    // margin
  EXPECT_THROW(expert::Planner({4, 10, 0.9, 0.0, 0}), InputError);  // samples
}

// The planner's model normalises the reward whatever the env does: the same
// state gets the same values from an env with raw rewards.
TEST(PlannerTest, PlansOnTheNormalisedRewardWhateverTheEnvReports) {
  sim::EnvConfig raw_config = sim::make_preset("sarad");
  raw_config.normalize_reward = false;
  sim::EnvConfig normalised_config = raw_config;
  normalised_config.normalize_reward = true;
  sim::HighwayEnv raw(raw_config), normalised(normalised_config);
  raw.reset(3);
  normalised.reset(3);
  const expert::Decision from_raw = expert::Planner({6, 30, 0.9}).decide(expert::context_of(raw, 0));
  const expert::Decision from_normalised = expert::Planner({6, 30, 0.9}).decide(expert::context_of(normalised, 0));
  EXPECT_EQ(from_raw.action, from_normalised.action);
  EXPECT_EQ(from_raw.action_values, from_normalised.action_values);
}

}  // namespace
}  // namespace sarad
