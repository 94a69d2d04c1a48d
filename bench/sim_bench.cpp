// Google Benchmark microbenchmarks of the simulator's parts.
#include <benchmark/benchmark.h>

#include <random>

#include "sim/highway_env.h"
#include "sim/numpy_random.h"

namespace {

using namespace sarad::sim;

EnvConfig bench_config(const char* preset) {
  EnvConfig c = make_preset(preset);  // as `sarad bench sim`: 4 lanes, 10 others, 40 s
  c.lanes_count = 4;
  c.duration = 40;
  c.vehicles_count = 10;
  c.observation.vehicles_count = 10;
  c.observation.features = {Feature::kX, Feature::kY, Feature::kVx, Feature::kVy};
  return c;
}

void BM_Step(benchmark::State& state, const char* preset) {
  HighwayEnv env(bench_config(preset));
  std::mt19937_64 rng(0);
  env.reset(0);
  for (auto _ : state) {
    const StepResult& r = env.step(static_cast<int>(rng() % kNumActions));
    if (r.terminated || r.truncated) env.reset();
    benchmark::DoNotOptimize(r.reward);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK_CAPTURE(BM_Step, highway_v0, "highway-v0");
BENCHMARK_CAPTURE(BM_Step, highway_fast_v0, "highway-fast-v0");

void BM_Reset(benchmark::State& state) {
  HighwayEnv env(bench_config("highway-v0"));
  uint64_t seed = 0;
  for (auto _ : state) benchmark::DoNotOptimize(env.reset(seed++).data());
}
BENCHMARK(BM_Reset);

void BM_Snapshot(benchmark::State& state) {
  HighwayEnv env(bench_config("highway-v0"));
  env.reset(0);
  for (auto _ : state) {
    EnvState s = env.snapshot();
    benchmark::DoNotOptimize(s.vehicles.data());
  }
}
BENCHMARK(BM_Snapshot);

void BM_Uniform(benchmark::State& state) {
  NumpyGenerator g(0);
  for (auto _ : state) benchmark::DoNotOptimize(g.uniform(0.9, 1.1));
}
BENCHMARK(BM_Uniform);

}  // namespace
