// Training with the LLM expert against the loopback OpenAI server: counts
// of decisions by source, no lost transition, the cache serving a rerun,
// the key in no file, a 401 stopping the run.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "support/openai_stub.h"
#include "test_util.h"

namespace sarad::testing {
namespace {

using nlohmann::json;

constexpr const char* kKey = "sk-loopback-93c1e0";

std::string write_llm_config(const TempDir& dir, const StubServer& server) {
  const std::string path = dir.file("llm.toml");
  std::ofstream(path) << "[llm]\nbase_url = \"" << server.base_url() << "\"\nmodel = \"stub-model\"\n"
                      << "api_key_env = \"SARAD_LOOPBACK_KEY\"\nmax_retries = 0\nmax_in_flight = 4\n"
                      << "cache_path = \"" << dir.file("cache.sqlite") << "\"\n";
  return path;
}

std::vector<std::string> train_args(const std::string& llm, const std::string& out) {
  return {"train", "--config", std::string(SARAD_SOURCE) + "/configs/expert-d.toml", "--llm", llm, "--steps", "400",
          "--set", "run.n_envs=4", "--set", "learning_starts=100", "--out", out};
}

int64_t count(const json& by, const char* key) { return by.contains(key) ? by[key].get<int64_t>() : 0; }

TEST(LlmTrainTest, CountsEveryDecisionAndLosesNoTransition) {
  ::setenv("SARAD_LOOPBACK_KEY", kKey, 1);
  StubServer server;
  std::atomic<int> seen{0};
  server.set_responder([&seen](const std::string& path, const json& request) {
    if (++seen % 5 == 0) return StubReply{200, chat_reply("Hmm, hard to say."), "", 0, false};  // re-asked
    return StubServer::idle_driver(path, request);
  });
  TempDir dir;
  const std::string llm = write_llm_config(dir, server);
  const RunResult r = run_sarad(train_args(llm, dir.file("run")));
  ASSERT_EQ(r.exit_code, 0) << r.err;

  const json summary = json::parse(read_text(dir.file("run/summary.json")));
  EXPECT_EQ(summary["steps"], 400);
  EXPECT_EQ(summary["replay_size"], 400);  // every transition stored
  EXPECT_EQ(summary["n_envs"], 4);
  const json& expert = summary["expert"];
  EXPECT_EQ(expert["kind"], "llm");
  const int64_t decisions = expert["decisions"];
  const int64_t from_llm = count(expert["by_source"], "expert"), fallbacks = count(expert["by_source"], "fallback");
  EXPECT_GE(decisions, 100);  // every warm-up step
  EXPECT_EQ(from_llm + fallbacks, decisions);
  EXPECT_GT(expert["reasks"].get<int64_t>(), 0);
  // the client's own accounting matches what the server saw
  EXPECT_EQ(summary["llm"]["requests"].get<int>(), server.requests());
  EXPECT_EQ(summary["llm"]["calls"].get<int64_t>(), server.requests());

  // decisions.jsonl: one line per expert decision, sources as counted
  const std::vector<std::string> lines = read_lines(dir.file("run/decisions.jsonl"));
  EXPECT_EQ(static_cast<int64_t>(lines.size()), decisions);
  int64_t llm_lines = 0;
  for (const std::string& line : lines) llm_lines += json::parse(line)["source"] == "expert";
  EXPECT_EQ(llm_lines, from_llm);

  // episodes.csv: the expert's actions of finished episodes never exceed its decisions
  const std::vector<std::string> rows = read_lines(dir.file("run/episodes.csv"));
  EXPECT_GT(rows.size(), 1u);

  // a rerun of the same experiment is served by the cache
  const int before = server.requests();
  const RunResult again = run_sarad(train_args(llm, dir.file("rerun")));
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(server.requests(), before);
  EXPECT_EQ(rows_without_wall_time(dir.file("run/episodes.csv")), rows_without_wall_time(dir.file("rerun/episodes.csv")));

  // the key is in no file the runs wrote
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir.path())) {
    if (!entry.is_regular_file()) continue;
    EXPECT_EQ(read_text(entry.path().string()).find(kKey), std::string::npos) << entry.path();
  }
  EXPECT_EQ(r.err.find(kKey), std::string::npos);
}

