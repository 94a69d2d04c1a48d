#include "memory/memory.h"

#include <sqlite3.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <unordered_map>

#include "base/error.h"
#include "base/sqlite_error.h"
#include "base/files.h"
#include "memory/hnsw_index.h"
#include "memory/mmr.h"

namespace sarad::memory {
namespace {

using nlohmann::json;

constexpr int kSchemaVersion = 1;

const char* const kSchema = R"sql(
CREATE TABLE IF NOT EXISTS schema_version (version INTEGER NOT NULL);
CREATE TABLE IF NOT EXISTS settings (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS runs (id TEXT PRIMARY KEY);
CREATE TABLE IF NOT EXISTS experiences (
  id INTEGER PRIMARY KEY,
  kind TEXT NOT NULL CHECK (kind IN ('experience', 'reflection', 'seed')),
  scene_text TEXT NOT NULL,
  observation BLOB,
  action INTEGER NOT NULL,
  reward REAL NOT NULL,
  collision INTEGER NOT NULL,
  lesson TEXT NOT NULL,
  question TEXT NOT NULL,
  answer TEXT NOT NULL,
  embedder TEXT NOT NULL,
  dimension INTEGER NOT NULL,
  embedding BLOB NOT NULL,
  run_id TEXT REFERENCES runs(id),
  env_step INTEGER NOT NULL,
  committed_step INTEGER NOT NULL,
  created REAL NOT NULL);
CREATE INDEX IF NOT EXISTS experiences_by_run ON experiences (run_id, committed_step);
)sql";

uint64_t fnv1a(const std::string& bytes) {
  uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : bytes) h = (h ^ c) * 1099511628211ULL;
  return h;
}

// A prepared statement, finalised on scope exit.
class Statement {
 public:
  Statement(sqlite3* db, const char* sql, const std::string& path) : db_(db) {
    const int rc = sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr);
    if (rc != SQLITE_OK) throw_sqlite_error(rc, path + ": not a usable memory (" + sqlite3_errmsg(db) + ")");
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  sqlite3_stmt* get() { return stmt_; }
  void bind(int i, const std::string& s) { sqlite3_bind_text(stmt_, i, s.data(), static_cast<int>(s.size()), SQLITE_TRANSIENT); }
  void bind(int i, int64_t v) { sqlite3_bind_int64(stmt_, i, v); }
  void bind(int i, double v) { sqlite3_bind_double(stmt_, i, v); }
  void bind(int i, const std::vector<float>& v) {
    sqlite3_bind_blob(stmt_, i, v.data(), static_cast<int>(v.size() * sizeof(float)), SQLITE_TRANSIENT);
  }
  bool step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw_sqlite_error(rc, std::string("memory: ") + sqlite3_errmsg(db_));
  }
  std::string text(int i) {
    const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, i));
    return p ? std::string(p, static_cast<size_t>(sqlite3_column_bytes(stmt_, i))) : "";
  }
  std::vector<float> floats(int i) {
    const auto* p = static_cast<const float*>(sqlite3_column_blob(stmt_, i));
    const size_t n = static_cast<size_t>(sqlite3_column_bytes(stmt_, i)) / sizeof(float);
    return p ? std::vector<float>(p, p + n) : std::vector<float>{};
  }
  int64_t integer(int i) { return sqlite3_column_int64(stmt_, i); }
  double real(int i) { return sqlite3_column_double(stmt_, i); }

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace

const char* kind_name(Kind k) {
  switch (k) {
    case Kind::kExperience: return "experience";
    case Kind::kReflection: return "reflection";
    case Kind::kSeed: return "seed";
  }
  return "?";
}

Kind parse_kind(const std::string& text) {
  if (text == "experience") return Kind::kExperience;
  if (text == "reflection") return Kind::kReflection;
  if (text == "seed") return Kind::kSeed;
  throw InputError("memory entry kind \"" + text + "\": expected experience, reflection or seed");
}

