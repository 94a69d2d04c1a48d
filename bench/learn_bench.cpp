// Google Benchmark microbenchmarks of the learners: a DQN update and a
// discriminator step on the paper's shapes (batch 32, 10 x 4 observations),
// and configs/ppo.toml's PPO: a round's batched decision for 16 envs and a
// round that completes a rollout (its update).
#include <benchmark/benchmark.h>

#include <random>

#include "imitation/discriminator.h"
#include "rl/dqn.h"
#include "rl/ppo.h"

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

// configs/ppo.toml's learner: 16 envs, rollouts of 128 rounds, 4 epochs of
// minibatches of 512 rows, one shared [64, 64] network.
rl::PpoOptions ppo_toml() {
  rl::PpoOptions o;
  o.n_steps = 128;
  o.batch_size = 512;
  o.n_epochs = 4;
  o.shared_network = true;
  return o;
}

// One round: the decision for 16 envs, then their outcomes (no update due).
void ppo_round(rl::PpoLearner* ppo, const rl::Batch& b, int64_t* step) {
  rl::Choice choices[16];
  ppo->act(b.obs.data(), 16, *step, choices);
  for (int e = 0; e < 16; ++e) {
    rl::Transition t;
    t.env = e;
    t.obs = &b.obs[static_cast<size_t>(e) * 40];
    t.next_obs = &b.next_obs[static_cast<size_t>(e) * 40];
    t.action = choices[e].action;
    t.reward = b.reward[e];
    ppo->observe(t);
    ++*step;
  }
}

void BM_PpoRound(benchmark::State& state) {
  rl::set_torch_threads(1);
  rl::PpoLearner ppo(ppo_toml(), 40, 5, 16, 1 << 30, 0, 0);
  const rl::Batch b = random_batch(16, 40);
  int64_t step = 0;
  for (auto _ : state) {
    ppo_round(&ppo, b, &step);
    if (step % 2048 == 0) {  // the rollout is full: its update, untimed
      state.PauseTiming();
      ppo.update(step);
      state.ResumeTiming();
    }
  }
}
BENCHMARK(BM_PpoRound);

// The update of one 2,048-step rollout (the rounds that fill it untimed);
// arguments: batch_size, shared_network.
void BM_PpoUpdate(benchmark::State& state) {
  rl::set_torch_threads(1);
  rl::PpoOptions o = ppo_toml();
  o.batch_size = static_cast<int>(state.range(0));
  o.shared_network = state.range(1) != 0;
  rl::PpoLearner ppo(o, 40, 5, 16, 1 << 30, 0, 0);
  const rl::Batch b = random_batch(16, 40);
  int64_t step = 0;
  for (auto _ : state) {
    state.PauseTiming();
    for (int r = 0; r < 128; ++r) ppo_round(&ppo, b, &step);
    state.ResumeTiming();
    benchmark::DoNotOptimize(ppo.update(step));
  }
}
// configs/ppo.toml's, then SB3's two networks, then also at SB3's 64-row minibatches
BENCHMARK(BM_PpoUpdate)->Unit(benchmark::kMillisecond)->Args({512, 1})->Args({512, 0})->Args({64, 0});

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