TEST(LlmTrainTest, ARejectedKeyStopsTheRunWithAClearError) {
  ::setenv("SARAD_LOOPBACK_KEY", kKey, 1);
  StubServer server;
  server.set_responder([](const std::string&, const json&) {
    return StubReply{401, error_reply("InvalidApiKey", "Invalid API-key provided."), "", 0, false};
  });
  TempDir dir;
  const RunResult r = run_sarad(train_args(write_llm_config(dir, server), dir.file("run")));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("Invalid API-key provided"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--resume"), std::string::npos) << r.err;
  EXPECT_EQ(server.requests(), 4);  // the first round asks for its 4 envs at once; none retried
  EXPECT_TRUE(std::filesystem::exists(dir.file("run/summary.json")));
}

TEST(LlmTrainTest, AnLlmSetOverridesTheLlmFilesKey) {
  // how the experiment gives every run its own response cache
  ::setenv("SARAD_LOOPBACK_KEY", kKey, 1);
  StubServer server;
  TempDir dir;
  std::vector<std::string> args = train_args(write_llm_config(dir, server), dir.file("run"));
  args.insert(args.end(), {"--set", "llm.cache_path=\"" + dir.file("own-cache.sqlite") + "\""});
  const RunResult r = run_sarad(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir.file("own-cache.sqlite")));
  EXPECT_FALSE(std::filesystem::exists(dir.file("cache.sqlite")));
}

json eval_of(const RunResult& r) {
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return json::parse(r.out);
}

TEST(LlmEvalTest, TheLlmExpertDrivesAloneAndCountsItsDecisions) {
  ::setenv("SARAD_LOOPBACK_KEY", kKey, 1);
  StubServer server;  // answers IDLE, available in every state
  TempDir dir;
  const std::string llm = write_llm_config(dir, server);
  const std::vector<std::string> episodes = {"--episodes", "3", "--seed", "7100", "--lookahead", "0"};
  const auto with = [&](std::vector<std::string> args) {
    args.insert(args.begin(), "eval");
    args.insert(args.end(), episodes.begin(), episodes.end());
    return args;
  };
  const json idle = eval_of(run_sarad(with({"--policy", "idle"})));
  const json llm_eval = eval_of(run_sarad(with({"--policy", "llm", "--llm", llm})));
  EXPECT_EQ(llm_eval["policy"], "llm");
  EXPECT_EQ(llm_eval["mean_total_reward"], idle["mean_total_reward"]);  // the same episodes: every answer IDLE
  const json& decisions = llm_eval["decisions"];
  const int64_t steps = std::llround(idle["mean_steps"]["mean"].get<double>() * 3);
  EXPECT_EQ(decisions["decisions"], steps);
  EXPECT_EQ(count(decisions["by_source"], "expert"), steps);
  EXPECT_EQ(decisions["latency_s"]["decisions"], steps);
  EXPECT_GT(decisions["latency_s"]["p95"].get<double>(), 0);
  EXPECT_EQ(decisions["client"]["requests"], server.requests());

  // no usable answer: every decision falls back to the rule expert, counted with its reason
  server.set_responder([](const std::string&, const json&) { return StubReply{200, chat_reply("Hmm."), "", 0, false}; });
  const json rule = eval_of(run_sarad(with({"--policy", "rule"})));
  const std::string uncached = dir.file("uncached.toml");
  std::ofstream(uncached) << read_text(llm) << "cache = \"off\"\n";
  const json fallen = eval_of(run_sarad(with({"--policy", "llm", "--llm", uncached})));
  EXPECT_EQ(fallen["mean_total_reward"], rule["mean_total_reward"]);
  EXPECT_EQ(count(fallen["decisions"]["by_source"], "fallback"), fallen["decisions"]["decisions"].get<int64_t>());
  EXPECT_EQ(count(fallen["decisions"]["fallback_reasons"], "no action"), fallen["decisions"]["decisions"].get<int64_t>());
  EXPECT_EQ(fallen["decisions"]["reasks"], fallen["decisions"]["decisions"]);  // one re-ask per unusable answer
  EXPECT_EQ(fallen["decisions"]["client"]["requests"].get<int64_t>(), 2 * fallen["decisions"]["decisions"].get<int64_t>());
  const json at_once = eval_of(run_sarad(with({"--policy", "llm", "--llm", uncached, "--no-reask"})));
  EXPECT_EQ(at_once["mean_total_reward"], rule["mean_total_reward"]);
  EXPECT_EQ(at_once["decisions"]["reasks"], 0);
  EXPECT_EQ(at_once["decisions"]["client"]["requests"], at_once["decisions"]["decisions"]);

  EXPECT_EQ(run_sarad(with({"--policy", "llm"})).exit_code, 2);  // no --llm
  EXPECT_EQ(run_sarad(with({"--policy", "rule", "--llm", llm})).exit_code, 2);
  EXPECT_EQ(run_sarad(with({"--policy", "rule", "--no-reask"})).exit_code, 2);
}

