// The rule expert and its reflection on highway-env's recorded crash, the
// attention discriminator, and epsilon-expert runs.
#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "base/blob_file.h"
#include "expert/rule_expert.h"
#include "imitation/discriminator.h"
#include "sim/highway_env.h"
#include "test_util.h"
#include "train/config.h"
#include "train/metrics.h"
#include "train/trainer.h"

namespace sarad {
namespace {

using nlohmann::json;

// The env and actions of tests/data/highway-env/ref4 (reset(seed=1); crash at step 18).
struct Ref4 {
  sim::EnvConfig config;
  uint64_t seed = 0;
  std::vector<int> actions;
};

Ref4 load_ref4() {
  const auto lines = testing::read_lines(testing::data_path("highway-env/ref4_highway-v0_seed1_crash_frames.jsonl"));
  const json header = json::parse(lines.front());
  Ref4 r;
  r.config = sim::make_preset("highway-v0");
  sim::apply_config_json(&r.config, header["config"].dump(), "ref4");
  r.seed = header["seed"].get<uint64_t>();
  r.actions = header["actions"].get<std::vector<int>>();
  return r;
}

TEST(RuleExpertTest, RecordedCrashReplaysAsACrash) {
  const Ref4 ref = load_ref4();
  sim::HighwayEnv env(ref.config);
  env.reset(ref.seed);
  int t = 0;
  while (!env.step(ref.actions[t]).terminated) ++t;
  EXPECT_EQ(t + 1, 18);
}

TEST(RuleExpertTest, AvoidsTheRecordedCrashDrivingFromItsScene) {
  const Ref4 ref = load_ref4();
  sim::HighwayEnv env(ref.config);
  env.reset(ref.seed);
  expert::RuleExpert rule;
  double speed = 0;
  int steps = 0;
  while (true) {
    const expert::Decision d = rule.decide(expert::context_of(env, steps));
    EXPECT_TRUE(env.available_actions().contains(d.action));
    EXPECT_FALSE(d.rationale.empty());
    const sim::StepResult& r = env.step(d.action);
    speed += r.speed;
    ++steps;
    ASSERT_FALSE(r.crashed) << "crashed at step " << steps;
    if (r.truncated) break;
  }
  EXPECT_EQ(steps, 40);
  EXPECT_GT(speed / steps, 22.0);
}

TEST(RuleExpertTest, ReflectionFindsAnActionThatAvoidsTheCrash) {
  const Ref4 ref = load_ref4();
  sim::HighwayEnv env(ref.config);
  env.reset(ref.seed);
  expert::CollisionContext crash;
  crash.config = &env.config();
  for (int t = 0;; ++t) {
    crash.frames.push_back(env.snapshot());
    crash.actions.push_back(ref.actions[t]);
    if (env.step(ref.actions[t]).terminated) break;
  }
  // the last three policy steps, as the trainer keeps them
  crash.frames.erase(crash.frames.begin(), crash.frames.end() - 3);
  crash.actions.erase(crash.actions.begin(), crash.actions.end() - 3);
  expert::RuleExpert rule;
  const std::optional<expert::Reflection> reflection = rule.reflect(crash);
  ASSERT_TRUE(reflection.has_value());
  EXPECT_NE(reflection->corrected_action, crash.actions[reflection->frame]);
  EXPECT_NE(reflection->lesson.find("would have avoided it"), std::string::npos);
  // replay: the corrected action, then the rule expert, past the original crash step
  env.restore(crash.frames[reflection->frame]);
  int action = reflection->corrected_action;
  for (int t = reflection->frame; t < 3 + 2; ++t) {
    ASSERT_FALSE(env.step(action).crashed) << "crashed " << t - reflection->frame << " steps after the correction";
    action = rule.decide(expert::context_of(env, 0)).action;
  }
}

TEST(RuleExpertTest, ReflectionGivesUpWhenNothingHelps) {
  // already overlapping a stopped car: every action crashes
  sim::EnvConfig config = sim::make_preset("sarad");
  sim::HighwayEnv env(config);
  sim::Scene s;
  s.ego.x = 100;
  s.ego.lane = 1;
  s.ego.speed = 30;
  s.ego.target_speed = 30;
  sim::SceneVehicle wall;
  wall.x = 106;
  wall.lane = 1;
  wall.speed = 0;
  s.others = {wall};
  env.reset(s);
  expert::CollisionContext crash;
  crash.config = &env.config();
  crash.frames = {env.snapshot()};
  crash.actions = {sim::kIdle};
  EXPECT_FALSE(expert::RuleExpert().reflect(crash).has_value());
}

// Observations and actions of a policy over some seeded episodes.
struct Pairs {
  std::vector<float> obs;
  std::vector<int64_t> actions;
};

Pairs collect(bool rule_driver, uint64_t first_seed, int episodes) {
  sim::HighwayEnv env(sim::make_preset("sarad"));
  expert::RuleExpert rule;
  std::mt19937 rng(static_cast<uint32_t>(first_seed));
  Pairs p;
  for (int e = 0; e < episodes; ++e) {
    env.reset(first_seed + e);
    while (true) {
      const int action = rule_driver ? rule.decide(expert::context_of(env, 0)).action : static_cast<int>(rng() % 5);
      p.obs.insert(p.obs.end(), env.observation().begin(), env.observation().end());
      p.actions.push_back(action);
      const sim::StepResult& r = env.step(action);
      if (r.terminated || r.truncated) break;
    }
  }
  return p;
}

double roc_auc(const std::vector<float>& positive, const std::vector<float>& negative) {
  double wins = 0;
  for (float p : positive) {
    for (float n : negative) wins += p > n ? 1.0 : p == n ? 0.5 : 0.0;
  }
  return wins / (static_cast<double>(positive.size()) * negative.size());
}

TEST(DiscriminatorTest, SeparatesRuleExpertFromRandomPairs) {
  const Pairs expert_train = collect(true, 100, 150), random_train = collect(false, 1000, 400);
  const Pairs expert_test = collect(true, 5000, 10), random_test = collect(false, 6000, 30);
  imitation::Discriminator d({3e-4, 1e-8}, 10, 4, 5, 0);
  std::mt19937 rng(1);
  std::vector<float> eo(32 * 40), ao(32 * 40);
  std::vector<int64_t> ea(32), aa(32);
  for (int step = 0; step < 3000; ++step) {
    for (int k = 0; k < 32; ++k) {
      const size_t i = rng() % expert_train.actions.size(), j = rng() % random_train.actions.size();
      std::copy_n(expert_train.obs.begin() + i * 40, 40, eo.begin() + k * 40);
      std::copy_n(random_train.obs.begin() + j * 40, 40, ao.begin() + k * 40);
      ea[k] = expert_train.actions[i];
      aa[k] = random_train.actions[j];
    }
    d.train_step({eo.data(), ea.data(), 32}, {ao.data(), aa.data(), 32});
  }
  const auto p = d.probability({expert_test.obs.data(), expert_test.actions.data(), static_cast<int>(expert_test.actions.size())});
  const auto n = d.probability({random_test.obs.data(), random_test.actions.data(), static_cast<int>(random_test.actions.size())});
  // 0.913 on the dev machine: 88 % of the rule's actions are IDLE, which random
  // pairs share a fifth of the time, so the margin comes from the states
  EXPECT_GE(roc_auc(p, n), 0.9);
}

TEST(DiscriminatorTest, SqueezeExcitationWeightsAreGatesThatFollowTheInput) {
  imitation::Discriminator d({}, 10, 4, 5, 3);
  std::vector<float> obs(2 * 40);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1, 1);
  for (float& v : obs) v = u(rng);
  const std::vector<float> w = d.attention_weights(obs.data(), 2);
  ASSERT_EQ(w.size(), 2u * 32);
  for (float v : w) {
    EXPECT_GT(v, 0.0f);
    EXPECT_LT(v, 1.0f);
  }
  EXPECT_NE(std::vector<float>(w.begin(), w.begin() + 32), std::vector<float>(w.begin() + 32, w.end()));
}

TEST(DiscriminatorTest, ImitationRewardIsMinusLogOneMinusD) {
  EXPECT_NEAR(imitation::imitation_reward(0.5, 1e-8), std::log(2.0), 1e-7);
  EXPECT_NEAR(imitation::imitation_reward(0.0, 1e-8), 0.0, 1e-7);
  EXPECT_NEAR(imitation::imitation_reward(1.0, 1e-8), -std::log(1e-8), 1e-6);  // finite thanks to eta
  imitation::Discriminator d({}, 10, 4, 5, 0);
  std::vector<float> obs(3 * 40, 0.25f);
  const std::vector<int64_t> actions = {0, 3, 4};
  const auto prob = d.probability({obs.data(), actions.data(), 3});
  const auto reward = d.imitation_reward({obs.data(), actions.data(), 3});
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(reward[k], -std::log(1 - prob[k] + 1e-8), 1e-5);
}


train::TrainConfig expert_run(int64_t steps, const std::vector<std::string>& sets) {
  std::vector<std::string> all = {"agent.exploration=\"expert\"", "agent.learning_starts=0",
                                  "run.total_timesteps=" + std::to_string(steps)};
  all.insert(all.end(), sets.begin(), sets.end());
  return train::parse_train_config("", "test", all);
}

std::array<int, 4> source_totals(const std::string& run_dir) {
  std::array<int, 4> totals{};
  for (const auto& r : train::read_episodes_csv(run_dir + "/episodes.csv")) {
    for (int k = 0; k < 4; ++k) totals[k] += r.actions_by_source[k];
  }
  return totals;
}

TEST(EpsilonExpertTest, ExpertDecidesOnlyWhenEpsilonSaysSo) {
  testing::TempDir dir;
  train::train(expert_run(1500, {"agent.exploration_initial_eps=0.3", "agent.exploration_final_eps=0.3"}), dir.file("a"));
  const auto a = source_totals(dir.file("a"));  // agent, expert, random, shield
  const int finished = a[0] + a[1] + a[2] + a[3];
  EXPECT_NEAR(static_cast<double>(a[1]) / finished, 0.3, 0.04);
  EXPECT_EQ(a[2], 0);  // expert exploration draws no random actions
  EXPECT_EQ(a[3], 0);
  train::train(expert_run(600, {"agent.exploration_initial_eps=0", "agent.exploration_final_eps=0"}), dir.file("b"));
  const auto b = source_totals(dir.file("b"));
  EXPECT_EQ(b[1], 0);
  EXPECT_GT(b[0], 0);
  // the expert's share decays to 0 while epsilon keeps a random floor of 0.2
  train::train(expert_run(2000, {"agent.exploration_fraction=0.25", "agent.exploration_final_eps=0.2",
                                 "agent.expert_final_eps=0"}),
               dir.file("c"));
  for (const auto& r : train::read_episodes_csv(dir.file("c") + "/episodes.csv")) {
    if (r.first_step > 500) {
      EXPECT_EQ(r.actions_by_source[1], 0) << "episode " << r.episode;
    }
  }
  EXPECT_GT(source_totals(dir.file("c"))[2], 0);
}

TEST(EpsilonExpertTest, LearnerThreadsDoNotChangeResults) {
  testing::TempDir dir;
  const std::vector<std::string> sets = {"agent.discriminator=true", "agent.learning_starts=50"};
  auto with_threads = [&](int threads) {
    std::vector<std::string> all = sets;
    all.push_back("run.learner_threads=" + std::to_string(threads));
    return expert_run(700, all);
  };
  train::train(with_threads(1), dir.file("one"));
  train::train(with_threads(2), dir.file("two"));
  EXPECT_EQ(testing::rows_without_wall_time(dir.file("one/episodes.csv")), testing::rows_without_wall_time(dir.file("two/episodes.csv")));
}

TEST(EpsilonExpertTest, DiscriminatorRunResumesExactly) {
  testing::TempDir dir;
  const std::vector<std::string> sets = {"agent.discriminator=true", "agent.exploration_fraction=0",
                                         "agent.exploration_initial_eps=0.4", "agent.exploration_final_eps=0.4",
                                         "agent.learning_starts=50"};
  train::train(expert_run(900, sets), dir.file("straight"));
  train::train(expert_run(500, sets), dir.file("split"));
  train::resume(dir.file("split"), 900);
  EXPECT_EQ(testing::rows_without_wall_time(dir.file("split/episodes.csv")), testing::rows_without_wall_time(dir.file("straight/episodes.csv")));
  const json summary = json::parse(testing::read_text(dir.file("straight/summary.json")));
  EXPECT_GT(summary["imitation"]["discriminator_steps"].get<int>(), 500);
  EXPECT_GT(summary["imitation"]["mean_imitation_reward"].get<double>(), 0.0);
  EXPECT_EQ(json::parse(testing::read_text(dir.file("split/summary.json")))["imitation"], summary["imitation"]);
}

// Each lever beyond the paper keeps the resume exact: its state (the n-step
// windows, the priorities, the dueling network) is in the checkpoint. (As
// epsilon's decay, prioritized replay's beta follows the run's length:
// beta0 = 1 keeps it fixed while the split run's length changes.)
class LeverResumeTest : public ::testing::TestWithParam<std::vector<std::string>> {};

TEST_P(LeverResumeTest, ARunResumesExactly) {
  testing::TempDir dir;
  std::vector<std::string> sets = {"agent.exploration_fraction=0", "agent.exploration_initial_eps=0.4",
                                   "agent.exploration_final_eps=0.4", "agent.learning_starts=50"};
  sets.insert(sets.end(), GetParam().begin(), GetParam().end());
  train::train(expert_run(900, sets), dir.file("straight"));
  train::train(expert_run(500, sets), dir.file("split"));
  train::resume(dir.file("split"), 900);
  EXPECT_EQ(testing::rows_without_wall_time(dir.file("split/episodes.csv")),
            testing::rows_without_wall_time(dir.file("straight/episodes.csv")));
  EXPECT_EQ(json::parse(testing::read_text(dir.file("split/summary.json")))["whole_run"],
            json::parse(testing::read_text(dir.file("straight/summary.json")))["whole_run"]);
  // the learner ends the same: its buffer, priorities and windows byte for
  // byte, its network to the last bit (LibTorch's archive bytes vary)
  const std::string split_path = dir.file("split/checkpoints/latest.ckpt");
  const std::string straight_path = dir.file("straight/checkpoints/latest.ckpt");
  const Sections split = read_sections(split_path, "SARADCKPT"), straight = read_sections(straight_path, "SARADCKPT");
  for (const char* section : {"replay.v2", "prioritized.v1", "nstep.v1.0"}) {
    EXPECT_EQ(split.count(section), straight.count(section)) << section;
    if (split.count(section)) {
      EXPECT_TRUE(split.at(section) == straight.at(section)) << section << " differs";
    }
  }
  const train::TrainConfig config = expert_run(900, sets);
  const auto split_agent = train::load_checkpoint_agent(split_path, config);
  const auto straight_agent = train::load_checkpoint_agent(straight_path, config);
  sim::HighwayEnv env(config.env);
  for (uint64_t seed = 0; seed < 5; ++seed) {
    const auto& obs = env.reset(seed);
    EXPECT_EQ(split_agent->q_values(obs.data()), straight_agent->q_values(obs.data())) << seed;
  }
}

INSTANTIATE_TEST_SUITE_P(Levers, LeverResumeTest,
                         ::testing::Values(std::vector<std::string>{"agent.dueling=true"},
                                           std::vector<std::string>{"agent.n_step=3"},
                                           std::vector<std::string>{"agent.prioritized_replay=true", "agent.priority_beta0=1.0"},
                                           std::vector<std::string>{"agent.margin_weight=1.0"},
                                           std::vector<std::string>{"agent.dueling=true", "agent.n_step=3",
                                                                    "agent.prioritized_replay=true", "agent.priority_beta0=1.0",
                                                                    "agent.margin_weight=1.0", "agent.double_q=true"}));

}  // namespace
}  // namespace sarad
