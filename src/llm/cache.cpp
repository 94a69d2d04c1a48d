#include "llm/cache.h"

#include <openssl/evp.h>
#include <sqlite3.h>

#include <mutex>

#include "base/sqlite_error.h"

namespace sarad::llm {

std::string sha256_hex(const std::string& text) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  EVP_Digest(text.data(), text.size(), digest, &length, EVP_sha256(), nullptr);
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (unsigned int i = 0; i < length; ++i) {
    out += hex[digest[i] >> 4];
    out += hex[digest[i] & 15];
  }
  return out;
}

// A prepared statement of the cache, finalised on scope exit; a failure
// names the cache file and the kind of error it is.
class Statement {
 public:
  Statement(sqlite3* db, const char* sql, const std::string& path) : db_(db), path_(path) {
    const int rc = sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr);
    if (rc != SQLITE_OK) throw_sqlite_error(rc, path + ": not a usable LLM cache (" + sqlite3_errmsg(db) + ")");
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  void bind(int i, const std::string& s) { sqlite3_bind_text(stmt_, i, s.data(), static_cast<int>(s.size()), SQLITE_TRANSIENT); }
  // True while rows come; throws on a failed step.
  bool step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw_sqlite_error(rc, path_ + ": LLM cache: " + sqlite3_errmsg(db_));
  }
  std::string text(int i) {
    return std::string(reinterpret_cast<const char*>(sqlite3_column_text(stmt_, i)),
                       static_cast<size_t>(sqlite3_column_bytes(stmt_, i)));
  }

 private:
  sqlite3* db_;
  const std::string& path_;
  sqlite3_stmt* stmt_ = nullptr;
};

struct ResponseCache::Impl {
  sqlite3* db = nullptr;
  std::mutex mutex;  // one connection, used by the client's workers in turn
  std::string path;

  void exec(const char* sql) { sqlite_exec(db, sql, path + ": not a usable LLM cache"); }
};

ResponseCache::ResponseCache(const std::string& path) : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  const int rc = sqlite3_open_v2(path.c_str(), &impl_->db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
                                 nullptr);
  if (rc != SQLITE_OK) {
    const std::string what = impl_->db ? sqlite3_errmsg(impl_->db) : "out of memory";
    sqlite3_close(impl_->db);
    impl_->db = nullptr;
    throw_sqlite_error(rc, path + ": cannot open the LLM cache (" + what + ")");
  }
  sqlite3_busy_timeout(impl_->db, 10000);
  try {
    impl_->exec("PRAGMA journal_mode=WAL");
    impl_->exec(
        "CREATE TABLE IF NOT EXISTS responses (key TEXT PRIMARY KEY, response TEXT NOT NULL, "
        "created REAL NOT NULL DEFAULT (julianday('now')))");
  } catch (...) {
    sqlite3_close(impl_->db);
    impl_->db = nullptr;
    throw;
  }
}

ResponseCache::~ResponseCache() {
  if (impl_ && impl_->db) sqlite3_close(impl_->db);
}

std::string ResponseCache::key(const std::string& server, const std::string& endpoint, const std::string& body) {
  return sha256_hex(server + "\n" + endpoint + "\n" + body);
}

std::optional<std::string> ResponseCache::get(const std::string& key) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  Statement s(impl_->db, "SELECT response FROM responses WHERE key = ?", impl_->path);
  s.bind(1, key);
  if (!s.step()) return std::nullopt;
  return s.text(0);
}

void ResponseCache::put(const std::string& key, const std::string& response) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  Statement s(impl_->db, "INSERT OR REPLACE INTO responses (key, response) VALUES (?, ?)", impl_->path);
  s.bind(1, key);
  s.bind(2, response);
  s.step();
}

void ResponseCache::erase(const std::string& key) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  Statement s(impl_->db, "DELETE FROM responses WHERE key = ?", impl_->path);
  s.bind(1, key);
  s.step();
}

}  // namespace sarad::llm
