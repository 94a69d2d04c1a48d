#include "llm/client.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <deque>
#include <nlohmann/json.hpp>
#include <random>
#include <thread>

#include "base/error.h"
#include "llm/cache.h"
#include "llm/url.h"

namespace sarad::llm {

using nlohmann::json;

const char* cache_mode_name(CacheMode mode) { return name_of(cache_mode_names(), mode); }

const char* failure_kind_name(FailureKind kind) {
  switch (kind) {
    case FailureKind::kConnection: return "connection";
    case FailureKind::kTimeout: return "timeout";
    case FailureKind::kServerError: return "server_error";
    case FailureKind::kRateLimited: return "rate_limited";
    case FailureKind::kBadRequest: return "bad_request";
    case FailureKind::kAuth: return "auth";
    case FailureKind::kNotFound: return "not_found";
    case FailureKind::kQuota: return "quota";
    case FailureKind::kBadResponse: return "bad_response";
    case FailureKind::kCacheMiss: return "cache_miss";
  }
  return "?";
}

bool is_fatal(FailureKind kind) {
  return kind == FailureKind::kAuth || kind == FailureKind::kNotFound || kind == FailureKind::kQuota;
}

bool is_retryable(FailureKind kind) {
  return kind == FailureKind::kConnection || kind == FailureKind::kTimeout || kind == FailureKind::kServerError ||
         kind == FailureKind::kRateLimited;
}

BaseUrl parse_base_url(const std::string& url) {
  const size_t scheme_end = url.find("://");
  const std::string scheme = scheme_end == std::string::npos ? "" : url.substr(0, scheme_end);
  if (scheme != "http" && scheme != "https")
    throw InputError("base_url \"" + url + "\": expected http://host[:port][/path] or https://...");
  const size_t host_start = scheme_end + 3;
  const size_t path_start = url.find('/', host_start);
  BaseUrl out;
  out.origin = url.substr(0, path_start);
  if (out.origin.size() == host_start) throw InputError("base_url \"" + url + "\": no host");
  out.path = path_start == std::string::npos ? "" : url.substr(path_start);
  while (!out.path.empty() && out.path.back() == '/') out.path.pop_back();
  // the host ends at a port's colon; an IPv6 literal's colons are inside [...]
  const size_t bracket = out.origin.rfind(']');
  const size_t colon = out.origin.rfind(':');
  const bool has_port = colon > host_start && colon != std::string::npos && (bracket == std::string::npos || colon > bracket);
  out.cache_identity = (has_port ? out.origin.substr(0, colon) : out.origin) + out.path;
  return out;
}

namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// The server's own words about an error: error.message, message, or the body.
std::string server_message(const std::string& body) {
  try {
    const json j = json::parse(body);
    if (j.contains("error")) {
      const json& e = j["error"];
      if (e.is_object() && e.contains("message") && e["message"].is_string()) return e["message"].get<std::string>();
      if (e.is_string()) return e.get<std::string>();
    }
    if (j.contains("message") && j["message"].is_string()) return j["message"].get<std::string>();
  } catch (const json::exception&) {
  }
  return body.substr(0, 200);
}

FailureKind classify(int status, const std::string& body) {
  const bool quota = body.find("insufficient_quota") != std::string::npos || body.find("Arrearage") != std::string::npos;
  if (quota) return FailureKind::kQuota;
  if (status == 401 || status == 403) return FailureKind::kAuth;
  if (status == 404) return FailureKind::kNotFound;
  if (status == 429) return FailureKind::kRateLimited;
  if (status == 408 || status == 409 || status >= 500) return FailureKind::kServerError;
  return FailureKind::kBadRequest;
}

// Retry-After in seconds (the delta form; an HTTP date is ignored).
std::optional<double> retry_after_seconds(const std::string& header) {
  if (header.empty()) return std::nullopt;
  char* end = nullptr;
  const double s = std::strtod(header.c_str(), &end);
  if (end == header.c_str() || *end != '\0' || !(s >= 0)) return std::nullopt;
  return std::min(s, 120.0);
}

double backoff_delay(const Settings& s, int attempt) {
  thread_local std::mt19937_64 jitter(std::random_device{}());  // timing only: no result depends on it
  const double base = std::min(s.backoff_max_s, s.backoff_initial_s * std::pow(2.0, attempt));
  return base * std::uniform_real_distribution<double>(0.5, 1.0)(jitter);
}

const json& field(const json& j, const char* key, const std::string& endpoint) {
  if (!j.is_object() || !j.contains(key)) throw Failure(FailureKind::kBadResponse, 200, endpoint + ": answer without \"" + key + "\"");
  return j[key];
}

void read_usage(const json& j, Completion* c);

// Runs `read` on an answer's body; a body that is not the API's answer is
// a kBadResponse failure.
template <typename Read>
void read_body(const std::string& endpoint, const std::string& body, Read read) {
  try {
    read(json::parse(body));
  } catch (const json::exception& e) {
    throw Failure(FailureKind::kBadResponse, 200, endpoint + ": unreadable answer (" + e.what() + ")");
  }
}

// choices[0] of a completion, with its finish reason, the model and the usage read into `c`.
const json& first_choice(const json& j, const std::string& endpoint, const std::string& model, Completion* c) {
  const json& choices = field(j, "choices", endpoint);
  if (!choices.is_array() || choices.empty()) throw Failure(FailureKind::kBadResponse, 200, endpoint + ": no choices");
  const json& choice = choices[0];
  if (choice.contains("finish_reason") && choice["finish_reason"].is_string())
    c->finish_reason = choice["finish_reason"].get<std::string>();
  c->model = j.value("model", model);
  read_usage(j, c);
  return choice;
}

void read_usage(const json& j, Completion* c) {
  if (!j.contains("usage") || !j["usage"].is_object()) return;
  c->prompt_tokens = j["usage"].value("prompt_tokens", int64_t{0});
  c->completion_tokens = j["usage"].value("completion_tokens", int64_t{0});
}

// The messages as the server gets them: SystemRole::kUser moves the system
// messages' text to the head of the first user message (blank-line separated).
json messages_json(const std::vector<Message>& messages, SystemRole system_role) {
  json out = json::array();
  std::string system_text;
  for (const Message& m : messages) {
    if (system_role == SystemRole::kUser && m.role == "system") {
      system_text += m.content + "\n\n";
    } else if (!system_text.empty() && m.role == "user") {
      out.push_back({{"role", "user"}, {"content", system_text + m.content}});
      system_text.clear();
    } else {
      out.push_back({{"role", m.role}, {"content", m.content}});
    }
  }
  if (!system_text.empty()) out.push_back({{"role", "user"}, {"content", system_text.substr(0, system_text.size() - 2)}});
  return out;
}

}  // namespace

