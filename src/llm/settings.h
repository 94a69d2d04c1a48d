// How to reach an OpenAI-compatible server (DashScope, vLLM, Ollama,
// llama.cpp) and how to call it. Read from the [llm] table of a config.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace sarad::llm {

enum class CacheMode { kReadWrite, kReadOnly, kOff };
const char* cache_mode_name(CacheMode mode);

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
  // How the collision model is asked: "chat" (an instruction-tuned or
  // fine-tuned model: system and user messages) or "completions" (a
  // pretrained model: the same text as one prompt ending in "Answer:").
  std::string predictor_endpoint = "chat";
  // Structured answers for decisions and reflections (the action an enum of
  // the available ids): "json_schema" sends OpenAI's response_format
  // {"type": "json_schema", ...} (OpenAI, vLLM, llama.cpp's llama-server);
  // "json_object" sends {"type": "json_object", "schema": ...}
  // (llama-cpp-python's server, which refuses the other); "off": free text, parsed.
  std::string response_format = "off";
  // Where system messages go: "system" sends them as they are; "user" puts
  // their text at the head of the first user message, for models whose chat
  // template has no system role (Gemma: its own template does the same).
  std::string system_role = "system";
};

}  // namespace sarad::llm
