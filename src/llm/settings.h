// How to reach an OpenAI-compatible server (DashScope, vLLM, Ollama,
// llama.cpp) and how to call it. Read from the [llm] table of a config.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "base/key_table.h"

namespace sarad::llm {

enum class CacheMode { kReadWrite, kReadOnly, kOff };
inline const Names<CacheMode>& cache_mode_names() {
  static const Names<CacheMode> names = {{"read-write", CacheMode::kReadWrite}, {"read-only", CacheMode::kReadOnly}, {"off", CacheMode::kOff}};
  return names;
}
const char* cache_mode_name(CacheMode mode);

// How the collision model is asked: kChat (an instruction-tuned or
// fine-tuned model: system and user messages) or kCompletions (a pretrained
// model: the same text as one prompt ending in "Answer:").
enum class PredictorEndpoint { kChat, kCompletions };
inline const Names<PredictorEndpoint>& predictor_endpoint_names() {
  static const Names<PredictorEndpoint> names = {{"chat", PredictorEndpoint::kChat}, {"completions", PredictorEndpoint::kCompletions}};
  return names;
}

// Structured answers for decisions and reflections (the action an enum of
// the available ids): kJsonSchema sends OpenAI's response_format
// {"type": "json_schema", ...} (OpenAI, vLLM, llama.cpp's llama-server);
// kJsonObject sends {"type": "json_object", "schema": ...}
// (llama-cpp-python's server, which refuses the other); kOff: free text, parsed.
enum class ResponseFormat { kOff, kJsonSchema, kJsonObject };
inline const Names<ResponseFormat>& response_format_names() {
  static const Names<ResponseFormat> names = {{"off", ResponseFormat::kOff}, {"json_schema", ResponseFormat::kJsonSchema}, {"json_object", ResponseFormat::kJsonObject}};
  return names;
}
// nlohmann::json writes a ResponseFormat by its config spelling (found by
// argument-dependent lookup).
template <typename Json>
void to_json(Json& j, const ResponseFormat& format) {
  j = name_of(response_format_names(), format);
}

// Where system messages go: kSystem sends them as they are; kUser puts their
// text at the head of the first user message, for models whose chat template
// has no system role (Gemma: its own template does the same).
enum class SystemRole { kSystem, kUser };
inline const Names<SystemRole>& system_role_names() {
  static const Names<SystemRole> names = {{"system", SystemRole::kSystem}, {"user", SystemRole::kUser}};
  return names;
}

struct Settings {
  std::string base_url = "http://127.0.0.1:11434/v1";  // up to and including the API version
  std::string model;
  // The name of the environment variable that holds the API key ("" = send
  // none). The key itself is read when a connection opens and is never
  // logged, echoed or written anywhere.
  std::string api_key_env;
  double temperature = 0;
  int max_tokens = 512;             // per answer (a decision's)
  int reflection_max_tokens = 1024;  // per collision reflection (corrected action and lesson)
  std::optional<int64_t> seed;
  std::string extra_body_json = "{}";  // merged into every request body, e.g. {"enable_thinking": false}
  double connect_timeout_s = 5;
  double read_timeout_s = 30;
  int max_retries = 3;                 // further attempts after the first
  double backoff_initial_s = 0.5;      // doubles per retry, with jitter, up to backoff_max_s
  double backoff_max_s = 8;
  int max_in_flight = 4;               // requests at once (persistent connections)
  CacheMode cache_mode = CacheMode::kReadWrite;
  std::string cache_path = "llm-cache.sqlite";  // relative paths are taken from the working directory
  bool decision_log = true;            // write decisions.jsonl in LLM runs
  std::string predictor_model;         // the yes/no collision model (safety's `llm` predictor), "" = none
  PredictorEndpoint predictor_endpoint = PredictorEndpoint::kChat;
  ResponseFormat response_format = ResponseFormat::kOff;
  SystemRole system_role = SystemRole::kSystem;
};

// The settings' [llm] keys. A resume may change where and how patiently the
// server is reached (a local server restarted on another port) and the
// decision log, nothing the agent learns from (the model and every sampling
// key stay fixed).
inline const KeyTable<Settings>& settings_keys() {
  using L = Settings;
  static const KeyTable<L> keys = {
      resumable(text_key<L>("base_url", [](auto& s) -> auto& { return s.base_url; }, {}, "'http://127.0.0.1:8000/v1'", "the server up to /v1")),
      text_key<L>("model", [](auto& s) -> auto& { return s.model; }, {}, "'qwen-plus'", "the model name"),
      resumable(text_key<L>("api_key_env", [](auto& s) -> auto& { return s.api_key_env; }, {}, "'DASHSCOPE_API_KEY'",
                            "the *name* of the variable holding the key; the key is never logged or written (an api_key key is refused)")),
      real_key<L>("temperature", [](auto& s) -> auto& { return s.temperature; }, Range::kAny, "0.7", "sampling temperature"),
      whole_key<L>("max_tokens", [](auto& s) -> auto& { return s.max_tokens; }, 1, 1 << 20, "256", "tokens per decision's answer"),
      whole_key<L>("reflection_max_tokens", [](auto& s) -> auto& { return s.reflection_max_tokens; }, 1, 1 << 20, "512", "tokens per collision reflection"),
      whole_key<L>("seed", [](auto& s) -> auto& { return s.seed; }, 0, kKeyMaxSteps, "7", "sampling seed sent with every request; unset: none"),
      {"extra_body", TableKind{}, [](const L& s) -> KeyValue { return s.extra_body_json; },
       [](L& s, const KeyValue& v) { s.extra_body_json = std::get<std::string>(v); }, "{ enable_thinking = false }",
       "fields merged into every request body"},
      resumable(real_key<L>("connect_timeout_s", [](auto& s) -> auto& { return s.connect_timeout_s; }, Range::kPositive, "2.0", "per attempt [s]")),
      resumable(real_key<L>("read_timeout_s", [](auto& s) -> auto& { return s.read_timeout_s; }, Range::kPositive, "60.0", "per attempt, a decision's deadline [s]")),
      resumable(whole_key<L>("max_retries", [](auto& s) -> auto& { return s.max_retries; }, 0, 20, "5", "retries of connection errors, timeouts, 5xx/408/409 and throttling 429s")),
      resumable(real_key<L>("backoff_initial_s", [](auto& s) -> auto& { return s.backoff_initial_s; }, Range::kPositive, "1.0",
                            "first retry delay, doubling with jitter [s]; Retry-After honoured")),
      resumable(real_key<L>("backoff_max_s", [](auto& s) -> auto& { return s.backoff_max_s; }, Range::kPositive, "16.0", "longest retry delay [s]")),
      resumable(whole_key<L>("max_in_flight", [](auto& s) -> auto& { return s.max_in_flight; }, 1, 256, "8", "requests at once, each on its own persistent connection")),
      named_key<L>("cache", [](auto& s) -> auto& { return s.cache_mode; }, cache_mode_names(), "'read-only'",
                   "SQLite response cache of answers that parsed: \"read-write\", \"read-only\" (a miss is a failure) or \"off\""),
      text_key<L>("cache_path", [](auto& s) -> auto& { return s.cache_path; }, {}, "'cache.sqlite'", "the cache file, keyed by SHA-256 of (base_url, endpoint, body)"),
      resumable(flag_key<L>("decision_log", [](auto& s) -> auto& { return s.decision_log; },
                            "decisions.jsonl: per decision step, env, action, source, parse mode, fallback reason, re-ask, prompt hash, latency")),
      text_key<L>("predictor_model", [](auto& s) -> auto& { return s.predictor_model; }, {}, "'collision-lora'", "the yes/no collision model of the llm predictor"),
      named_key<L>("predictor_endpoint", [](auto& s) -> auto& { return s.predictor_endpoint; }, predictor_endpoint_names(), "'completions'",
                   "how the llm predictor asks: \"chat\" (system and user messages) or \"completions\" (one prompt ending in \"Answer:\", for pretrained models)"),
      named_key<L>("response_format", [](auto& s) -> auto& { return s.response_format; }, response_format_names(), "'json_schema'",
                   "structured answers, the action an enum of the available ids: \"json_schema\" (OpenAI, vLLM), \"json_object\" (llama-cpp-python); \"off\": free text, parsed"),
      named_key<L>("system_role", [](auto& s) -> auto& { return s.system_role; }, system_role_names(), "'user'",
                   "\"system\": system messages as they are; \"user\": at the head of the first user message (models without a system role, e.g. Gemma)"),
  };
  return keys;
}

}  // namespace sarad::llm