// Worker threads, each with its own persistent connection, taking chat
// requests from one queue.
struct Client::Pool {
  Pool(Client* client, int threads) {
    for (int i = 0; i < threads; ++i) {
      workers.emplace_back([this, client, transport = make_http_transport(client->settings_)]() mutable {
        for (;;) {
          std::packaged_task<Completion(Transport&)> task;
          {
            std::unique_lock<std::mutex> lock(mutex);
            ready.wait(lock, [&] { return stop || !queue.empty(); });
            if (queue.empty()) return;
            task = std::move(queue.front());
            queue.pop_front();
          }
          task(*transport);
        }
      });
    }
  }
  ~Pool() {
    {
      std::lock_guard<std::mutex> lock(mutex);
      stop = true;
    }
    ready.notify_all();
    for (auto& w : workers) w.join();
  }
  std::future<Completion> push(std::packaged_task<Completion(Transport&)> task) {
    std::future<Completion> f = task.get_future();
    {
      std::lock_guard<std::mutex> lock(mutex);
      queue.push_back(std::move(task));
    }
    ready.notify_one();
    return f;
  }

  std::mutex mutex;
  std::condition_variable ready;
  std::deque<std::packaged_task<Completion(Transport&)>> queue;
  bool stop = false;
  std::vector<std::thread> workers;
};

Client::Client(Settings settings) : settings_(std::move(settings)) {
  if (settings_.model.empty()) throw InputError("[llm] model: not set (e.g. model = \"qwen-plus\")");
  const BaseUrl url = parse_base_url(settings_.base_url);
  path_prefix_ = url.path;
  cache_server_ = url.cache_identity;
  try {
    if (!json::parse(settings_.extra_body_json).is_object()) throw json::other_error::create(0, "not an object", nullptr);
  } catch (const json::exception&) {
    throw InputError("[llm] extra_body: expected a table of body fields");
  }
  if (!settings_.api_key_env.empty()) {
    const char* key = std::getenv(settings_.api_key_env.c_str());
    if (key == nullptr || *key == '\0')
      throw InputError("[llm] api_key_env: the environment variable " + settings_.api_key_env + " is not set");
  }
  if (settings_.cache_mode != CacheMode::kOff) cache_ = std::make_unique<ResponseCache>(settings_.cache_path);
  own_transport_ = make_http_transport(settings_);
  pool_ = std::make_unique<Pool>(this, std::max(1, settings_.max_in_flight));
}

Client::~Client() = default;  // the pool joins its workers first (declared last)

