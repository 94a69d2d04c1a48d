// Replay buffer, DQN agent and metrics: the pieces of the trainer.
#include <gtest/gtest.h>

#include <sstream>

#include "base/binary_io.h"
#include "rl/dqn.h"
#include "rl/replay_buffer.h"
#include "train/metrics.h"

namespace sarad {
namespace {

using rl::ActionSource;

TEST(ReplayBufferTest, RingOverwritesTheOldest) {
  rl::ReplayBuffer buffer(3, 2);
  for (int k = 0; k < 5; ++k) {
    const float obs[2] = {static_cast<float>(k), 0};
    buffer.add(obs, k % 5, static_cast<float>(k), obs, false, ActionSource::kAgent);
  }
  EXPECT_EQ(buffer.size(), 3);
  std::mt19937_64 rng(1);
  rl::Batch batch;
  buffer.sample(200, &rng, &batch);
  for (int k = 0; k < batch.size; ++k) EXPECT_GE(batch.reward[k], 2.0f);  // 0 and 1 were overwritten
}

TEST(ReplayBufferTest, SampleFromOneSourceOnly) {
  rl::ReplayBuffer buffer(10, 1);
  for (int k = 0; k < 10; ++k) {
    const float obs[1] = {static_cast<float>(k)};
    buffer.add(obs, 0, 0, obs, false, k % 3 == 0 ? ActionSource::kExpert : ActionSource::kAgent);
  }
  std::mt19937_64 rng(2);
  rl::Batch batch;
  ASSERT_TRUE(buffer.sample_from(ActionSource::kExpert, 50, &rng, &batch));
  for (float v : batch.obs) EXPECT_EQ(static_cast<int>(v) % 3, 0);
  EXPECT_FALSE(buffer.sample_from(ActionSource::kShield, 5, &rng, &batch));
}

TEST(ReplayBufferTest, SaveLoadRoundTrips) {
  rl::ReplayBuffer a(4, 2), b(4, 2), other(5, 2);
  const float obs[2] = {1, 2}, next[2] = {3, 4};
  a.add(obs, 3, 0.5f, next, true, ActionSource::kRandom);
  std::stringstream bytes;
  a.save(bytes);
  b.load(bytes);
  EXPECT_EQ(b.size(), 1);
  EXPECT_EQ(b.action_at(0), 3);
  EXPECT_EQ(b.source_at(0), ActionSource::kRandom);
  EXPECT_EQ(b.obs_at(0)[1], 2.0f);
  std::stringstream again;
  a.save(again);
  EXPECT_THROW(other.load(again), CorruptData);
}

rl::Batch constant_batch() {
  rl::Batch b;
  b.size = 32;
  b.obs_dim = 4;
  for (int k = 0; k < 32; ++k) {
    for (int d = 0; d < 4; ++d) {
      b.obs.push_back(static_cast<float>((k + d) % 5) / 5);
      b.next_obs.push_back(0);
    }
    b.action.push_back(k % 3);
    b.reward.push_back(k % 3 == 0 ? 1.0f : 0.0f);
    b.terminated.push_back(1);
  }
  return b;
}

TEST(DqnTest, UpdatesFitTheRewardedAction) {
  rl::DqnAgent agent(rl::DqnOptions{{32}, 1e-2, 0.9, 10, false}, 4, 3, 0);
  const rl::Batch b = constant_batch();
  const double first = agent.update(b).loss;
  double last = first;
  for (int k = 0; k < 300; ++k) last = agent.update(b).loss;
  EXPECT_LT(last, first * 0.1);
  // terminal transitions: Q(s, a) -> r, so action 0 (reward 1) wins where it was taken
  const std::vector<float> q = agent.q_values(&b.obs[0]);
  EXPECT_NEAR(q[0], 1.0, 0.2);
  EXPECT_EQ(agent.greedy_action(&b.obs[0]), 0);
}

TEST(DqnTest, SaveLoadRestoresNetworksAndOptimizer) {
  const rl::DqnOptions options{{16, 16}, 1e-3, 0.9, 10, true};
  rl::DqnAgent a(options, 4, 3, 1), b(options, 4, 3, 2);
  const rl::Batch batch = constant_batch();
  for (int k = 0; k < 5; ++k) a.update(batch);
  std::stringstream bytes;
  a.save(bytes);
  b.load(bytes);
  EXPECT_EQ(a.q_values(&batch.obs[4]), b.q_values(&batch.obs[4]));
  // the same next update on both: identical only if Adam's moments came along
  a.update(batch);
  b.update(batch);
  EXPECT_EQ(a.q_values(&batch.obs[4]), b.q_values(&batch.obs[4]));
  rl::DqnAgent wider(rl::DqnOptions{{32, 16}, 1e-3, 0.9, 10, false}, 4, 3, 0);
  std::stringstream again;
  a.save(again);
  EXPECT_THROW(wider.load(again), CorruptData);
}

TEST(MetricsTest, SummaryAndConfidenceInterval) {
  std::vector<train::EpisodeRecord> rows(3);
  rows[0] = {0, 1, 10, 10, 8.0, 0.8, true, 20, 1, 0.5, {}, 0};
  rows[1] = {1, 11, 30, 20, 18.0, 0.9, false, 24, 2, 0.4, {}, 0};
  rows[2] = {2, 31, 70, 40, 30.0, 0.75, false, 28, 0, 0.3, {}, 0};
  const train::Summary all = train::summarize(rows, 1);
  EXPECT_EQ(all.episodes, 3);
  EXPECT_DOUBLE_EQ(all.mean_steps, 70.0 / 3);
  EXPECT_DOUBLE_EQ(all.mean_reward_per_step, (0.8 + 0.9 + 0.75) / 3);
  EXPECT_DOUBLE_EQ(all.collision_rate, 1.0 / 3);
  const train::Summary late = train::summarize(rows, 11);
  EXPECT_EQ(late.episodes, 2);
  EXPECT_DOUBLE_EQ(late.mean_total_reward, 24.0);
  const train::MeanCi ci = train::mean_ci({1, 2, 3});
  EXPECT_DOUBLE_EQ(ci.mean, 2);
  EXPECT_NEAR(ci.half_width, 4.303 * 1 / std::sqrt(3.0), 1e-9);
  EXPECT_EQ(train::mean_ci({5}).half_width, 0);
}

TEST(MetricsTest, CsvRowsRoundTrip) {
  train::EpisodeRecord r{7, 100, 140, 41, 33.25, 33.25 / 41, true, 23.5, 3, 0.05, {30, 5, 6, 0}, 0.012, 95.5};
  const std::string row = train::episodes_csv_row(r);
  char path[] = "/tmp/sarad-csv-XXXXXX";
  const int fd = ::mkstemp(path);
  ASSERT_GE(fd, 0);
  const std::string text = train::episodes_csv_header() + "\n" + row + "\n";
  ASSERT_EQ(::write(fd, text.data(), text.size()), static_cast<ssize_t>(text.size()));
  ::close(fd);
  const auto rows = train::read_episodes_csv(path);
  std::remove(path);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(train::episodes_csv_row(rows[0]), row);
}

}  // namespace
}  // namespace sarad