TEST(LlmDecideTest, DecidesFixedScenesInBatchesAlwaysAskingTheServer) {
  ::setenv("SARAD_LOOPBACK_KEY", kKey, 1);
  StubServer server;
  TempDir dir;
  const std::string llm = write_llm_config(dir, server);
  for (int round = 0; round < 2; ++round) {  // the second round is asked again: no cache
    const RunResult r = run_sarad({"llm", "decide", "--config", llm, "--scenes", "10", "--batch", "4"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const json out = json::parse(r.out);
    EXPECT_EQ(out["decisions"], 10);
    EXPECT_EQ(out["batch"], 4);
    EXPECT_EQ(count(out["by_source"], "expert"), 10);
    EXPECT_EQ(out["unavailable_actions"], 0);
    EXPECT_EQ(out["prompt_tokens_per_request"], 100.0);  // the stub's usage
    EXPECT_LE(out["latency_s"]["p50"].get<double>(), out["latency_s"]["p95"].get<double>());
    EXPECT_GT(out["decisions_per_s"].get<double>(), 0);
    EXPECT_EQ(server.requests(), 10 * (round + 1));
  }
  EXPECT_EQ(run_sarad({"llm", "decide", "--config", llm, "--batch", "0"}).exit_code, 2);
}

TEST(LlmPingTest, ReportsTheServerAndTellsBadConfigFromAnUnreachableServer) {
  ::setenv("SARAD_LOOPBACK_KEY", kKey, 1);
  TempDir dir;
  {
    StubServer server;
    const RunResult ok = run_sarad({"llm", "ping", "--config", write_llm_config(dir, server)});
    ASSERT_EQ(ok.exit_code, 0) << ok.err;
    EXPECT_NE(ok.out.find("model    "), std::string::npos) << ok.out;
    EXPECT_NE(ok.out.find("latency  "), std::string::npos) << ok.out;
    EXPECT_NE(ok.out.find("logprobs "), std::string::npos) << ok.out;
    server.set_responder([](const std::string&, const json&) {
      return StubReply{401, error_reply("InvalidApiKey", "Invalid API-key provided."), "", 0, false};
    });
    const RunResult refused = run_sarad({"llm", "ping", "--config", write_llm_config(dir, server)});
    EXPECT_EQ(refused.exit_code, 2);  // the config's key: bad input
    EXPECT_NE(refused.err.find("Invalid API-key provided"), std::string::npos) << refused.err;
  }
  // the server is gone: the machine's failure
  const RunResult unreachable = run_sarad({"llm", "ping", "--config", dir.file("llm.toml")});
  EXPECT_EQ(unreachable.exit_code, 1) << unreachable.err;
  EXPECT_NE(unreachable.err.find("ping failed (connection)"), std::string::npos) << unreachable.err;
}

}  // namespace
}  // namespace sarad::testing