void Client::post_json(Transport& transport, const std::string& endpoint, const std::string& body,
                       const std::function<void(const std::string&)>& read, bool* cached, double* latency) {
  const double start = now_s();
  *cached = false;
  std::string key;
  if (cache_) {
    key = ResponseCache::key(cache_server_, endpoint, body);
    if (std::optional<std::string> hit = cache_->get(key)) {
      try {
        read(*hit);
        stats_.record_cache_hit();
        *cached = true;
        *latency = now_s() - start;
        return;
      } catch (const Failure& f) {
        if (f.kind() != FailureKind::kBadResponse) throw;
        stats_.record_cache_drop();  // written by an older sarad or damaged: ask again
        if (settings_.cache_mode == CacheMode::kReadWrite) cache_->erase(key);
      }
    }
    if (settings_.cache_mode == CacheMode::kReadOnly) {
      stats_.record_failure(FailureKind::kCacheMiss);
      throw Failure(FailureKind::kCacheMiss, 0, endpoint + ": not in the read-only cache " + settings_.cache_path);
    }
  }
  const std::string path = path_prefix_ + endpoint;
  for (int attempt = 0;; ++attempt) {
    const HttpResponse r = transport.post(path, body);
    stats_.record_request(attempt > 0);
    FailureKind kind;
    std::string message;
    if (r.error != HttpResponse::Error::kNone) {
      kind = r.error == HttpResponse::Error::kTimeout ? FailureKind::kTimeout : FailureKind::kConnection;
      message = r.error_text;
    } else if (r.status == 200) {
      try {
        read(r.body);  // a malformed answer throws here, before the cache sees it
      } catch (const Failure& f) {
        stats_.record_failure(f.kind());
        throw;
      }
      if (cache_) cache_->put(key, r.body);
      *latency = now_s() - start;
      return;
    } else {
      kind = classify(r.status, r.body);
      message = "HTTP " + std::to_string(r.status) + ": " + server_message(r.body);
    }
    if (!is_retryable(kind) || attempt >= settings_.max_retries) {
      stats_.record_failure(kind);
      std::string what = settings_.base_url + endpoint + ": " + message;
      if (attempt > 0) what += " (after " + std::to_string(attempt + 1) + " attempts)";
      throw Failure(kind, r.status, what);
    }
    const std::optional<double> wait = retry_after_seconds(r.retry_after);
    std::this_thread::sleep_for(std::chrono::duration<double>(wait ? *wait : backoff_delay(settings_, attempt)));
  }
}

Completion Client::chat_on(Transport& transport, const ChatRequest& request) {
  json body = json::parse(settings_.extra_body_json);
  body["model"] = request.model.empty() ? settings_.model : request.model;
  body["messages"] = messages_json(request.messages, settings_.system_role);
  body["temperature"] = settings_.temperature;
  body["max_tokens"] = request.max_tokens.value_or(settings_.max_tokens);
  body["stream"] = false;
  if (settings_.seed) body["seed"] = *settings_.seed;
  if (!request.response_schema.empty()) {
    const json schema = json::parse(request.response_schema);
    body["response_format"] =
        settings_.response_format == ResponseFormat::kJsonObject
            ? json{{"type", "json_object"}, {"schema", schema}}  // llama-cpp-python's server
            : json{{"type", "json_schema"}, {"json_schema", {{"name", request.response_schema_name}, {"strict", true}, {"schema", schema}}}};
  }
  if (request.top_logprobs > 0) {
    body["logprobs"] = true;
    body["top_logprobs"] = request.top_logprobs;
  }
  const std::string endpoint = "/chat/completions";
  Completion c;
  post_json(transport, endpoint, body.dump(), [&](const std::string& text) {
    Completion parsed;
    read_body(endpoint, text, [&](const json& j) {
      const json& choice = first_choice(j, endpoint, settings_.model, &parsed);
      const json& message = field(choice, "message", endpoint);
      if (message.contains("content") && message["content"].is_string()) parsed.text = message["content"].get<std::string>();
      if (choice.contains("logprobs") && choice["logprobs"].is_object() && choice["logprobs"].contains("content") &&
          choice["logprobs"]["content"].is_array()) {
        for (const json& t : choice["logprobs"]["content"]) {
          TokenLogprobs tl{t.value("token", ""), t.value("logprob", 0.0), {}};
          if (t.contains("top_logprobs") && t["top_logprobs"].is_array())
            for (const json& alt : t["top_logprobs"]) tl.top.emplace_back(alt.value("token", ""), alt.value("logprob", 0.0));
          parsed.logprobs.push_back(std::move(tl));
        }
      }
    });
    c = std::move(parsed);
  }, &c.cached, &c.latency_s);
  if (!c.cached) stats_.record_answer(c);
  return c;
}

