// The one registry of named policies (train/policy_registry.h) and the
// basic policies of policy/basic.h.
#include <gtest/gtest.h>

#include <map>
#include <random>
#include <string>

#include "base/error.h"
#include "policy/basic.h"
#include "train/policy_registry.h"

namespace sarad::train {
namespace {

std::string error_of(const PolicyOptions& o) {
  try {
    make_driving_policy(o);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(PolicyRegistry, AnUnknownNameIsAnErrorListingEveryRegisteredPolicy) {
  PolicyOptions o;
  o.policy = "greedyy";
  const std::string error = error_of(o);
  EXPECT_NE(error.find("unknown policy 'greedyy'"), std::string::npos) << error;
  ASSERT_EQ(policy_names().size(), 8u);
  for (const PolicyName& n : policy_names()) EXPECT_NE(error.find(n.name), std::string::npos) << n.name;
  EXPECT_EQ(policy_names_text(), "greedy, rule, teacher, mixed, llm, planner, random, idle");
}

TEST(PolicyRegistry, OptionsAPolicyDoesNotReadAreRefused) {
  PolicyOptions o;
  o.policy = "greedy";
  EXPECT_NE(error_of(o).find("--policy greedy needs --run DIR"), std::string::npos);
  o.policy = "planner";
  o.memory = "memory.sqlite";
  EXPECT_NE(error_of(o).find("--memory: only the rule policy"), std::string::npos);
  o.memory.clear();
  o.llm = "configs/llm/local.toml";
  EXPECT_NE(error_of(o).find("--llm: only the llm policy"), std::string::npos);
  o.policy = "llm";
  o.llm.clear();
  EXPECT_NE(error_of(o).find("--policy llm needs --llm FILE"), std::string::npos);
}

// The collision dataset's behaviour draws from the caller's generator: the
// same stream gives the same decisions, and its mix is 40 % random, 20 %
// IDLE, 40 % the rule expert.
TEST(PolicyRegistry, MixedDrawsFromTheCallersGenerator) {
  PolicyOptions o;
  o.policy = "mixed";
  sim::EnvConfig env_config = sim::make_preset("sarad");
  const policy::Factory factory = policy_factory(o, &env_config);
  sim::HighwayEnv env(env_config);
  env.reset(uint64_t{5});
  std::mt19937_64 a(11), b(11);
  const auto first = factory(&a), second = factory(&b);
  std::map<std::string, int> by_source;
  constexpr int kDecisions = 3000;
  for (int i = 0; i < kDecisions; ++i) {
    const policy::Decision da = first->decide(env), db = second->decide(env);
    ASSERT_EQ(da.action, db.action) << i;
    ASSERT_EQ(da.source, db.source) << i;
    ++by_source[da.source];
  }
  ASSERT_EQ(by_source.size(), 3u);  // random, idle, expert
  // binomial shares within 5 standard deviations (sd <= 0.009 at n = 3000)
  EXPECT_NEAR(by_source["random"] / double(kDecisions), 0.4, 0.045);
  EXPECT_NEAR(by_source["idle"] / double(kDecisions), 0.2, 0.045);
  EXPECT_NEAR(by_source["expert"] / double(kDecisions), 0.4, 0.045);
}

TEST(PolicyRegistry, RandomWithoutACallersGeneratorFollowsItsSeed) {
  PolicyOptions o;
  o.policy = "random";
  o.seed = 42;
  DrivingPolicy p = make_driving_policy(o), q = make_driving_policy(o);
  sim::HighwayEnv env(p.env);
  env.reset(uint64_t{0});
  std::mt19937_64 reference(42);
  for (int i = 0; i < 50; ++i) {
    const int expected = static_cast<int>(reference() % sim::kNumActions);
    EXPECT_EQ(p.policy->decide(env).action, expected);
    EXPECT_EQ(q.policy->decide(env).source, "random");
  }
  EXPECT_EQ(p.shield, nullptr);
}

}  // namespace
}  // namespace sarad::train
