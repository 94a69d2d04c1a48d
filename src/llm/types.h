// The OpenAI-compatible API's messages, requests and answers, and the ways a
// call can fail (spec llm-rag-safety.md s.2).
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace sarad::llm {

struct Message {
  std::string role;  // "system", "user" or "assistant"
  std::string content;
};

struct ChatRequest {
  ChatRequest() = default;
  ChatRequest(std::vector<Message> messages, std::optional<int> max_tokens = std::nullopt, int top_logprobs = 0,
              std::string model = "")
      : messages(std::move(messages)), max_tokens(max_tokens), top_logprobs(top_logprobs), model(std::move(model)) {}
  std::vector<Message> messages;
  std::optional<int> max_tokens;  // unset: the settings' max_tokens
  int top_logprobs = 0;           // > 0: ask for logprobs with this many alternatives
  std::string model;              // "" = the settings' model
  // OpenAI structured output: a JSON schema the answer must follow
  // (response_format {"type": "json_schema", ...}); "" = free text.
  std::string response_schema;
  std::string response_schema_name = "answer";
};

// One generated token and its most likely alternatives (natural-log probabilities).
struct TokenLogprobs {
  std::string token;
  double logprob = 0;
  std::vector<std::pair<std::string, double>> top;
};

struct Completion {
  std::string text;
  std::string finish_reason;  // "stop", "length", ...
  std::string model;          // as the server names it
  int64_t prompt_tokens = 0;
  int64_t completion_tokens = 0;
  std::vector<TokenLogprobs> logprobs;
  bool cached = false;        // served from the response cache
  double latency_s = 0;       // wall time of the call, retries included
};

enum class FailureKind {
  kConnection,   // refused, reset, dropped
  kTimeout,      // connect or read timeout
  kServerError,  // 5xx, 408, 409
  kRateLimited,  // 429 that may pass (throttling)
  kBadRequest,   // 400, 422: this request was refused
  kAuth,         // 401, 403: the key
  kNotFound,     // 404: the model or the endpoint
  kQuota,        // insufficient quota, arrears
  kBadResponse,  // a 200 whose body is not the API's answer
  kCacheMiss,    // cache mode read-only and the answer is not cached
};
inline constexpr int kNumFailureKinds = 10;
const char* failure_kind_name(FailureKind kind);
// Fatal kinds stop a run: retrying or falling back cannot help.
bool is_fatal(FailureKind kind);
// Kinds worth another attempt after a backoff.
bool is_retryable(FailureKind kind);

// A call that failed for good (after its retries). The message names the
// endpoint and the server's own error text, never the API key.
class Failure : public std::runtime_error {
 public:
  Failure(FailureKind kind, int status, const std::string& message)
      : std::runtime_error(message), kind_(kind), status_(status) {}
  FailureKind kind() const { return kind_; }
  int status() const { return status_; }  // HTTP status, 0 without one

 private:
  FailureKind kind_;
  int status_;
};

}  // namespace sarad::llm
