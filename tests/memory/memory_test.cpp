// The retrieval memory: MMR, HNSW recall, persistence, crash safety, index
// rebuilds, embedder checks, the write rule, and reflections in decisions.
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "base/error.h"
#include "expert/memory_guidance.h"
#include "scene/embedder.h"
#include "memory/memory.h"
#include "memory/mmr.h"
#include "sim/highway_env.h"
#include "sim/scene.h"
#include "test_util.h"

namespace sarad::memory {
namespace {

using nlohmann::json;
using testing::TempDir;

std::vector<float> random_unit(std::mt19937_64& rng, int dimension) {
  std::normal_distribution<float> normal;
  std::vector<float> v(static_cast<size_t>(dimension));
  for (float& x : v) x = normal(rng);
  scene::normalise(&v);
  return v;
}

Entry entry_with(std::vector<float> embedding, int64_t step, Kind kind = Kind::kExperience) {
  Entry e;
  e.kind = kind;
  e.scene_text = "scene " + std::to_string(step);
  e.action = static_cast<int>(step % 5);
  e.env_step = step;
  e.embedding = std::move(embedding);
  return e;
}

// Writes `n` random scene-v1 entries to a new memory at `path` (every
// `reflection_every`-th a reflection, 0: none) and closes it.
void write_random_memory(const std::string& path, int n, uint64_t seed, int reflection_every = 0) {
  std::mt19937_64 rng(seed);
  Memory m(path, "scene-v1", 18);
  std::vector<Entry> entries;
  for (int i = 0; i < n; ++i) {
    const bool reflection = reflection_every > 0 && i % reflection_every == 0;
    entries.push_back(entry_with(random_unit(rng, 18), i, reflection ? Kind::kReflection : Kind::kExperience));
  }
  m.insert(entries);
}

// LangChain's loop, written plainly: the test oracle of mmr_select.
std::vector<size_t> reference_mmr(const std::vector<float>& q, const std::vector<std::vector<float>>& c, size_t k,
                                  double lambda) {
  const auto cos = [](const std::vector<float>& a, const std::vector<float>& b) {
    double s = 0;
    for (size_t i = 0; i < a.size(); ++i) s += static_cast<double>(a[i]) * b[i];
    return s;
  };
  std::vector<size_t> picked;
  size_t first = 0;
  for (size_t i = 1; i < c.size(); ++i) first = cos(q, c[i]) > cos(q, c[first]) ? i : first;
  picked.push_back(first);
  while (picked.size() < k) {
    double best = -1e300;
    size_t arg = 0;
    for (size_t i = 0; i < c.size(); ++i) {
      if (std::find(picked.begin(), picked.end(), i) != picked.end()) continue;
      double redundancy = -1e300;
      for (size_t p : picked) redundancy = std::max(redundancy, cos(c[i], c[p]));
      const double score = lambda * cos(q, c[i]) - (1 - lambda) * redundancy;
      if (score > best) {
        best = score;
        arg = i;
      }
    }
    picked.push_back(arg);
  }
  return picked;
}

TEST(Mmr, SelectsAsTheBruteForceReference) {
  std::mt19937_64 rng(1);
  for (int trial = 0; trial < 50; ++trial) {
    const std::vector<float> q = random_unit(rng, 16);
    std::vector<std::vector<float>> c;
    std::vector<const float*> pointers;
    for (int i = 0; i < 20; ++i) c.push_back(random_unit(rng, 16));
    for (const auto& v : c) pointers.push_back(v.data());
    for (double lambda : {0.0, 0.5, 1.0})
      EXPECT_EQ(mmr_select(q.data(), pointers, 16, 3, lambda), reference_mmr(q, c, 3, lambda)) << trial;
  }
}

TEST(MemoryStore, HnswMmrRetrievalMatchesExactRetrieval) {
  TempDir dir;
  Memory m(dir.file("m.sqlite"), "test", 18);
  std::mt19937_64 rng(2);
  std::vector<Entry> entries;
  for (int i = 0; i < 3000; ++i) entries.push_back(entry_with(random_unit(rng, 18), i));
  m.insert(entries);
  RetrievalOptions o;
  o.exact_below = 0;
  int same = 0;
  for (int q = 0; q < 200; ++q) {
    const std::vector<float> query = random_unit(rng, 18);
    const auto approximate = m.retrieve(query, o), exact = m.retrieve(query, o, true);
    same += std::equal(approximate.begin(), approximate.end(), exact.begin(), exact.end(),
                       [](const Hit& a, const Hit& b) { return a.id == b.id; });
  }
  EXPECT_GE(same, 190);
}

TEST(MemoryStore, HnswRecallOnTenThousandSceneEmbeddings) {
  sim::HighwayEnv env(sim::make_preset("sarad"));
  auto embedder = scene::make_scene_embedder();
  std::mt19937_64 rng(3);
  std::vector<std::vector<float>> scenes;
  env.reset(0);
  while (scenes.size() < 10200) {
    scenes.push_back(embedder->embed({{&env.config(), &env.state(), ""}}).front());
    const sim::StepResult& r = env.step(static_cast<int>(rng() % sim::kNumActions));
    if (r.terminated || r.truncated) env.reset();
  }
  TempDir dir;
  Memory m(dir.file("scenes.sqlite"), embedder->name(), embedder->dimension());
  std::vector<Entry> entries;
  for (int i = 0; i < 10000; ++i) entries.push_back(entry_with(scenes[static_cast<size_t>(i)], i));
  m.insert(entries);
  double found = 0, wanted = 0;
  for (size_t q = 10000; q < scenes.size(); ++q) {
    const std::vector<Hit> exact = m.nearest(scenes[q], 10, true), approximate = m.nearest(scenes[q], 10, false);
    const double kth = exact.back().similarity - 1e-6;  // ties with the k-th count as found
    for (const Hit& h : approximate) found += h.similarity >= kth;
    wanted += static_cast<double>(exact.size());
  }
  EXPECT_GE(found / wanted, 0.95);
}

TEST(MemoryStore, PersistsAcrossProcesses) {
  TempDir dir;
  const std::string path = dir.file("m.sqlite");
  write_random_memory(path, 100, 4, 10);
  const testing::RunResult stats = testing::run_sarad({"memory", "stats", "--memory", path});
  ASSERT_EQ(stats.exit_code, 0) << stats.err;
  const json s = json::parse(stats.out);
  EXPECT_EQ(s["entries"], 100);
  EXPECT_EQ(s["by_kind"]["reflection"], 10);
  EXPECT_EQ(s["index_rebuilt_on_open"], false);
  const testing::RunResult query = testing::run_sarad({"memory", "query", "--memory", path, "--id", "7"});
  EXPECT_NE(query.out.find("similarity 1.0000"), std::string::npos) << query.out << query.err;
  ASSERT_EQ(testing::run_sarad({"memory", "export", "--memory", path, "--out", dir.file("all.jsonl"), "--embeddings"}).exit_code, 0);
  ASSERT_EQ(testing::run_sarad({"memory", "import", "--memory", dir.file("copy.sqlite"), "--in", dir.file("all.jsonl")}).exit_code, 0);
  Memory copy(dir.file("copy.sqlite"), "scene-v1", 18);
  EXPECT_EQ(copy.size(), 100u);
  EXPECT_EQ(copy.get(7).embedding, Memory(path, "scene-v1", 18).get(7).embedding);
}

TEST(MemoryStore, AKilledWriterLeavesEveryCommittedRow) {
  TempDir dir;
  std::mt19937_64 rng(5);
  const int total = 200000;
  {
    std::ofstream out(dir.file("big.jsonl"));
    for (int i = 0; i < total; ++i) out << entry_to_json(entry_with(random_unit(rng, 18), i), true) << "\n";
  }
  const std::string path = dir.file("m.sqlite");
  const pid_t pid = testing::spawn_sarad({"memory", "import", "--memory", path, "--in", dir.file("big.jsonl")}, dir.path());
  // kill it once a few batches are in (the WAL grows with them)
  for (int i = 0; i < 3000 && !(std::filesystem::exists(path + "-wal") && std::filesystem::file_size(path + "-wal") > 500000); ++i)
    ::usleep(1000);
  ::kill(pid, SIGKILL);
  testing::wait_exit(pid);
  Memory m(path, "scene-v1", 18);
  EXPECT_EQ(m.integrity_check_failures(), 0);
  EXPECT_TRUE(m.index_rebuilt());
  ASSERT_GT(m.size(), 0u);
  EXPECT_TRUE(m.size() % 256 == 0 || m.size() == static_cast<size_t>(total)) << m.size();  // whole batches only
  const std::vector<int64_t> ids = m.ids();
  EXPECT_EQ(m.get(ids.back()).env_step, static_cast<int64_t>(ids.size()) - 1);  // a prefix of the file
  EXPECT_EQ(m.nearest(m.get(ids.back()).embedding, 1, false).front().id, ids.back());
}

TEST(MemoryStore, AMissingOrTruncatedIndexIsRebuilt) {
  TempDir dir;
  const std::string path = dir.file("m.sqlite");
  write_random_memory(path, 500, 6);
  EXPECT_FALSE(Memory(path, "scene-v1", 18).index_rebuilt());
  std::filesystem::remove(path + ".hnsw");
  {
    Memory m(path, "scene-v1", 18);
    EXPECT_TRUE(m.index_rebuilt());
    EXPECT_EQ(m.nearest(m.get(42).embedding, 1, false).front().id, 42);
  }
  std::filesystem::resize_file(path + ".hnsw", std::filesystem::file_size(path + ".hnsw") / 3);
  Memory m(path, "scene-v1", 18);
  EXPECT_TRUE(m.index_rebuilt());
  EXPECT_EQ(m.size(), 500u);
}

// A memory closed before its first entry (a run stopped at start) leaves a
// saved index of 0 elements; it must open and grow past the first resize.
TEST(MemoryStore, AnEmptyMemoryLeftBehindOpensAndGrows) {
  TempDir dir;
  const std::string path = dir.file("m.sqlite");
  { Memory m(path, "scene-v1", 18); }
  ASSERT_TRUE(std::filesystem::exists(path + ".hnsw"));
  std::mt19937_64 rng(8);
  {
    Memory m(path, "scene-v1", 18);
    EXPECT_FALSE(m.index_rebuilt());  // the saved empty index was loaded
    std::vector<Entry> entries;
    for (int i = 0; i < 40; ++i) entries.push_back(entry_with(random_unit(rng, 18), i));
    m.insert(entries);
    EXPECT_EQ(m.nearest(m.get(33).embedding, 1, false).front().id, 33);
  }
  Memory m(path, "scene-v1", 18);
  EXPECT_FALSE(m.index_rebuilt());
  EXPECT_EQ(m.size(), 40u);
  EXPECT_EQ(m.nearest(m.get(7).embedding, 1, false).front().id, 7);
}

TEST(MemoryStore, MixingEmbeddersIsRefused) {
  TempDir dir;
  const std::string path = dir.file("m.sqlite");
  { Memory m(path, "scene-v1", 18); }
  try {
    Memory other(path, "openai:text-embedding-v2", 1536);
    FAIL() << "opened with another embedder";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("never mixes embedders"), std::string::npos) << e.what();
  }
  Memory m(path, "scene-v1", 18);
  EXPECT_THROW(m.insert({entry_with(std::vector<float>(1536, 0.01f), 0)}), InputError);
}

TEST(MemoryInDecisions, AReflectionChangesTheRuleExpertsActionInItsScene) {
  TempDir dir;
  Memory m(dir.file("m.sqlite"), "scene-v1", 18);
  auto embedder = scene::make_scene_embedder();
  expert::MemoryGuidance guidance(m, *embedder, {}, 0.001);
  expert::MemoryGuidedRuleExpert guided({}, guidance);
  expert::RuleExpert rule;
  sim::HighwayEnv env(sim::make_preset("sarad"));
  env.reset(sim::parse_scene(R"({"ego": {"x": 200, "lane": 1, "speed": 25}, "others": [{"x": 260, "lane": 1, "speed": 22}]})", "scene"));
  const expert::DecisionContext here = expert::context_of(env, 0);
  const int usual = rule.decide(here).action;
  EXPECT_EQ(guided.decide(here).action, usual);  // an empty memory changes nothing
  const int corrected = usual == sim::kSlower ? sim::kIdle : sim::kSlower;
  Entry reflection = entry_with(guidance.embed(here), 0, Kind::kReflection);
  reflection.action = corrected;
  m.insert({reflection});
  const expert::Decision d = guided.decide(here);
  EXPECT_EQ(d.action, corrected);
  EXPECT_EQ(d.source, ActionSource::kMemory);
  env.reset(sim::parse_scene(R"({"ego": {"x": 200, "lane": 3, "speed": 30}, "others": [{"x": 215, "lane": 2, "speed": 20}]})", "far"));
  EXPECT_NE(guided.decide(expert::context_of(env, 0)).source, ActionSource::kMemory);
}

TEST(MemoryInTraining, WritesAboutAFifthOfTheCollisionFreeExpertSteps) {
  TempDir dir;
  const testing::RunResult r = testing::run_sarad(
      {"train", "--config", std::string(SARAD_SOURCE) + "/configs/dqn.toml", "--steps", "3000", "--out", dir.file("run"),
       "--set", "exploration=\"expert\"", "--set", "memory.retrieval=\"hnsw-mmr\"", "--set",
       "memory.memory_path=\"" + dir.file("m.sqlite") + "\""});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json memory = json::parse(testing::read_text(dir.file("run/summary.json")))["memory"];
  const double candidates = memory["write_candidates"].get<double>();
  Memory m(dir.file("m.sqlite"), "scene-v1", 18);
  const json stats = json::parse(m.stats_json());
  const double experiences = stats["by_kind"].value("experience", 0.0);
  EXPECT_GT(candidates, 200);
  EXPECT_NEAR(experiences / candidates, 0.2, 0.06);
  EXPECT_EQ(stats["by_kind"].value("reflection", 0), memory["reflections_written"].get<int>());
  EXPECT_EQ(memory["size_at_end"].get<size_t>(), m.size());
  EXPECT_GT(memory["retrievals"].get<int>(), 0);
}

TEST(MemoryInDecisions, TheRulePolicyFollowsAStoredReflectionOnTheSameScene) {
  TempDir dir;
  sim::HighwayEnv env(sim::make_preset("sarad"));
  env.reset(3);  // the ego starts in lane 3, where the rules keep IDLE/FASTER, never SLOWER at once
  auto embedder = scene::make_scene_embedder();
  {
    Memory m(dir.file("m.sqlite"), embedder->name(), embedder->dimension());
    Entry reflection = entry_with(embedder->embed({{&env.config(), &env.state(), ""}}).front(), 0, Kind::kReflection);
    reflection.action = sim::kSlower;
    m.insert({reflection});
  }
  const std::string html = dir.file("replay.html");
  const testing::RunResult r = testing::run_sarad(
      {"render", "--policy", "rule", "--memory", dir.file("m.sqlite"), "--episode-seed", "3", "--out", html});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string page = testing::read_text(html);
  const std::string marker = "id=\"episode\">";
  const size_t data = page.find(marker) + marker.size();
  const json steps = json::parse(page.substr(data, page.find("</script>", data) - data))["steps"];
  EXPECT_EQ(steps[0]["action"], "SLOWER");
  EXPECT_EQ(steps[0]["source"], "memory");
  EXPECT_EQ(steps[1]["source"], "expert") << "the next scene is another one";
  const testing::RunResult e = testing::run_sarad(
      {"eval", "--policy", "rule", "--memory", dir.file("m.sqlite"), "--episodes", "2", "--out", dir.file("eval.json")});
  ASSERT_EQ(e.exit_code, 0) << e.err;
  EXPECT_NE(e.out.find("\"policy\": \"rule+memory\""), std::string::npos) << e.out;
  testing::expect_input_error({"eval", "--policy", "random", "--memory", dir.file("m.sqlite")}, "--memory: only the rule policy");
  testing::expect_input_error({"eval", "--policy", "rule", "--memory", dir.file("none.sqlite")}, "no such file");
}

}  // namespace
}  // namespace sarad::memory
