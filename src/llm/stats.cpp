#include "llm/stats.h"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "base/quantile.h"

namespace sarad::llm {

int64_t StatsSnapshot::failed_calls() const {
  int64_t n = 0;
  for (int64_t f : failures) n += f;
  return n;
}

std::string StatsSnapshot::to_json() const {
  nlohmann::json by_kind = nlohmann::json::object();
  for (int k = 0; k < kNumFailureKinds; ++k) {
    if (failures[k] > 0) by_kind[failure_kind_name(static_cast<FailureKind>(k))] = failures[k];
  }
  return nlohmann::json{{"calls", calls},
                        {"cache_hits", cache_hits},
                        {"cache_dropped", cache_dropped},
                        {"requests", requests},
                        {"retries", retries},
                        {"failed_calls", failed_calls()},
                        {"failures", by_kind},
                        {"prompt_tokens", prompt_tokens},
                        {"completion_tokens", completion_tokens},
                        {"latency_p50_s", latency_p50_s},
                        {"latency_p95_s", latency_p95_s},
                        {"latency_max_s", latency_max_s}}
      .dump();
}

void Stats::record_cache_hit() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++counts_.calls;
  ++counts_.cache_hits;
}

void Stats::record_cache_drop() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++counts_.cache_dropped;
}

void Stats::record_request(bool retry) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++counts_.requests;
  if (retry) ++counts_.retries;
}

void Stats::record_answer(const Completion& c) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++counts_.calls;
  counts_.prompt_tokens += c.prompt_tokens;
  counts_.completion_tokens += c.completion_tokens;
  latencies_.push_back(c.latency_s);
}

void Stats::record_failure(FailureKind kind) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++counts_.calls;
  ++counts_.failures[static_cast<int>(kind)];
}

StatsSnapshot Stats::snapshot() const {
  std::lock_guard<std::mutex> lock(mutex_);
  StatsSnapshot s = counts_;
  s.latency_p50_s = quantile(latencies_, 0.5);
  s.latency_p95_s = quantile(latencies_, 0.95);
  s.latency_max_s = quantile(latencies_, 1.0);
  return s;
}

}  // namespace sarad::llm
