// Google Benchmark microbenchmarks of the learners: a DQN update and a
// discriminator step on the paper's shapes (batch 32, 10 x 4 observations).
#include <benchmark/benchmark.h>

#include <random>

#include "imitation/discriminator.h"
#include "rl/dqn.h"

namespace {

using namespace sarad;

rl::Batch random_batch(int n, int obs_dim) {
  std::mt19937 rng(0);
  std::uniform_real_distribution<float> u(-1, 1);
  rl::Batch b;
  b.size = n;
  b.obs_dim = obs_dim;
  for (int k = 0; k < n * obs_dim; ++k) {
    b.obs.push_back(u(rng));
    b.next_obs.push_back(u(rng));
  }
  for (int k = 0; k < n; ++k) {
    b.action.push_back(k % 5);
    b.reward.push_back(u(rng));
    b.terminated.push_back(0);
  }
  return b;
}

void BM_DqnUpdate(benchmark::State& state) {
  rl::set_torch_threads(1);
  rl::DqnAgent agent({}, 40, 5, 0);
  const rl::Batch b = random_batch(32, 40);
  for (auto _ : state) benchmark::DoNotOptimize(agent.update(b).loss);
}
BENCHMARK(BM_DqnUpdate);

void BM_GreedyAction(benchmark::State& state) {
  rl::set_torch_threads(1);
  rl::DqnAgent agent({}, 40, 5, 0);
  const rl::Batch b = random_batch(1, 40);
  for (auto _ : state) benchmark::DoNotOptimize(agent.greedy_action(b.obs.data()));
}
BENCHMARK(BM_GreedyAction);

void BM_DiscriminatorStep(benchmark::State& state) {
  rl::set_torch_threads(1);
  imitation::Discriminator d({}, 10, 4, 5, 0);
  const rl::Batch e = random_batch(32, 40), a = random_batch(32, 40);
  for (auto _ : state) {
    benchmark::DoNotOptimize(d.train_step({e.obs.data(), e.action.data(), 32}, {a.obs.data(), a.action.data(), 32}).loss);
  }
}
BENCHMARK(BM_DiscriminatorStep);

void BM_ImitationReward(benchmark::State& state) {
  rl::set_torch_threads(1);
  imitation::Discriminator d({}, 10, 4, 5, 0);
  const rl::Batch b = random_batch(32, 40);
  for (auto _ : state) benchmark::DoNotOptimize(d.imitation_reward({b.obs.data(), b.action.data(), 32}).data());
}
BENCHMARK(BM_ImitationReward);

}  // namespace
