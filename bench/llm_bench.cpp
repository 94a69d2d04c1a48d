// The LLM expert's throughput against the loopback OpenAI server.
//
// ExpertPhase/N: N envs decide by the LLM at every step (one batched call
// per round) with a server that takes 200 ms per answer; env_steps_per_s
// should reach 0.8 x N / 0.2 s. ClientCall: one chat call to a server that
// answers at once, i.e. the client's own cost per call (JSON, HTTP, pool).
#include <benchmark/benchmark.h>

#include "expert/llm_expert.h"
#include "llm/client.h"
#include "sim/highway_env.h"
#include "support/openai_stub.h"

namespace {

using namespace sarad;

constexpr double kServerLatency = 0.2;  // [s]

llm::Settings stub_settings(const testing::StubServer& server, int in_flight) {
  llm::Settings s;
  s.base_url = server.base_url();
  s.model = "stub-model";
  s.cache_mode = llm::CacheMode::kOff;
  s.max_in_flight = in_flight;
  return s;
}

void ExpertPhase(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  testing::StubServer server;
  server.set_responder([](const std::string& path, const nlohmann::json& request) {
    testing::StubReply r = testing::StubServer::idle_driver(path, request);
    r.delay_s = kServerLatency;
    return r;
  });
  llm::Client client(stub_settings(server, 16));
  expert::LlmExpert llm_expert(client, {});
  std::vector<std::unique_ptr<sim::HighwayEnv>> envs;
  for (int i = 0; i < n; ++i) {
    envs.push_back(std::make_unique<sim::HighwayEnv>(sim::make_preset("sarad")));
    envs.back()->reset(static_cast<uint64_t>(i));
  }
  int64_t steps = 0;
  for (auto _ : state) {
    std::vector<expert::DecisionContext> contexts;
    for (auto& env : envs) contexts.push_back(expert::context_of(*env, steps));
    const std::vector<expert::Decision> decisions = llm_expert.decide_batch(contexts);
    for (int i = 0; i < n; ++i) {
      const sim::StepResult& r = envs[i]->step(decisions[i].action);
      if (r.terminated || r.truncated) envs[i]->reset();
    }
    steps += n;
  }
  state.counters["env_steps_per_s"] = benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
  state.counters["target_steps_per_s"] = 0.8 * n / kServerLatency;
}
BENCHMARK(ExpertPhase)->Arg(1)->Arg(4)->Arg(16)->Iterations(10)->UseRealTime()->Unit(benchmark::kMillisecond);

void ClientCall(benchmark::State& state) {
  testing::StubServer server;
  llm::Client client(stub_settings(server, 1));
  const llm::ChatRequest request{{{"system", "You are a driving assistant."}, {"user", "Action_id: 1"}}, std::nullopt, 0};
  for (auto _ : state) benchmark::DoNotOptimize(client.chat(request));
}
BENCHMARK(ClientCall)->UseRealTime()->Unit(benchmark::kMicrosecond);

}  // namespace