std::string entry_to_json(const Entry& e, bool with_embedding) {
  json j = {{"id", e.id},           {"kind", kind_name(e.kind)}, {"scene_text", e.scene_text},
            {"observation", e.observation}, {"action", e.action}, {"reward", e.reward},
            {"collision", e.collision}, {"lesson", e.lesson},   {"question", e.question},
            {"answer", e.answer},   {"run_id", e.run_id},       {"env_step", e.env_step},
            {"committed_step", e.committed_step}, {"created", e.created}};
  if (with_embedding) j["embedding"] = e.embedding;
  return j.dump();
}

Entry entry_from_json(const std::string& line) {
  try {
    const json j = json::parse(line);
    Entry e;
    e.id = j.value("id", int64_t{0});
    e.kind = parse_kind(j.at("kind").get<std::string>());
    e.scene_text = j.value("scene_text", "");
    e.observation = j.value("observation", std::vector<float>{});
    e.action = j.at("action").get<int>();
    if (e.action < 0 || e.action > 4) throw InputError("action " + std::to_string(e.action) + " out of range");
    e.reward = j.value("reward", 0.0);
    e.collision = j.value("collision", false);
    e.lesson = j.value("lesson", "");
    e.question = j.value("question", "");
    e.answer = j.value("answer", "");
    e.run_id = j.value("run_id", "");
    e.env_step = j.value("env_step", int64_t{0});
    e.committed_step = j.value("committed_step", int64_t{0});
    e.created = j.value("created", 0.0);
    e.embedding = j.value("embedding", std::vector<float>{});
    return e;
  } catch (const json::exception& e) {
    throw InputError(std::string("memory entry: ") + e.what());
  }
}

struct Memory::Impl {
  std::string path, embedder;
  int dimension = 0;
  sqlite3* db = nullptr;
  std::unique_ptr<HnswIndex> index;
  std::unordered_map<int64_t, bool> usable;  // may serve as an example
  size_t unusable = 0;
  std::vector<int64_t> reflections;
  bool dirty = false, rebuilt = false;

  void exec(const char* sql) { sqlite_exec(db, sql, path); }
  std::string index_path() const { return path + ".hnsw"; }
  std::string meta_path() const { return path + ".hnsw.json"; }
  std::pair<int64_t, int64_t> count_and_max() {
    Statement s(db, "SELECT COUNT(*), COALESCE(MAX(id), 0) FROM experiences", path);
    s.step();
    return {s.integer(0), s.integer(1)};
  }
  void note(int64_t id, Kind kind, bool collision) {
    usable[id] = kind != Kind::kExperience || !collision;
    unusable += !usable[id];
    if (kind == Kind::kReflection) reflections.push_back(id);
  }
  void load_flags() {
    usable.clear();
    unusable = 0;
    reflections.clear();
    Statement s(db, "SELECT id, kind, collision FROM experiences ORDER BY id", path);
    while (s.step()) note(s.integer(0), parse_kind(s.text(1)), s.integer(2) != 0);
  }
  // The saved index when it matches SQLite exactly, else nullptr.
  std::unique_ptr<HnswIndex> saved_index() {
    if (!std::filesystem::exists(index_path()) || !std::filesystem::exists(meta_path())) return nullptr;
    try {
      const json meta = json::parse(read_file(meta_path()));
      const auto [count, max_id] = count_and_max();
      if (meta.at("rows") != count || meta.at("max_id") != max_id || meta.at("embedder") != embedder ||
          meta.at("dimension") != dimension || meta.at("checksum") != fnv1a(read_file(index_path())))
        return nullptr;
      return HnswIndex::load(index_path(), dimension);
    } catch (const std::exception&) {
      return nullptr;
    }
  }
};

Memory::Memory(const std::string& path, const std::string& embedder, int dimension) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.path = path;
  m.embedder = embedder;
  m.dimension = dimension;
  const int opened = sqlite3_open_v2(path.c_str(), &m.db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr);
  if (opened != SQLITE_OK) {
    const std::string what = m.db ? sqlite3_errmsg(m.db) : "out of memory";
    sqlite3_close(m.db);
    m.db = nullptr;
    throw_sqlite_error(opened, path + ": cannot open the memory (" + what + ")");
  }
  sqlite3_busy_timeout(m.db, 10000);
  try {
    m.exec("PRAGMA journal_mode=WAL");
    m.exec("PRAGMA foreign_keys=ON");
    m.exec("BEGIN IMMEDIATE");
    m.exec(kSchema);
    {
      Statement v(m.db, "SELECT version FROM schema_version", path);
      if (!v.step()) {
        m.exec(("INSERT INTO schema_version VALUES (" + std::to_string(kSchemaVersion) + ")").c_str());
      } else if (v.integer(0) != kSchemaVersion) {
        throw InputError(path + ": memory schema version " + std::to_string(v.integer(0)) + ", this sarad reads " +
                         std::to_string(kSchemaVersion));
      }
    }
    std::map<std::string, std::string> settings;
    {
      Statement s(m.db, "SELECT key, value FROM settings", path);
      while (s.step()) settings[s.text(0)] = s.text(1);
    }
    if (settings.empty()) {
      Statement put(m.db, "INSERT INTO settings VALUES ('embedder', ?1), ('dimension', ?2)", path);
      put.bind(1, embedder);
      put.bind(2, std::to_string(dimension));
      put.step();
    } else if (settings["embedder"] != embedder || settings["dimension"] != std::to_string(dimension)) {
      throw InputError(path + ": holds " + settings["embedder"] + " vectors of " + settings["dimension"] +
                       " values; this run embeds with " + embedder + " (" + std::to_string(dimension) +
                       "); one memory never mixes embedders: use another memory_path");
    }
    m.exec("COMMIT");
    m.load_flags();
    m.index = m.saved_index();
    if (!m.index) rebuild_index();
  } catch (...) {
    sqlite3_exec(m.db, "ROLLBACK", nullptr, nullptr, nullptr);
    sqlite3_close(m.db);
    m.db = nullptr;
    throw;
  }
}

Memory::~Memory() {
  if (!impl_ || !impl_->db) return;
  try {
    if (impl_->dirty) save_index();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sarad: warning: %s: the index was not saved (%s); it is rebuilt on the next open\n",
                 impl_->path.c_str(), e.what());
  }
  sqlite3_close(impl_->db);
}

std::pair<std::string, int> Memory::embedder_of(const std::string& path) {
  if (!std::filesystem::exists(path)) throw InputError(path + ": no such memory");
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    sqlite3_close(db);
    throw InputError(path + ": cannot open the memory");
  }
  std::map<std::string, std::string> settings;
  try {
    Statement s(db, "SELECT key, value FROM settings", path);
    while (s.step()) settings[s.text(0)] = s.text(1);
  } catch (...) {
    sqlite3_close(db);
    throw;
  }
  sqlite3_close(db);
  if (!settings.count("embedder") || !settings.count("dimension")) throw InputError(path + ": not a sarad memory");
  return {settings["embedder"], std::stoi(settings["dimension"])};
}

const std::string& Memory::path() const { return impl_->path; }
size_t Memory::size() const { return impl_->usable.size(); }
bool Memory::index_rebuilt() const { return impl_->rebuilt; }

