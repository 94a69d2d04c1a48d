// A loopback server speaking the OpenAI protocol, for tests and benchmarks:
// the one test double at the network edge. Replies come from a script (in
// order), then from a responder function; every request is recorded.
#pragma once

#include <atomic>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

namespace sarad::testing {

struct StubReply {
  int status = 200;
  std::string body;
  std::string retry_after;  // Retry-After header when not empty
  double delay_s = 0;       // wait before answering
  bool drop = false;        // send the headers, then close without the body
};

// A chat completion body with `text` as the answer.
std::string chat_reply(const std::string& text, const std::string& finish_reason = "stop");
// A chat completion whose first token has these alternatives (logprobs).
std::string chat_reply_with_logprobs(const std::string& token, const std::vector<std::pair<std::string, double>>& top);
// An error body as OpenAI and DashScope send them.
std::string error_reply(const std::string& code, const std::string& message);

class StubServer {
 public:
  using Responder = std::function<StubReply(const std::string& path, const nlohmann::json& request)>;
  StubServer();  // listens on 127.0.0.1, a free port
  ~StubServer();

  std::string base_url() const;  // "http://127.0.0.1:<port>/v1"
  void script(std::vector<StubReply> replies);
  void set_responder(Responder responder);  // after the script; default: IDLE when available

  int requests() const { return requests_.load(); }
  int max_concurrent() const { return max_concurrent_.load(); }
  std::vector<std::string> bodies() const;
  std::vector<std::string> authorizations() const;  // Authorization headers seen

  // The answer of an ideal small model: `Response to user:#### 1` when IDLE
  // is among the prompt's actions, else the first listed action.
  static StubReply idle_driver(const std::string& path, const nlohmann::json& request);

 private:
  void serve(int fd);  // one connection, until the client closes it

  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::atomic<int> requests_{0}, in_flight_{0}, max_concurrent_{0};
};

}  // namespace sarad::testing
