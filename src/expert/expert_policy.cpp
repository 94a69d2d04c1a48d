#include "expert/expert_policy.h"

#include <chrono>
#include <utility>

namespace sarad::expert {

ExpertPolicy::ExpertPolicy(std::shared_ptr<Expert> expert, std::string source)
    : expert_(std::move(expert)), source_(std::move(source)) {}

policy::Decision ExpertPolicy::decide(const sim::HighwayEnv& env) {
  const auto start = std::chrono::steady_clock::now();
  const Decision d = expert_->decide(context_of(env, 0));
  seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  tally_.add(d);
  if (d.latency_s > 0) latencies_s_.push_back(d.latency_s);
  policy::Decision out;
  out.action = d.action;
  out.source = source_.empty() ? action_source_name(d.source) : source_;
  out.note = d.rationale;
  return out;
}

}  // namespace sarad::expert