Completion Client::chat(const ChatRequest& request) {
  std::lock_guard<std::mutex> lock(own_transport_mutex_);
  return chat_on(*own_transport_, request);
}

std::future<Completion> Client::submit(ChatRequest request) {
  return pool_->push(std::packaged_task<Completion(Transport&)>(
      [this, request = std::move(request)](Transport& transport) { return chat_on(transport, request); }));
}

Completion Client::complete(const std::string& prompt, int max_tokens, int logprobs, const std::string& model) {
  json body = json::parse(settings_.extra_body_json);
  body["model"] = model.empty() ? settings_.model : model;
  body["prompt"] = prompt;
  body["max_tokens"] = max_tokens;
  body["temperature"] = settings_.temperature;
  if (logprobs > 0) body["logprobs"] = logprobs;
  if (settings_.seed) body["seed"] = *settings_.seed;
  const std::string endpoint = "/completions";
  Completion c;
  std::lock_guard<std::mutex> lock(own_transport_mutex_);
  post_json(*own_transport_, endpoint, body.dump(), [&](const std::string& text) {
    Completion parsed;
    read_body(endpoint, text, [&](const json& j) {
      const json& choice = first_choice(j, endpoint, body["model"].get<std::string>(), &parsed);
      parsed.text = choice.value("text", "");
      // legacy layout: tokens[], token_logprobs[], top_logprobs[{token: logprob}]
      if (choice.contains("logprobs") && choice["logprobs"].is_object()) {
        const json& lp = choice["logprobs"];
        const json tokens = lp.value("tokens", json::array());
        const json token_lp = lp.value("token_logprobs", json::array());
        const json tops = lp.value("top_logprobs", json::array());
        for (size_t i = 0; i < tops.size(); ++i) {
          TokenLogprobs tl;
          if (i < tokens.size() && tokens[i].is_string()) tl.token = tokens[i].get<std::string>();
          if (i < token_lp.size() && token_lp[i].is_number()) tl.logprob = token_lp[i].get<double>();
          if (tops[i].is_object())
            for (const auto& [token, value] : tops[i].items()) tl.top.emplace_back(token, value.get<double>());
          parsed.logprobs.push_back(std::move(tl));
        }
      }
    });
    c = std::move(parsed);
  }, &c.cached, &c.latency_s);
  if (!c.cached) stats_.record_answer(c);
  return c;
}

std::vector<std::vector<float>> Client::embed(const std::vector<std::string>& inputs, std::optional<int> dimensions,
                                              int batch, const std::string& model) {
  const std::string endpoint = "/embeddings";
  std::vector<std::vector<float>> out;
  out.reserve(inputs.size());
  batch = std::max(1, batch);
  std::lock_guard<std::mutex> lock(own_transport_mutex_);
  for (size_t first = 0; first < inputs.size(); first += static_cast<size_t>(batch)) {
    const size_t n = std::min(inputs.size() - first, static_cast<size_t>(batch));
    json body = {{"model", model.empty() ? settings_.model : model},
                 {"input", std::vector<std::string>(inputs.begin() + static_cast<std::ptrdiff_t>(first),
                                                    inputs.begin() + static_cast<std::ptrdiff_t>(first + n))},
                 {"encoding_format", "float"}};
    if (dimensions) body["dimensions"] = *dimensions;
    bool cached = false;
    double latency = 0;
    std::vector<std::vector<float>> part;
    post_json(*own_transport_, endpoint, body.dump(), [&](const std::string& text) {
      part.assign(n, {});
      read_body(endpoint, text, [&](const json& j) {
        const json& data = field(j, "data", endpoint);
        if (!data.is_array() || data.size() != n)
          throw Failure(FailureKind::kBadResponse, 200, endpoint + ": expected " + std::to_string(n) + " embeddings");
        for (const json& d : data) {
          const size_t index = d.value("index", size_t{0});
          if (index >= n || !part[index].empty()) throw Failure(FailureKind::kBadResponse, 200, endpoint + ": bad index");
          part[index] = d.at("embedding").get<std::vector<float>>();
          if (dimensions && static_cast<int>(part[index].size()) != *dimensions)
            throw Failure(FailureKind::kBadResponse, 200,
                          endpoint + ": embedding of " + std::to_string(part[index].size()) + " values, expected " +
                              std::to_string(*dimensions));
        }
      });
    }, &cached, &latency);
    for (auto& v : part) out.push_back(std::move(v));
  }
  return out;
}

}  // namespace sarad::llm