std::vector<int64_t> Memory::insert(const std::vector<Entry>& entries) {
  Impl& m = *impl_;
  for (const Entry& e : entries) {
    if (static_cast<int>(e.embedding.size()) != m.dimension)
      throw InputError(m.path + ": an embedding of " + std::to_string(e.embedding.size()) + " values, the memory holds " +
                       std::to_string(m.dimension));
  }
  std::vector<int64_t> ids;
  try {
    m.exec("BEGIN IMMEDIATE");
    Statement run(m.db, "INSERT OR IGNORE INTO runs (id) VALUES (?1)", m.path);
    Statement put(m.db,
                  "INSERT INTO experiences (kind, scene_text, observation, action, reward, collision, lesson, question, "
                  "answer, embedder, dimension, embedding, run_id, env_step, committed_step, created) "
                  "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16)",
                  m.path);
    for (const Entry& e : entries) {
      if (!e.run_id.empty()) {
        sqlite3_reset(run.get());
        run.bind(1, e.run_id);
        run.step();
      }
      sqlite3_reset(put.get());
      put.bind(1, std::string(kind_name(e.kind)));
      put.bind(2, e.scene_text);
      put.bind(3, e.observation);
      put.bind(4, static_cast<int64_t>(e.action));
      put.bind(5, e.reward);
      put.bind(6, static_cast<int64_t>(e.collision));
      put.bind(7, e.lesson);
      put.bind(8, e.question);
      put.bind(9, e.answer);
      put.bind(10, m.embedder);
      put.bind(11, static_cast<int64_t>(m.dimension));
      put.bind(12, e.embedding);
      if (e.run_id.empty()) {
        sqlite3_bind_null(put.get(), 13);
      } else {
        put.bind(13, e.run_id);
      }
      put.bind(14, e.env_step);
      put.bind(15, e.committed_step);
      put.bind(16, e.created > 0 ? e.created : unix_now());
      put.step();
      ids.push_back(sqlite3_last_insert_rowid(m.db));
    }
    m.exec("COMMIT");
  } catch (...) {
    sqlite3_exec(m.db, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
  for (size_t i = 0; i < entries.size(); ++i) {
    m.index->add(ids[i], entries[i].embedding.data());
    m.note(ids[i], entries[i].kind, entries[i].collision);
  }
  m.dirty = true;
  return ids;
}

int64_t Memory::erase_after(const std::string& run_id, int64_t step) {
  Impl& m = *impl_;
  Statement s(m.db, "DELETE FROM experiences WHERE run_id = ?1 AND committed_step > ?2", m.path);
  s.bind(1, run_id);
  s.bind(2, step);
  s.step();
  const int64_t n = sqlite3_changes(m.db);
  if (n > 0) {
    m.load_flags();
    rebuild_index();
  }
  return n;
}

std::vector<Hit> Memory::nearest(const std::vector<float>& query, size_t k, bool exact) const {
  const Impl& m = *impl_;
  const Neighbours found = exact ? m.index->exact(query.data(), k) : m.index->search(query.data(), k, std::max<size_t>(k, 64));
  std::vector<Hit> out;
  for (const auto& [id, similarity] : found) out.push_back({id, similarity});
  return out;
}

std::vector<Hit> Memory::retrieve(const std::vector<float>& query, const RetrievalOptions& o, bool exact) const {
  const Impl& m = *impl_;
  if (static_cast<int>(query.size()) != m.dimension) throw InputError(m.path + ": a query of another dimension");
  const bool brute = exact || m.usable.size() < o.exact_below;
  // over-fetch while some entries may not serve as examples, then keep the
  // usable ones (hnswlib 0.6.2 has no filters)
  const size_t want = static_cast<size_t>(o.fetch_k) * (m.unusable > 0 ? 4 : 1);
  std::vector<Hit> candidates;
  for (const Hit& h : nearest(query, want, brute)) {
    if (m.usable.at(h.id)) candidates.push_back(h);
    if (candidates.size() == static_cast<size_t>(o.fetch_k)) break;
  }
  std::vector<const float*> vectors;
  for (const Hit& h : candidates) vectors.push_back(m.index->vector(h.id));
  std::vector<Hit> out;
  for (size_t i : mmr_select(query.data(), vectors, m.dimension, static_cast<size_t>(o.k), o.lambda)) out.push_back(candidates[i]);
  return out;
}

std::optional<Hit> Memory::nearest_reflection(const std::vector<float>& query) const {
  const Impl& m = *impl_;
  std::optional<Hit> best;
  for (int64_t id : m.reflections) {
    const float* v = m.index->vector(id);
    double dot = 0;
    for (int d = 0; d < m.dimension; ++d) dot += static_cast<double>(query[static_cast<size_t>(d)]) * v[d];
    if (!best || dot > best->similarity) best = Hit{id, dot};
  }
  return best;
}

Entry Memory::get(int64_t id) const {
  const Impl& m = *impl_;
  Statement s(m.db,
              "SELECT id, kind, scene_text, observation, action, reward, collision, lesson, question, answer, "
              "COALESCE(run_id, ''), env_step, created, embedding, committed_step FROM experiences WHERE id = ?1",
              m.path);
  s.bind(1, id);
  if (!s.step()) throw InputError(m.path + ": no entry " + std::to_string(id));
  Entry e;
  e.id = s.integer(0);
  e.kind = parse_kind(s.text(1));
  e.scene_text = s.text(2);
  e.observation = s.floats(3);
  e.action = static_cast<int>(s.integer(4));
  e.reward = s.real(5);
  e.collision = s.integer(6) != 0;
  e.lesson = s.text(7);
  e.question = s.text(8);
  e.answer = s.text(9);
  e.run_id = s.text(10);
  e.env_step = s.integer(11);
  e.created = s.real(12);
  e.embedding = s.floats(13);
  e.committed_step = s.integer(14);
  return e;
}

std::vector<int64_t> Memory::ids() const {
  Statement s(impl_->db, "SELECT id FROM experiences ORDER BY id", impl_->path);
  std::vector<int64_t> out;
  while (s.step()) out.push_back(s.integer(0));
  return out;
}

std::string Memory::stats_json() const {
  const Impl& m = *impl_;
  json by_kind = json::object(), by_action = json::object();
  {
    Statement s(m.db, "SELECT kind, COUNT(*) FROM experiences GROUP BY kind", m.path);
    while (s.step()) by_kind[s.text(0)] = s.integer(1);
  }
  {
    Statement s(m.db, "SELECT action, COUNT(*) FROM experiences GROUP BY action", m.path);
    while (s.step()) by_action[std::to_string(s.integer(0))] = s.integer(1);
  }
  return json{{"path", m.path},           {"entries", m.usable.size()},   {"by_kind", by_kind},
              {"by_action", by_action},   {"embedder", m.embedder},       {"dimension", m.dimension},
              {"index_entries", m.index->size()}, {"index_rebuilt_on_open", m.rebuilt}}
      .dump(2);
}

void Memory::rebuild_index() {
  Impl& m = *impl_;
  const auto [count, max_id] = m.count_and_max();
  auto index = std::make_unique<HnswIndex>(m.dimension, static_cast<size_t>(count) + 16);
  Statement s(m.db, "SELECT id, embedding FROM experiences ORDER BY id", m.path);
  while (s.step()) {
    const std::vector<float> v = s.floats(1);
    if (static_cast<int>(v.size()) != m.dimension) throw InputError(m.path + ": an embedding of another dimension");
    index->add(s.integer(0), v.data());
  }
  m.index = std::move(index);
  m.rebuilt = true;
  m.dirty = true;
}

void Memory::save_index() {
  Impl& m = *impl_;
  const std::string temp = m.index_path() + ".tmp." + std::to_string(::getpid());
  m.index->save(temp);
  const std::string bytes = read_file(temp);
  std::filesystem::rename(temp, m.index_path());
  const auto [count, max_id] = m.count_and_max();
  write_file_atomic(m.meta_path(), json{{"rows", count}, {"max_id", max_id}, {"embedder", m.embedder},
                                        {"dimension", m.dimension}, {"checksum", fnv1a(bytes)}}
                                       .dump() + "\n");
  m.dirty = false;
}

int Memory::integrity_check_failures() const {
  Statement s(impl_->db, "PRAGMA integrity_check", impl_->path);
  int failures = 0;
  while (s.step()) failures += s.text(0) != "ok";
  return failures;
}

}  // namespace sarad::memory
