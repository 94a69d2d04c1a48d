// The retrieval memory at 100,000 entries: MMR retrieval (RetrievalOptions' defaults)
// with the 18-value scene embedding (target < 100 us) and with
// 1536-value vectors (target < 1 ms), and batched inserts (target >= 10,000/s).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <random>

#include "memory/memory.h"
#include "scene/embedder.h"

namespace {

using namespace sarad;

constexpr int kEntries = 100000;

std::vector<float> random_unit(std::mt19937_64& rng, int dimension) {
  std::normal_distribution<float> normal;
  std::vector<float> v(static_cast<size_t>(dimension));
  for (float& x : v) x = normal(rng);
  scene::normalise(&v);
  return v;
}

std::vector<memory::Entry> entries(int n, int dimension, std::mt19937_64& rng) {
  std::vector<memory::Entry> out(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    out[static_cast<size_t>(i)].scene_text = "a scene";
    out[static_cast<size_t>(i)].env_step = i;
    out[static_cast<size_t>(i)].embedding = random_unit(rng, dimension);
  }
  return out;
}

// A memory of kEntries random vectors, built once per dimension.
memory::Memory& filled(int dimension) {
  static std::map<int, std::unique_ptr<memory::Memory>> memories;
  auto& m = memories[dimension];
  if (!m) {
    const std::string path = (std::filesystem::temp_directory_path() / ("sarad-memory-bench-" + std::to_string(dimension) + ".sqlite")).string();
    for (const char* suffix : {"", "-wal", "-shm", ".hnsw", ".hnsw.json"}) std::filesystem::remove(path + suffix);
    m = std::make_unique<memory::Memory>(path, "bench", dimension);
    std::mt19937_64 rng(1);
    for (int done = 0; done < kEntries; done += 5000) m->insert(entries(5000, dimension, rng));
  }
  return *m;
}

void Retrieve(benchmark::State& state) {
  const int dimension = static_cast<int>(state.range(0));
  memory::Memory& m = filled(dimension);
  std::mt19937_64 rng(2);
  std::vector<std::vector<float>> queries;
  for (int i = 0; i < 256; ++i) queries.push_back(random_unit(rng, dimension));
  size_t q = 0;
  for (auto _ : state) benchmark::DoNotOptimize(m.retrieve(queries[q++ % queries.size()], {}));
  state.counters["entries"] = static_cast<double>(m.size());
}
BENCHMARK(Retrieve)->Arg(18)->Arg(1536)->Unit(benchmark::kMicrosecond);

void Insert(benchmark::State& state) {
  const std::string path = (std::filesystem::temp_directory_path() / "sarad-memory-bench-insert.sqlite").string();
  std::mt19937_64 rng(3);
  const std::vector<memory::Entry> batch = entries(1000, 18, rng);
  int64_t inserted = 0;
  for (auto _ : state) {
    state.PauseTiming();
    for (const char* suffix : {"", "-wal", "-shm", ".hnsw", ".hnsw.json"}) std::filesystem::remove(path + suffix);
    auto m = std::make_unique<memory::Memory>(path, "bench", 18);
    state.ResumeTiming();
    for (int b = 0; b < 20; ++b) m->insert(batch);  // 20 transactions of 1,000
    inserted += 20000;
    state.PauseTiming();
    m.reset();
    state.ResumeTiming();
  }
  state.counters["inserts_per_s"] = benchmark::Counter(static_cast<double>(inserted), benchmark::Counter::kIsRate);
}
BENCHMARK(Insert)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();

}  // namespace
