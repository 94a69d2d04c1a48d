// Batched DQN: the greedy actions of a round in one forward pass, and
// stable-baselines3's schedule over n_envs envs (train_freq in rounds,
// gradient_steps per phase, -1 for as many as the phase's env steps, the
// target sync every target_update_interval / n_envs rounds).
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "rl/dqn.h"
#include "rl/dqn_learner.h"

namespace sarad::rl {
namespace {

TEST(BatchedDqnTest, TheGreedyActionsOfABatchAreEachRowsGreedyAction) {
  const int obs_dim = 6, rows = 9;
  DqnAgent agent(DqnOptions{}, obs_dim, 5, /*seed=*/3);
  std::mt19937 rng(1);
  std::normal_distribution<float> normal(0, 1);
  std::vector<float> obs(static_cast<size_t>(rows) * obs_dim);
  for (float& x : obs) x = normal(rng);
  std::vector<int> batched(rows, -1);
  agent.greedy_actions(obs.data(), rows, batched.data());
  std::vector<int> seen(5, 0);
  for (int i = 0; i < rows; ++i) {
    EXPECT_EQ(batched[i], agent.greedy_action(obs.data() + static_cast<size_t>(i) * obs_dim)) << "row " << i;
    ++seen[static_cast<size_t>(batched[i])];
  }
  EXPECT_LT(*std::max_element(seen.begin(), seen.end()), rows) << "every row chose alike: rows not told apart";
}

constexpr int kEnvs = 4;

DqnLearnerOptions four_envs() {
  DqnLearnerOptions o;
  o.learning_starts = 8;
  o.train_freq = 2;
  o.gradient_steps = 3;
  o.target_update_interval = 12;  // every 3 rounds
  return o;
}

TEST(BatchedDqnTest, TrainFreqCountsRoundsAndGradientStepsArePerPhase) {
  const DqnLearnerOptions o = four_envs();
  std::vector<int> steps, syncs;
  for (int64_t round = 1; round <= 8; ++round) {
    const DqnDue due = dqn_due(o, kEnvs, 4 * round);
    steps.push_back(due.gradient_steps);
    syncs.push_back(due.sync_target);
  }
  // rounds 2, 4, 6, 8 end a phase; round 2 (8 env steps) is not past learning_starts
  EXPECT_EQ(steps, (std::vector<int>{0, 0, 0, 3, 0, 3, 0, 3}));
  EXPECT_EQ(syncs, (std::vector<int>{0, 0, 1, 0, 0, 1, 0, 0}));
  // a run's last round of 2 envs (step 4 * 7 + 2 = round 8) ends a phase
  EXPECT_EQ(dqn_due(o, kEnvs, 30).gradient_steps, 3);
}

TEST(BatchedDqnTest, MinusOneGradientStepsAreThePhasesEnvSteps) {
  DqnLearnerOptions o = four_envs();
  o.gradient_steps = -1;
  EXPECT_EQ(dqn_due(o, kEnvs, 16).gradient_steps, 8);  // 2 rounds of 4 envs
  EXPECT_EQ(dqn_due(o, kEnvs, 12).gradient_steps, 0);
}

TEST(BatchedDqnTest, OneEnvIsThePapersProtocol) {
  const DqnLearnerOptions o;  // train_freq 1, 1 gradient step, target every 50 steps
  for (int64_t step = 1; step <= 400; ++step) {
    const DqnDue due = dqn_due(o, 1, step);
    EXPECT_EQ(due.gradient_steps, step > 200 ? 1 : 0) << step;
    EXPECT_EQ(due.sync_target, step % 50 == 0) << step;
  }
  // an interval below n_envs syncs every round
  EXPECT_TRUE(dqn_due(o, 100, 100).sync_target && dqn_due(o, 100, 200).sync_target);
}

// A learner over 4 envs: the agent's rows of a round are batched, the
// exploration's left as drawn; update() trains by the schedule above.
TEST(BatchedDqnTest, ALearnerOverFourEnvsTrainsByRounds) {
  DqnLearnerOptions o = four_envs();
  o.batch_size = 4;
  o.buffer_size = 100;
  o.exploration.fraction = 0.1;  // over 4 of the 40 steps: greedy after learning_starts but for 5 %
  DqnRun run;
  run.n_envs = kEnvs;
  run.total_steps = 40;
  const int obs_dim = 3;
  DqnLearner learner(o, run, obs_dim, 5, 1, 2, 3, nullptr);
  std::vector<float> obs(4 * obs_dim), next(4 * obs_dim);
  std::vector<Choice> choices(4);
  std::vector<int> trained;
  int agent_choices = 0;
  for (int64_t round = 0; round < 8; ++round) {
    for (size_t k = 0; k < obs.size(); ++k) obs[k] = static_cast<float>((round * 7 + static_cast<int64_t>(k)) % 5) - 2;
    learner.act(obs.data(), 4, 4 * round, choices.data());
    for (int e = 0; e < 4; ++e) {
      const Choice& c = choices[static_cast<size_t>(e)];
      ASSERT_GE(c.action, 0);
      ASSERT_LT(c.action, 5);
      agent_choices += c.source == ActionSource::kAgent;
      if (c.source == ActionSource::kAgent) {
        EXPECT_EQ(c.action, learner.greedy_action(obs.data() + static_cast<size_t>(e) * obs_dim)) << "round " << round;
      }
      Transition t;
      t.env = e;
      t.obs = obs.data() + static_cast<size_t>(e) * obs_dim;
      t.action = c.action;
      t.source = c.source;
      t.reward = 1;
      t.next_obs = next.data() + static_cast<size_t>(e) * obs_dim;
      learner.observe(t);
    }
    trained.push_back(learner.update(4 * (round + 1)));
  }
  EXPECT_GT(agent_choices, 0);
  EXPECT_EQ(trained, (std::vector<int>{0, 0, 0, 3, 0, 3, 0, 3}));
}

}  // namespace
}  // namespace sarad::rl
