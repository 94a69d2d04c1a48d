// A client for OpenAI-compatible servers: chat completions, completions
// with logprobs and embeddings, with retries, a response cache and up to
// `max_in_flight` requests at once.
//
// Retries (exponential backoff with jitter, Retry-After honoured) cover
// connection errors, timeouts, 5xx/408/409 and throttling 429s; 400, 401,
// 403, 404 and quota errors fail at once. A call that fails for good throws
// llm::Failure; is_fatal(kind) says whether the run should stop.
#pragma once

#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "llm/settings.h"
#include "llm/stats.h"
#include "llm/transport.h"
#include "llm/types.h"

namespace sarad::llm {

class Client {
 public:
  // Throws InputError when the settings are unusable (no model, a bad
  // base_url or extra_body_json, an unset key variable, an unopenable cache).
  explicit Client(Settings settings);
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  // Blocking calls on the caller's thread.
  Completion chat(const ChatRequest& request);
  // `POST /completions` with `logprobs` alternatives per token.
  Completion complete(const std::string& prompt, int max_tokens, int logprobs, const std::string& model = "");
  // `POST /embeddings`, `batch` inputs per request, in input order; each
  // vector has `dimensions` entries when given (checked).
  std::vector<std::vector<float>> embed(const std::vector<std::string>& inputs, std::optional<int> dimensions,
                                        int batch, const std::string& model = "");

  // chat() on the client's pool: up to max_in_flight run at once. The
  // future holds the completion or the Failure.
  std::future<Completion> submit(ChatRequest request);

  const Settings& settings() const { return settings_; }
  StatsSnapshot stats() const { return stats_.snapshot(); }

 private:
  struct Pool;
  // Sends `body` (retrying) or serves it from the cache and hands the
  // answer's body to `read`, which throws Failure(kBadResponse) on a body
  // that is not the API's answer. Only bodies `read` accepted are cached; a
  // cached body it rejects is dropped (counted) and fetched again.
  void post_json(Transport& transport, const std::string& endpoint, const std::string& body,
                 const std::function<void(const std::string&)>& read, bool* cached, double* latency);
  Completion chat_on(Transport& transport, const ChatRequest& request);

  Settings settings_;
  std::string path_prefix_;  // base_url's path, e.g. "/v1"
  std::string cache_server_;  // base_url without its port (BaseUrl::cache_identity)
  std::unique_ptr<Transport> own_transport_;  // for the blocking calls
  std::mutex own_transport_mutex_;
  std::unique_ptr<class ResponseCache> cache_;
  Stats stats_;
  std::unique_ptr<Pool> pool_;
};

}  // namespace sarad::llm
