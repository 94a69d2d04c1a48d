#include "llm/cache.h"

#include <openssl/evp.h>
#include <sqlite3.h>

#include <mutex>

#include "base/error.h"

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

struct ResponseCache::Impl {
  sqlite3* db = nullptr;
  std::mutex mutex;  // one connection, used by the client's workers in turn
  std::string path;

  void exec(const char* sql) {
    char* error = nullptr;
    if (sqlite3_exec(db, sql, nullptr, nullptr, &error) != SQLITE_OK) {
      const std::string what = error ? error : "unknown error";
      sqlite3_free(error);
      throw InputError(path + ": not a usable LLM cache (" + what + ")");
    }
  }
};

ResponseCache::ResponseCache(const std::string& path) : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  if (sqlite3_open_v2(path.c_str(), &impl_->db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
                      nullptr) != SQLITE_OK) {
    const std::string what = impl_->db ? sqlite3_errmsg(impl_->db) : "out of memory";
    sqlite3_close(impl_->db);
    impl_->db = nullptr;
    throw InputError(path + ": cannot open the LLM cache (" + what + ")");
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

std::string ResponseCache::key(const std::string& base_url, const std::string& endpoint, const std::string& body) {
  return sha256_hex(base_url + "\n" + endpoint + "\n" + body);
}

std::optional<std::string> ResponseCache::get(const std::string& key) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  sqlite3_stmt* stmt = nullptr;
  sqlite3_prepare_v2(impl_->db, "SELECT response FROM responses WHERE key = ?", -1, &stmt, nullptr);
  sqlite3_bind_text(stmt, 1, key.c_str(), static_cast<int>(key.size()), SQLITE_TRANSIENT);
  std::optional<std::string> out;
  if (sqlite3_step(stmt) == SQLITE_ROW) {
    out = std::string(reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0)),
                      static_cast<size_t>(sqlite3_column_bytes(stmt, 0)));
  }
  sqlite3_finalize(stmt);
  return out;
}

void ResponseCache::put(const std::string& key, const std::string& response) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  sqlite3_stmt* stmt = nullptr;
  sqlite3_prepare_v2(impl_->db, "INSERT OR REPLACE INTO responses (key, response) VALUES (?, ?)", -1, &stmt, nullptr);
  sqlite3_bind_text(stmt, 1, key.c_str(), static_cast<int>(key.size()), SQLITE_TRANSIENT);
  sqlite3_bind_text(stmt, 2, response.c_str(), static_cast<int>(response.size()), SQLITE_TRANSIENT);
  const int rc = sqlite3_step(stmt);
  sqlite3_finalize(stmt);
  if (rc != SQLITE_DONE) throw InputError(impl_->path + ": cannot write the LLM cache (" + sqlite3_errmsg(impl_->db) + ")");
}

}  // namespace sarad::llm
