// The DQN levers beyond the paper, each on hand-made data: n-step
// transitions and their targets, prioritized sampling and its importance
// weights, the dueling head, the large-margin loss, weighted rows.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <sstream>

#include "base/binary_io.h"
#include "rl/dqn.h"
#include "rl/n_step.h"
#include "rl/prioritized_replay.h"
#include "rl/replay_buffer.h"

namespace sarad::rl {
namespace {

constexpr int kObsDim = 2;

// Observation k of a hand-made episode: (k, -k).
std::vector<float> obs_of(int k) { return {static_cast<float>(k), static_cast<float>(-k)}; }

// Pushes the steps k = 0..rewards.size()-1 (s_k -> s_{k+1}, action k % 5,
// reward rewards[k]); the last one ends the episode as `terminated` says.
std::vector<NStepTransition> push_episode(NStepWindow* window, const std::vector<float>& rewards, bool terminated) {
  std::vector<NStepTransition> out;
  for (size_t k = 0; k < rewards.size(); ++k) {
    const bool end = k + 1 == rewards.size();
    const int at = static_cast<int>(k);
    for (auto& t : window->push(obs_of(at).data(), kObsDim, at % 5, ActionSource::kAgent, rewards[k],
                                obs_of(at + 1).data(), end && terminated, end))
      out.push_back(std::move(t));
  }
  return out;
}

TEST(NStepTest, ReturnsSumNStepsAndShortenAtTheEpisodesEnd) {
  NStepWindow window(3, 0.5);
  const auto t = push_episode(&window, {1, 2, 4, 8, 16}, /*terminated=*/true);
  ASSERT_EQ(t.size(), 5u);
  // (start step, reward sum, steps, next obs index)
  const std::vector<std::tuple<int, float, int, int>> expected = {
      {0, 1 + 0.5f * 2 + 0.25f * 4, 3, 3}, {1, 2 + 0.5f * 4 + 0.25f * 8, 3, 4}, {2, 4 + 0.5f * 8 + 0.25f * 16, 3, 5},
      {3, 8 + 0.5f * 16, 2, 5},            {4, 16, 1, 5}};
  for (size_t k = 0; k < t.size(); ++k) {
    const auto& [start, reward, steps, next] = expected[k];
    EXPECT_EQ(t[k].obs, obs_of(start)) << k;
    EXPECT_EQ(t[k].action, start % 5) << k;
    EXPECT_FLOAT_EQ(t[k].reward, reward) << k;
    EXPECT_EQ(t[k].steps, steps) << k;
    EXPECT_EQ(t[k].next_obs, obs_of(next)) << k;
    EXPECT_EQ(t[k].terminated, k >= 2) << k;  // the ones reaching the terminal state
  }
  EXPECT_EQ(window.pending(), 0);
  // a truncated episode ends the same way but bootstraps
  const auto truncated = push_episode(&window, {1, 1}, /*terminated=*/false);
  ASSERT_EQ(truncated.size(), 2u);
  EXPECT_FALSE(truncated[0].terminated);
  EXPECT_EQ(truncated[0].steps, 2);
}

TEST(NStepTest, OneStepPassesEachStepThrough) {
  NStepWindow window(1, 0.9);
  const auto t = push_episode(&window, {0.25f, 0.5f}, true);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[0].reward, 0.25f);
  EXPECT_EQ(t[0].steps, 1);
  EXPECT_FALSE(t[0].terminated);
  EXPECT_TRUE(t[1].terminated);
}

TEST(NStepTest, APendingWindowSurvivesSaveAndLoad) {
  NStepWindow a(4, 0.9), b(4, 0.9);
  for (int k = 0; k < 2; ++k) a.push(obs_of(k).data(), kObsDim, 1, ActionSource::kExpert, 1.0f, obs_of(k + 1).data(), false, false);
  std::stringstream bytes;
  a.save(bytes);
  b.load(bytes);
  EXPECT_EQ(b.pending(), 2);
  const auto ta = a.push(obs_of(2).data(), kObsDim, 1, ActionSource::kExpert, 1.0f, obs_of(3).data(), true, true);
  const auto tb = b.push(obs_of(2).data(), kObsDim, 1, ActionSource::kExpert, 1.0f, obs_of(3).data(), true, true);
  ASSERT_EQ(ta.size(), tb.size());
  for (size_t k = 0; k < ta.size(); ++k) {
    EXPECT_EQ(ta[k].obs, tb[k].obs);
    EXPECT_EQ(ta[k].reward, tb[k].reward);
    EXPECT_EQ(tb[k].source, ActionSource::kExpert);
  }
  NStepWindow shorter(2, 0.9);
  std::stringstream again;
  a.save(again);  // empty now
  EXPECT_NO_THROW(shorter.load(again));
  EXPECT_THROW(NStepWindow(0, 0.9), std::invalid_argument);
}

DqnOptions small_net() {
  DqnOptions o;
  o.net_arch = {8};
  o.learning_rate = 1e-2;
  o.gamma = 0.5;
  return o;
}

// The target of an n-step row discounts its bootstrap by gamma^steps: the
// update's TD errors, taken before its step, equal the hand-computed ones.
TEST(NStepTest, TargetsDiscountByGammaToTheSteps) {
  NStepWindow window(3, 0.5);
  ReplayBuffer buffer(8, kObsDim);
  for (const auto& t : push_episode(&window, {1, 2, 4, 8}, /*terminated=*/false))
    buffer.add(t.obs.data(), t.action, t.reward, t.next_obs.data(), t.terminated, t.source, t.steps);
  ASSERT_EQ(buffer.size(), 4);  // steps 3, 3, 2, 1
  Batch batch;
  buffer.gather({0, 1, 2, 3}, &batch);
  EXPECT_EQ(batch.steps, (std::vector<int32_t>{3, 3, 2, 1}));
  DqnAgent agent(small_net(), kObsDim, 5, 3);  // target = online at construction
  std::vector<float> expected;
  for (int k = 0; k < 4; ++k) {
    const std::vector<float> q = agent.q_values(&batch.obs[k * kObsDim]);
    const std::vector<float> next_q = agent.q_values(&batch.next_obs[k * kObsDim]);
    const float bootstrap = *std::max_element(next_q.begin(), next_q.end());
    expected.push_back(std::abs(batch.reward[k] + std::pow(0.5f, batch.steps[k]) * bootstrap - q[batch.action[k]]));
  }
  const UpdateStats stats = agent.update(batch);
  ASSERT_EQ(stats.td_error.size(), 4u);
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(stats.td_error[k], expected[k], 1e-5) << k;
}

// penalty_share's batch: the replay buffer's rows, then the penalty rows,
// which weigh 1 beside prioritized replay's importance weights.
TEST(AppendRowsTest, PenaltyRowsFollowTheReplayRowsAndWeighOne) {
  ReplayBuffer replay(8, kObsDim), penalties(8, kObsDim);
  for (int k = 0; k < 3; ++k) replay.add(obs_of(k).data(), 1, 0.5f, obs_of(k + 1).data(), false, ActionSource::kAgent, 2);
  penalties.add(obs_of(7).data(), 3, -0.5f, obs_of(7).data(), true, ActionSource::kShield);
  Batch batch, rows;
  replay.gather({0, 2}, &batch);
  batch.weight = {0.25f, 0.5f};
  penalties.gather({0}, &rows);
  append_rows(rows, &batch);
  ASSERT_EQ(batch.size, 3);
  EXPECT_EQ(batch.obs, (std::vector<float>{0, 0, 2, -2, 7, -7}));
  EXPECT_EQ(batch.next_obs, (std::vector<float>{1, -1, 3, -3, 7, -7}));
  EXPECT_EQ(batch.action, (std::vector<int64_t>{1, 1, 3}));
  EXPECT_EQ(batch.reward, (std::vector<float>{0.5f, 0.5f, -0.5f}));
  EXPECT_EQ(batch.terminated, (std::vector<float>{0, 0, 1}));
  EXPECT_EQ(batch.steps, (std::vector<int32_t>{2, 2, 1}));
  EXPECT_EQ(batch.weight, (std::vector<float>{0.25f, 0.5f, 1.0f}));
  Batch uniform;
  replay.gather({1}, &uniform);
  append_rows(rows, &uniform);
  EXPECT_TRUE(uniform.weight.empty());  // no weights: all 1 already
  EXPECT_EQ(uniform.size, 2);
}

TEST(PrioritizedReplayTest, ProbabilitiesFollowTheErrorsAndNewOnesGetTheLargest) {
  PrioritizedReplay replay(4, {/*alpha=*/1.0, /*beta0=*/0.4, /*epsilon=*/1e-6});
  for (int i = 0; i < 4; ++i) replay.added(i);
  for (int i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(replay.probability(i), 0.25);
  replay.update({0, 1, 2, 3}, {1.0f, 2.0f, 3.0f, 4.0f});
  const double total = 10 + 4e-6;
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(replay.probability(i), (i + 1 + 1e-6) / total, 1e-12) << i;
  // alpha flattens them
  PrioritizedReplay square_root(4, {0.5, 0.4, 1e-6});
  for (int i = 0; i < 4; ++i) square_root.added(i);
  square_root.update({0, 3}, {0.0f, 8.0f});
  // priorities: (1e-6)^.5, 1 (the largest before), 1, (8 + 1e-6)^.5: the largest error is now 8
  EXPECT_NEAR(square_root.probability(3) / square_root.probability(1), std::sqrt(8.0 + 1e-6), 1e-12);
  square_root.added(1);  // rewritten: the largest error seen, 8
  EXPECT_NEAR(square_root.probability(1), square_root.probability(3), 1e-12);
}

TEST(PrioritizedReplayTest, DrawFrequenciesMatchTheProbabilities) {
  PrioritizedReplay replay(6, {1.0, 0.4, 1e-6});
  for (int i = 0; i < 5; ++i) replay.added(i);  // 5 of 6 slots filled
  replay.update({0, 1, 2, 3, 4}, {1.0f, 0.0f, 2.0f, 5.0f, 2.0f});
  std::mt19937_64 rng(7);
  std::map<int, int> counts;
  std::vector<int> indices;
  std::vector<float> weights;
  const int rounds = 5000, batch = 8;
  for (int r = 0; r < rounds; ++r) {
    replay.sample(batch, 5, 1.0, &rng, &indices, &weights);
    for (int i : indices) ++counts[i];
  }
  EXPECT_EQ(counts.count(5), 0u);  // the empty slot is never drawn
  for (int i = 0; i < 5; ++i)
    EXPECT_NEAR(static_cast<double>(counts[i]) / (rounds * batch), replay.probability(i), 0.01) << i;
}

TEST(PrioritizedReplayTest, ImportanceWeightsUndoTheDrawRelativeToTheRarest) {
  PrioritizedReplay replay(4, {1.0, 0.4, 1e-6});
  for (int i = 0; i < 4; ++i) replay.added(i);
  replay.update({0, 1, 2, 3}, {1.0f, 2.0f, 3.0f, 4.0f});
  std::mt19937_64 rng(3);
  std::vector<int> indices;
  std::vector<float> weights;
  for (const double beta : {1.0, 0.5}) {
    replay.sample(64, 4, beta, &rng, &indices, &weights);
    for (size_t k = 0; k < indices.size(); ++k) {
      // w_i = (N P_i)^-beta / (N P_min)^-beta = (P_min / P_i)^beta
      const double expected = std::pow(replay.probability(0) / replay.probability(indices[k]), beta);
      EXPECT_NEAR(weights[k], expected, 1e-6) << indices[k];
    }
  }
  EXPECT_DOUBLE_EQ(replay.beta_at(0, 100), 0.4);
  EXPECT_DOUBLE_EQ(replay.beta_at(50, 100), 0.7);
  EXPECT_DOUBLE_EQ(replay.beta_at(500, 100), 1.0);
}

TEST(PrioritizedReplayTest, ALoadedTreeDrawsExactlyAsTheOriginal) {
  PrioritizedReplay a(5, {0.6, 0.4, 1e-6}), b(5, {0.6, 0.4, 1e-6}), other(6, {0.6, 0.4, 1e-6});
  for (int i = 0; i < 4; ++i) a.added(i);
  a.update({0, 2, 3, 2}, {0.3f, 1.7f, 0.01f, 2.5f});
  std::stringstream bytes;
  a.save(bytes);
  b.load(bytes);
  std::mt19937_64 ra(11), rb(11);
  std::vector<int> ia, ib;
  std::vector<float> wa, wb;
  a.sample(16, 4, 0.6, &ra, &ia, &wa);
  b.sample(16, 4, 0.6, &rb, &ib, &wb);
  EXPECT_EQ(ia, ib);
  EXPECT_EQ(wa, wb);
  a.added(4);
  b.added(4);  // the largest error seen came along too
  EXPECT_EQ(a.probability(4), b.probability(4));
  std::stringstream again;
  a.save(again);
  EXPECT_THROW(other.load(again), CorruptData);
}

TEST(DuelingTest, QValuesHaveOneEntryPerActionAndTheirMeanIsTheValueHead) {
  DqnOptions o = small_net();
  o.dueling = true;
  DqnAgent agent(o, kObsDim, 5, 1);
  Batch batch;
  ReplayBuffer buffer(4, kObsDim);
  for (int k = 0; k < 4; ++k) buffer.add(obs_of(k).data(), k, 1.0f, obs_of(k + 1).data(), true, ActionSource::kAgent);
  buffer.gather({0, 1, 2, 3}, &batch);
  for (int step = 0; step < 20; ++step) agent.update(batch);  // identifiable after training too
  for (int k = 0; k < 4; ++k) {
    const std::vector<float> q = agent.q_values(obs_of(k).data());
    ASSERT_EQ(q.size(), 5u);
    double mean = 0;
    for (float v : q) mean += v / 5;
    EXPECT_NEAR(mean, agent.state_value(obs_of(k).data()), 1e-5) << k;
  }
  // a plain network's value is its best Q
  DqnAgent plain(small_net(), kObsDim, 5, 1);
  const std::vector<float> q = plain.q_values(obs_of(2).data());
  EXPECT_EQ(plain.state_value(obs_of(2).data()), *std::max_element(q.begin(), q.end()));
  // the two shapes never load into each other
  std::stringstream bytes;
  agent.save(bytes);
  EXPECT_THROW(plain.load(bytes), CorruptData);
}

// Two rows from one state: the expert chose action 1 in row 0; row 1 is
// the agent's, so it does not count.
Batch margin_batch() {
  Batch b;
  b.size = 2;
  b.obs_dim = kObsDim;
  b.obs = {0.5f, -0.5f, 0.5f, -0.5f};
  b.next_obs = b.obs;
  b.action = {1, 3};
  b.reward = {0, 0};
  b.terminated = {1, 1};
  b.steps = {1, 1};
  b.expert = {1, 0};
  return b;
}

TEST(MarginLossTest, IsTheExpertActionsShortfallOnAKnownBatch) {
  DqnOptions o = small_net();
  o.margin_weight = 1.0;
  o.margin = 0.8;
  DqnAgent agent(o, kObsDim, 5, 4);
  const Batch b = margin_batch();
  const std::vector<float> q = agent.q_values(b.obs.data());
  double best = -1e9;
  for (int a = 0; a < 5; ++a) best = std::max(best, q[a] + (a == 1 ? 0.0 : 0.8));
  EXPECT_NEAR(agent.update(b).margin_loss, best - q[1], 1e-5);
  // trained on it, the expert's action leads every other by the margin
  for (int step = 0; step < 400; ++step) agent.update(b);
  const std::vector<float> after = agent.q_values(b.obs.data());
  for (int a = 0; a < 5; ++a) {
    if (a != 1) EXPECT_GT(after[1], after[a] + 0.7) << a;
  }
  // without expert rows the term is 0
  Batch agents_only = b;
  agents_only.expert = {0, 0};
  EXPECT_EQ(agent.update(agents_only).margin_loss, 0.0);
}

// Importance weights scale each row's Huber loss: weights (2, 0) leave
// exactly row 0's loss; all ones equal the unweighted mean.
TEST(WeightedLossTest, WeightsScaleEachRowsHuberLoss) {
  Batch b = margin_batch();
  b.expert = {0, 0};
  b.reward = {3.0f, 0.2f};  // row 0 beyond Huber's quadratic zone, row 1 inside it
  DqnAgent a(small_net(), kObsDim, 5, 5), c(small_net(), kObsDim, 5, 5), d(small_net(), kObsDim, 5, 5);
  const UpdateStats plain = a.update(b);
  b.weight = {1.0f, 1.0f};
  EXPECT_NEAR(c.update(b).loss, plain.loss, 1e-6);
  b.weight = {2.0f, 0.0f};
  const double delta = plain.td_error[0];
  const double huber = delta < 1 ? 0.5 * delta * delta : delta - 0.5;
  EXPECT_NEAR(d.update(b).loss, huber, 1e-5);
}

}  // namespace
}  // namespace sarad::rl
