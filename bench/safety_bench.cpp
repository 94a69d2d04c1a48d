// Collision-predictor inference per (state, action) on one core: the
// features alone, GBDT+LR (native tree walk; target <= 20 us) and the
// neural predictor, on a model fitted at start-up on a small dataset.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "safety/dataset.h"
#include "safety/fit.h"
#include "safety/predictor.h"
#include "train/policy_registry.h"

namespace {

using namespace sarad;

// The collision dataset's behaviour (train/policy_registry.h).
policy::Factory mixed_policy() {
  train::PolicyOptions o;
  o.policy = "mixed";
  sim::EnvConfig unused;
  return train::policy_factory(o, &unused);
}

// Fitted once: a 2,000 + 2,000 dataset, GBDT+LR with the default 200 trees.
struct Fixture {
  Fixture() : config(sim::make_preset("sarad")), env(config) {
    safety::CollectOptions o;
    o.per_class = 2000;
    const safety::Dataset d = safety::collect(config, o, mixed_policy());
    const std::string dir = std::filesystem::temp_directory_path() / "sarad-safety-bench";
    std::filesystem::create_directories(dir);
    for (const safety::PredictorKind kind : {safety::PredictorKind::kGbdtLr, safety::PredictorKind::kNeural}) {
      safety::FitOptions fit;
      fit.kind = kind;
      fit.neural.epochs = 3;
      const std::string path = dir + "/" + safety::predictor_kind_name(kind) + ".bin";
      safety::fit_predictor(d, fit, path, {});
      models.push_back(safety::load_predictor(path, config));
    }
    std::filesystem::remove_all(dir);
    env.reset(7);
    for (int i = 0; i < 5; ++i) env.step(sim::kIdle);
  }
  sim::EnvConfig config;
  sim::HighwayEnv env;
  std::vector<std::unique_ptr<safety::Predictor>> models;
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

void Features(benchmark::State& state) {
  Fixture& f = fixture();
  std::vector<float> x(static_cast<size_t>(safety::feature_count(f.config)));
  const safety::Situation s = safety::situation_of(f.env);
  for (auto _ : state) {
    safety::features(s, sim::kFaster, x.data());
    benchmark::DoNotOptimize(x.data());
  }
}
BENCHMARK(Features);

void Risk(benchmark::State& state) {
  Fixture& f = fixture();
  safety::Predictor& model = *f.models[static_cast<size_t>(state.range(0))];
  state.SetLabel(safety::predictor_kind_name(model.kind()));
  const safety::Situation s = safety::situation_of(f.env);
  int action = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(model.risk(s, action));
    action = (action + 1) % sim::kNumActions;
  }
}
BENCHMARK(Risk)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace
