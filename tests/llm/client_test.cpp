// The OpenAI client against the loopback server: answers, retries, errors,
// the cache, the key, concurrency, embeddings and logprobs.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <future>

#include "base/error.h"
#include "base/files.h"
#include "llm/cache.h"
#include "llm/client.h"
#include "llm/logprobs.h"
#include "llm/url.h"
#include "support/openai_stub.h"
#include "test_util.h"

namespace sarad::llm {
namespace {

using testing::StubReply;
using testing::StubServer;
using testing::chat_reply;
using testing::error_reply;

Settings settings_for(const StubServer& server, const std::string& cache_path = "") {
  Settings s;
  s.base_url = server.base_url();
  s.model = "stub-model";
  s.max_retries = 2;
  s.backoff_initial_s = 0.01;
  s.backoff_max_s = 0.02;
  s.read_timeout_s = 5;
  s.cache_mode = cache_path.empty() ? CacheMode::kOff : CacheMode::kReadWrite;
  s.cache_path = cache_path;
  return s;
}

ChatRequest hello() { return {{{"user", "hello"}}, std::nullopt, 0}; }

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

FailureKind failure_of(Client& client) {
  try {
    client.chat(hello());
  } catch (const Failure& f) {
    return f.kind();
  }
  ADD_FAILURE() << "the call succeeded";
  return FailureKind::kBadResponse;
}

TEST(LlmClient, SendsTheRequestAndReadsTheAnswer) {
  StubServer server;
  server.script({{200, chat_reply("Response to user:#### 3"), "", 0, false}});
  Settings s = settings_for(server);
  s.seed = 7;
  s.extra_body_json = R"({"enable_thinking": false})";
  Client client(s);
  const Completion c = client.chat({{{"system", "be brief"}, {"user", "hello"}}, 64, 0});
  EXPECT_EQ(c.text, "Response to user:#### 3");
  EXPECT_EQ(c.finish_reason, "stop");
  EXPECT_EQ(c.prompt_tokens, 100);
  const nlohmann::json body = nlohmann::json::parse(server.bodies().at(0));
  EXPECT_EQ(body["model"], "stub-model");
  EXPECT_EQ(body["messages"].size(), 2u);
  EXPECT_EQ(body["max_tokens"], 64);
  EXPECT_EQ(body["temperature"], 0.0);
  EXPECT_EQ(body["seed"], 7);
  EXPECT_EQ(body["enable_thinking"], false);
  const StatsSnapshot st = client.stats();
  EXPECT_EQ(st.calls, 1);
  EXPECT_EQ(st.requests, 1);
  EXPECT_EQ(st.completion_tokens, 10);
}

TEST(LlmClient, SystemRoleUserPutsTheSystemTextAtTheHeadOfTheFirstUserMessage) {
  StubServer server;
  server.script({{200, chat_reply("1"), "", 0, false}, {200, chat_reply("2"), "", 0, false}});
  Settings s = settings_for(server);
  s.system_role = SystemRole::kUser;
  Client client(s);
  client.chat({{{"system", "be brief"}, {"user", "hello"}, {"assistant", "hi"}, {"user", "again"}}, 8, 0});
  client.chat({{{"system", "only a system message"}}, 8, 0});
  const nlohmann::json first = nlohmann::json::parse(server.bodies().at(0))["messages"];
  ASSERT_EQ(first.size(), 3u);
  EXPECT_EQ(first[0]["role"], "user");
  EXPECT_EQ(first[0]["content"], "be brief\n\nhello");
  EXPECT_EQ(first[1]["role"], "assistant");
  EXPECT_EQ(first[2]["content"], "again");
  const nlohmann::json second = nlohmann::json::parse(server.bodies().at(1))["messages"];
  ASSERT_EQ(second.size(), 1u);
  EXPECT_EQ(second[0]["role"], "user");
  EXPECT_EQ(second[0]["content"], "only a system message");
}

TEST(LlmClient, HonoursRetryAfterOn429) {
  StubServer server;
  server.script({{429, error_reply("Throttling", "Requests rate limit exceeded"), "0.4", 0, false},
                 {200, chat_reply("ok"), "", 0, false}});
  Client client(settings_for(server));
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(client.chat(hello()).text, "ok");
  EXPECT_GE(seconds_since(start), 0.38);
  EXPECT_EQ(server.requests(), 2);
  EXPECT_EQ(client.stats().retries, 1);
}

TEST(LlmClient, RetriesAServerErrorThenSucceeds) {
  StubServer server;
  server.script({{500, error_reply("InternalError", "boom"), "", 0, false}, {200, chat_reply("ok"), "", 0, false}});
  Client client(settings_for(server));
  EXPECT_EQ(client.chat(hello()).text, "ok");
  EXPECT_EQ(server.requests(), 2);
}

TEST(LlmClient, GivesUpAfterMaxRetries) {
  StubServer server;
  server.set_responder([](const std::string&, const nlohmann::json&) {
    return StubReply{503, error_reply("ServiceUnavailable", "overloaded"), "", 0, false};
  });
  Client client(settings_for(server));
  EXPECT_EQ(failure_of(client), FailureKind::kServerError);
  EXPECT_EQ(server.requests(), 3);  // the first attempt and max_retries = 2
  EXPECT_EQ(client.stats().failures[static_cast<int>(FailureKind::kServerError)], 1);
}

TEST(LlmClient, AHungServerTimesOut) {
  StubServer server;
  server.script({{200, chat_reply("late"), "", 1.5, false}});
  Settings s = settings_for(server);
  s.read_timeout_s = 0.3;
  s.max_retries = 0;
  Client client(s);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(failure_of(client), FailureKind::kTimeout);
  EXPECT_LT(seconds_since(start), 1.2);
}

TEST(LlmClient, ADroppedConnectionIsRetried) {
  StubServer server;
  server.script({{200, "", "", 0, true}, {200, chat_reply("ok"), "", 0, false}});
  Client client(settings_for(server));
  EXPECT_EQ(client.chat(hello()).text, "ok");
  EXPECT_EQ(server.requests(), 2);

  StubServer dropping;
  dropping.set_responder([](const std::string&, const nlohmann::json&) { return StubReply{200, "", "", 0, true}; });
  Settings s = settings_for(dropping);
  s.max_retries = 0;
  Client once(s);
  EXPECT_EQ(failure_of(once), FailureKind::kConnection);
}

TEST(LlmClient, AuthAndQuotaErrorsAreFinalAndFatal) {
  StubServer server;
  server.script({{401, error_reply("InvalidApiKey", "Invalid API-key provided."), "", 0, false},
                 {429, error_reply("insufficient_quota", "You exceeded your current quota"), "", 0, false},
                 {400, error_reply("Arrearage", "Access denied, please make sure your account is in good standing."), "", 0, false},
                 {400, error_reply("InvalidParameter", "bad max_tokens"), "", 0, false}});
  Client client(settings_for(server));
  try {
    client.chat(hello());
    FAIL() << "401 accepted";
  } catch (const Failure& f) {
    EXPECT_EQ(f.kind(), FailureKind::kAuth);
    EXPECT_TRUE(is_fatal(f.kind()));
    EXPECT_NE(std::string(f.what()).find("Invalid API-key"), std::string::npos) << f.what();
  }
  EXPECT_EQ(failure_of(client), FailureKind::kQuota);
  EXPECT_EQ(failure_of(client), FailureKind::kQuota);
  EXPECT_EQ(failure_of(client), FailureKind::kBadRequest);
  EXPECT_FALSE(is_fatal(FailureKind::kBadRequest));
  EXPECT_EQ(server.requests(), 4);  // none of them retried
}

TEST(LlmClient, TheCacheServesARerunWithoutRequests) {
  sarad::testing::TempDir dir;
  const std::string cache = dir.path() + "/cache.sqlite";
  StubServer server;
  {
    Client client(settings_for(server, cache));
    EXPECT_NE(client.chat(hello()).text.find("Response to user"), std::string::npos);
    EXPECT_FALSE(client.chat({{{"user", "other"}}, std::nullopt, 0}).cached);
  }
  EXPECT_EQ(server.requests(), 2);
  Client again(settings_for(server, cache));
  const Completion c = again.chat(hello());
  EXPECT_TRUE(c.cached);
  EXPECT_EQ(server.requests(), 2);
  EXPECT_EQ(again.stats().cache_hits, 1);

  Settings changed = settings_for(server, cache);
  changed.temperature = 0.7;  // other sampling: another key
  EXPECT_FALSE(Client(changed).chat(hello()).cached);

  Settings read_only = settings_for(server, cache);
  read_only.cache_mode = CacheMode::kReadOnly;
  Client ro(read_only);
  EXPECT_TRUE(ro.chat(hello()).cached);
  try {
    ro.chat({{{"user", "never asked"}}, std::nullopt, 0});
    FAIL() << "a read-only miss went to the server";
  } catch (const Failure& f) {
    EXPECT_EQ(f.kind(), FailureKind::kCacheMiss);
  }
  EXPECT_EQ(server.requests(), 3);
}

// The key is what changes the answer (server, endpoint, request), not the
// port: a local server restarted on a free port is served from its cache.
TEST(LlmClient, AServerRestartedOnAnotherPortKeepsItsCache) {
  sarad::testing::TempDir dir;
  const std::string cache = dir.path() + "/cache.sqlite";
  StubServer first;
  Client(settings_for(first, cache)).chat(hello());
  EXPECT_EQ(first.requests(), 1);
  StubServer restarted;  // bound while the first is: another port
  ASSERT_NE(restarted.base_url(), first.base_url());
  Client client(settings_for(restarted, cache));
  EXPECT_TRUE(client.chat(hello()).cached);
  EXPECT_EQ(restarted.requests(), 0);

  EXPECT_EQ(parse_base_url("http://127.0.0.1:8080/v1").cache_identity, "http://127.0.0.1/v1");
  EXPECT_EQ(parse_base_url("https://example.com/compatible-mode/v1/").cache_identity,
            "https://example.com/compatible-mode/v1");
  EXPECT_EQ(parse_base_url("http://[::1]:9000/v1").cache_identity, "http://[::1]/v1");
  EXPECT_EQ(parse_base_url("http://[::1]/v1").cache_identity, "http://[::1]/v1");
}

TEST(LlmClient, OnlyAnswersThatParseAreCached) {
  sarad::testing::TempDir dir;
  const std::string cache = dir.path() + "/cache.sqlite";
  StubServer server;
  server.script({{200, "{\"choices\": [", "", 0, false}});  // a 200 that is not an answer
  {
    Client client(settings_for(server, cache));
    EXPECT_EQ(failure_of(client), FailureKind::kBadResponse);
    EXPECT_FALSE(client.chat(hello()).cached);  // asked again, not served the broken body
    EXPECT_TRUE(client.chat(hello()).cached);
  }
  EXPECT_EQ(server.requests(), 2);

  // an entry that no longer parses (an older sarad, a damaged file) is
  // dropped and fetched again, then served as usual
  const std::string key =
      ResponseCache::key(parse_base_url(server.base_url()).cache_identity, "/chat/completions", server.bodies().back());
  ResponseCache(cache).put(key, "{\"choices\": []}");
  Client client(settings_for(server, cache));
  const Completion c = client.chat(hello());
  EXPECT_FALSE(c.cached);
  EXPECT_NE(c.text.find("Response to user"), std::string::npos);
  EXPECT_EQ(client.stats().cache_dropped, 1);
  EXPECT_EQ(client.stats().failed_calls(), 0);
  EXPECT_EQ(server.requests(), 3);
  EXPECT_TRUE(client.chat(hello()).cached);
  EXPECT_EQ(server.requests(), 3);
}

TEST(LlmClient, TheKeyGoesOnlyIntoTheAuthorizationHeader) {
  sarad::testing::TempDir dir;
  const std::string cache = dir.path() + "/cache.sqlite";
  ::setenv("SARAD_TEST_SECRET_KEY", "sk-test-4f9a1c", 1);
  StubServer server;
  server.script({{200, chat_reply("ok"), "", 0, false}, {401, error_reply("InvalidApiKey", "bad key"), "", 0, false}});
  Settings s = settings_for(server, cache);
  s.api_key_env = "SARAD_TEST_SECRET_KEY";
  Client client(s);
  client.chat(hello());
  try {
    client.chat({{{"user", "again"}}, std::nullopt, 0});
  } catch (const Failure& f) {
    EXPECT_EQ(std::string(f.what()).find("sk-test-4f9a1c"), std::string::npos);
  }
  EXPECT_EQ(server.authorizations().at(0), "Bearer sk-test-4f9a1c");
  for (const std::string& body : server.bodies()) EXPECT_EQ(body.find("sk-test"), std::string::npos);
  EXPECT_EQ(read_file(cache).find("sk-test"), std::string::npos);

  Settings unset = s;
  unset.api_key_env = "SARAD_TEST_UNSET_KEY";
  EXPECT_THROW(Client{unset}, InputError);
}

TEST(LlmClient, SubmittedRequestsOverlapUpToMaxInFlight) {
  StubServer server;
  server.set_responder([](const std::string&, const nlohmann::json&) { return StubReply{200, chat_reply("ok"), "", 0.2, false}; });
  Settings s = settings_for(server);
  s.max_in_flight = 8;
  Client client(s);
  std::vector<std::future<Completion>> answers;
  for (int i = 0; i < 16; ++i) answers.push_back(client.submit({{{"user", "q" + std::to_string(i)}}, std::nullopt, 0}));
  for (auto& a : answers) EXPECT_EQ(a.get().text, "ok");
  EXPECT_EQ(server.max_concurrent(), 8);
}

TEST(LlmClient, EmbeddingsComeBackInInputOrderAndChecked) {
  StubServer server;
  server.set_responder([](const std::string& path, const nlohmann::json& request) {
    nlohmann::json data = nlohmann::json::array();
    const auto& input = request["input"];
    for (size_t i = input.size(); i-- > 0;) {  // reversed: the client must sort by index
      const float v = static_cast<float>(input[i].get<std::string>().size());
      data.push_back({{"index", i}, {"embedding", std::vector<float>{v, 1.0f, 0.0f}}});
    }
    EXPECT_EQ(path, "/v1/embeddings");
    return StubReply{200, nlohmann::json{{"data", data}, {"model", "emb"}}.dump(), "", 0, false};
  });
  Client client(settings_for(server));
  const auto vectors = client.embed({"a", "bb", "ccc", "dddd", "eeeee"}, 3, 2, "emb");
  ASSERT_EQ(vectors.size(), 5u);
  for (size_t i = 0; i < 5; ++i) EXPECT_EQ(vectors[i][0], static_cast<float>(i + 1));
  EXPECT_EQ(server.requests(), 3);  // batches of 2
  EXPECT_EQ(nlohmann::json::parse(server.bodies()[0])["dimensions"], 3);
  EXPECT_THROW(client.embed({"a"}, 1536, 10, "emb"), Failure);  // 3 values, not 1536
}

TEST(LlmLogprobs, YesProbabilityFromTheFirstTokensAlternatives) {
  Completion c;
  c.logprobs.push_back({"yes", std::log(0.6), {{"yes", std::log(0.6)}, {" Yes", std::log(0.1)}, {"no", std::log(0.2)}, {"maybe", std::log(0.1)}}});
  EXPECT_NEAR(yes_probability(c)->p_yes, 0.7 / 0.9, 1e-12);
  c.logprobs[0].top = {{"No", std::log(0.9)}, {"maybe", std::log(0.05)}};  // yes missing: bounded by 0.05
  EXPECT_NEAR(yes_probability(c)->p_yes, 0.05 / 0.95, 1e-12);
  c.logprobs.clear();
  c.text = "Yes.";
  EXPECT_TRUE(yes_probability(c)->from_text);
  EXPECT_EQ(yes_probability(c)->p_yes, 1.0);
  c.text = "unsure";
  EXPECT_FALSE(yes_probability(c).has_value());
}

TEST(LlmClient, CompletionsReadTheLegacyLogprobLayout) {
  StubServer server;
  server.set_responder([](const std::string& path, const nlohmann::json&) {
    EXPECT_EQ(path, "/v1/completions");
    const nlohmann::json body = {
        {"model", "collision"},
        {"choices", {{{"text", " no"}, {"finish_reason", "length"},
                      {"logprobs", {{"tokens", {" no"}}, {"token_logprobs", {-0.1}},
                                    {"top_logprobs", {{{" no", -0.1}, {" yes", -2.4}}}}}}}}}};
    return StubReply{200, body.dump(), "", 0, false};
  });
  Client client(settings_for(server));
  const Completion c = client.complete("Will the car collide?", 1, 20, "collision");
  ASSERT_EQ(c.logprobs.size(), 1u);
  EXPECT_NEAR(yes_probability(c)->p_yes, std::exp(-2.4) / (std::exp(-2.4) + std::exp(-0.1)), 1e-12);
}

TEST(LlmClient, UnusableSettingsAreInputErrors) {
  Settings s;
  s.model = "m";
  s.cache_mode = CacheMode::kOff;
  s.base_url = "localhost:8000/v1";
  EXPECT_THROW(Client{s}, InputError);
  s.base_url = "http://localhost:8000/v1";
  s.extra_body_json = "[1]";
  EXPECT_THROW(Client{s}, InputError);
  s.extra_body_json = "{}";
  s.model = "";
  EXPECT_THROW(Client{s}, InputError);
}

}  // namespace
}  // namespace sarad::llm
