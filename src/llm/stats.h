// What a client did: calls, cache hits, failures by kind, latency, tokens.
#pragma once

#include <array>
#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include "llm/types.h"

namespace sarad::llm {

struct StatsSnapshot {
  int64_t calls = 0;        // logical calls (cache hits included)
  int64_t cache_hits = 0;
  int64_t cache_dropped = 0;  // cached answers that no longer parsed: dropped and fetched again
  int64_t requests = 0;     // HTTP requests sent (retries included)
  int64_t retries = 0;
  std::array<int64_t, kNumFailureKinds> failures{};  // calls that failed for good, by kind
  int64_t prompt_tokens = 0, completion_tokens = 0;
  double latency_p50_s = 0, latency_p95_s = 0, latency_max_s = 0;  // answered network calls
  int64_t failed_calls() const;
  std::string to_json() const;  // a JSON object (failures by kind name)
};

// Thread-safe counters.
class Stats {
 public:
  void record_cache_hit();
  void record_cache_drop();
  void record_request(bool retry);
  void record_answer(const Completion& c);
  void record_failure(FailureKind kind);
  StatsSnapshot snapshot() const;

 private:
  mutable std::mutex mutex_;
  StatsSnapshot counts_;
  std::vector<double> latencies_;
};

}  // namespace sarad::llm
