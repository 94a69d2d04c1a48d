// A persistent response cache in SQLite: the answer to a request body sent
// to a server, keyed by a SHA-256 of (server, endpoint, body), the server
// being its base_url without the port (BaseUrl::cache_identity). The body
// holds the model, the messages (the prompt as rendered from its versioned
// template and scene text) and every sampling parameter, so a rerun at
// temperature 0 is served without a single call, and a prompt that reads
// differently is a different key. Several processes may share
// one file (WAL mode; writers wait for each other).
#pragma once

#include <memory>
#include <optional>
#include <string>

namespace sarad::llm {

class ResponseCache {
 public:
  // Opens or creates `path`. Throws InputError naming the file when it is not
  // a sarad cache, EnvironmentError when the file system or SQLite fails
  // (also from get, put and erase).
  explicit ResponseCache(const std::string& path);
  ~ResponseCache();

  static std::string key(const std::string& server, const std::string& endpoint, const std::string& body);
  std::optional<std::string> get(const std::string& key);
  void put(const std::string& key, const std::string& response);  // replaces; thread-safe
  void erase(const std::string& key);                              // thread-safe

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Lower-case hex SHA-256 of `text`.
std::string sha256_hex(const std::string& text);

}  // namespace sarad::llm
