// sarad memory stats|query|export|import|rebuild: look into and maintain a
// retrieval memory.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>

#include "apps/sarad/commands.h"
#include "base/error.h"
#include "base/files.h"
#include "scene/scene_text.h"
#include "scene/embedder.h"
#include "memory/memory.h"
#include "sim/highway_env.h"
#include "sim/scene.h"

namespace sarad::cli {
namespace {

struct MemoryOptions {
  std::string memory;
  std::string scene;     // query: a scene file
  int64_t id = -1;       // query: a row id
  memory::RetrievalOptions retrieval;  // --k, --fetch-k, --lambda
  std::string out, in;   // export / import
  bool embeddings = false;
  std::string env = "sarad";
};

// Opens an existing memory with the embedder it was written with.
std::unique_ptr<memory::Memory> open_existing(const std::string& path) {
  if (path.empty()) throw InputError("--memory: required (a memory file, e.g. memory.sqlite)");
  const auto [embedder, dimension] = memory::Memory::embedder_of(path);
  return std::make_unique<memory::Memory>(path, embedder, dimension);
}

void run_stats(const MemoryOptions& o) { std::printf("%s\n", open_existing(o.memory)->stats_json().c_str()); }

void run_query(const MemoryOptions& o) {
  auto m = open_existing(o.memory);
  std::vector<float> query;
  if (o.id >= 0) {
    query = m->get(o.id).embedding;
  } else if (!o.scene.empty()) {
    const auto [embedder_name, dimension] = memory::Memory::embedder_of(o.memory);
    if (embedder_name != scene::make_scene_embedder()->name())
      throw InputError("--scene: the memory holds " + embedder_name + " vectors; query it by --id");
    sim::HighwayEnv env(sim::make_preset(o.env));
    env.reset(sim::load_scene(o.scene));
    query = scene::make_scene_embedder()->embed({{&env.config(), &env.state(), ""}}).front();
  } else {
    throw InputError("query: give --scene FILE or --id N");
  }
  for (const memory::Hit& hit : m->retrieve(query, o.retrieval)) {
    const memory::Entry e = m->get(hit.id);
    const std::string first_line = e.scene_text.substr(0, e.scene_text.find('\n'));
    std::printf("%lld  similarity %.4f  %s  action %s%s\n    %s\n", static_cast<long long>(e.id), hit.similarity,
                memory::kind_name(e.kind), sim::action_name(e.action),
                e.lesson.empty() ? "" : ("  lesson: " + e.lesson).c_str(), first_line.c_str());
  }
}

void run_export(const MemoryOptions& o) {
  if (o.out.empty()) throw InputError("export: --out FILE.jsonl required");
  auto m = open_existing(o.memory);
  std::string text;
  for (int64_t id : m->ids()) text += memory::entry_to_json(m->get(id), o.embeddings) + "\n";
  write_file_atomic(o.out, text);
  std::printf("exported %zu entries to %s\n", m->size(), o.out.c_str());
}

void run_import(const MemoryOptions& o) {
  if (o.in.empty()) throw InputError("import: --in FILE.jsonl required");
  std::ifstream in(o.in);
  if (!in) throw InputError(o.in + ": cannot read");
  std::unique_ptr<memory::Memory> m;
  std::vector<memory::Entry> batch;
  int64_t line_number = 0, imported = 0;
  const auto flush = [&] {
    if (batch.empty()) return;
    m->insert(batch);
    imported += static_cast<int64_t>(batch.size());
    batch.clear();
  };
  for (std::string line; std::getline(in, line);) {
    ++line_number;
    if (line.empty()) continue;
    memory::Entry e;
    try {
      e = memory::entry_from_json(line);
    } catch (const InputError& error) {
      throw InputError(o.in + ":" + std::to_string(line_number) + ": " + error.what());
    }
    if (e.embedding.empty())
      throw InputError(o.in + ":" + std::to_string(line_number) + ": no embedding (export with --embeddings)");
    if (!m) {
      // a new memory takes the scene embedder's name when the size matches
      const int dimension = static_cast<int>(e.embedding.size());
      const std::string name = std::filesystem::exists(o.memory) ? memory::Memory::embedder_of(o.memory).first
                               : dimension == scene::make_scene_embedder()->dimension() ? scene::make_scene_embedder()->name()
                                                                                          : "imported";
      m = std::make_unique<memory::Memory>(o.memory, name, dimension);
    }
    batch.push_back(std::move(e));
    if (batch.size() == 256) flush();
  }
  flush();
  std::printf("imported %lld entries into %s\n", static_cast<long long>(imported), o.memory.c_str());
}

void run_rebuild(const MemoryOptions& o) {
  auto m = open_existing(o.memory);
  m->rebuild_index();
  m->save_index();
  std::printf("rebuilt the index of %s: %zu entries\n", o.memory.c_str(), m->size());
}

}  // namespace

void register_memory_command(CLI::App& app) {
  auto o = std::make_shared<MemoryOptions>();
  CLI::App* cmd = app.add_subcommand("memory", "Inspect and maintain a retrieval memory");
  cmd->require_subcommand(1);
  cmd->add_option("--memory", o->memory, "Memory file (SQLite)");
  const auto sub = [&](const char* name, const char* help, void (*run)(const MemoryOptions&)) {
    CLI::App* c = cmd->add_subcommand(name, help);
    c->add_option("--memory", o->memory, "Memory file (SQLite)");
    c->callback([o, run] { run(*o); });
    return c;
  };
  sub("stats", "Counts by kind and action, embedder, index", run_stats);
  CLI::App* query = sub("query", "The k memories MMR retrieves for a scene file or a row id", run_query);
  query->add_option("--scene", o->scene, "Scene file (sarad sim --dump-scene writes one)");
  query->add_option("--id", o->id, "Row id whose embedding is the query");
  query->add_option("--k", o->retrieval.k, "Results")->capture_default_str();
  query->add_option("--fetch-k", o->retrieval.fetch_k, "HNSW candidates")->capture_default_str();
  query->add_option("--lambda", o->retrieval.lambda, "MMR trade-off (1: relevance only)")->capture_default_str();
  query->add_option("--env", o->env, "Env preset of the scene")->capture_default_str();
  CLI::App* out = sub("export", "Write every entry as JSON lines", run_export);
  out->add_option("--out", o->out, "JSONL file");
  out->add_flag("--embeddings", o->embeddings, "Include the embeddings (needed to import them)");
  CLI::App* in = sub("import", "Add the entries of a JSONL export (with embeddings), 256 per transaction", run_import);
  in->add_option("--in", o->in, "JSONL file");
  sub("rebuild", "Rebuild the HNSW index from SQLite", run_rebuild);
}

}  // namespace sarad::cli
