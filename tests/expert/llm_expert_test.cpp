// LlmExpert against the loopback OpenAI server: every answer format the
// parser accepts, the re-ask, each fallback reason, fatal errors, batches
// and reflection.
#include <gtest/gtest.h>

#include <memory>
#include <nlohmann/json.hpp>

#include "expert/llm_expert.h"
#include "llm/client.h"
#include "sim/highway_env.h"
#include "support/openai_stub.h"

namespace sarad::expert {
namespace {

using testing::StubReply;
using testing::StubServer;
using testing::chat_reply;
using testing::error_reply;

StubReply answer(const std::string& text, const std::string& finish = "stop") {
  return {200, chat_reply(text, finish), "", 0, false};
}

llm::Settings settings_for(const StubServer& server) {
  llm::Settings s;
  s.base_url = server.base_url();
  s.model = "stub-model";
  s.cache_mode = llm::CacheMode::kOff;
  s.max_retries = 0;
  s.max_in_flight = 4;
  return s;
}

// A scene whose ego drives on the leftmost lane (LANE_LEFT unavailable).
DecisionContext left_lane_context(sim::HighwayEnv* env) {
  for (uint64_t seed = 0;; ++seed) {
    env->reset(seed);
    if (env->state().vehicles.front().lane == 0 && env->available_actions().contains(sim::kFaster) &&
        env->available_actions().contains(sim::kSlower))
      return context_of(*env, 0);
  }
}

class LlmExpertTest : public ::testing::Test {
 protected:
  LlmExpertTest() : env_(sim::make_preset("sarad")), client_(settings_for(server_)), expert_(client_, {}) {
    context_ = left_lane_context(&env_);
  }
  StubServer server_;
  sim::HighwayEnv env_;
  llm::Client client_;
  LlmExpert expert_;
  DecisionContext context_;
};

TEST_F(LlmExpertTest, AcceptsEveryAnswerFormatOfTheParser) {
  server_.script({answer("Keep the lane.\nResponse to user:#### 1"), answer("Speed up. Response to user: 3"),
                  answer("The safest choice is action 4.")});
  const Decision a = expert_.decide(context_), b = expert_.decide(context_), c = expert_.decide(context_);
  EXPECT_EQ(a.action, sim::kIdle);
  EXPECT_EQ(a.parse_mode, "delimiter");
  EXPECT_EQ(b.action, sim::kFaster);
  EXPECT_EQ(b.parse_mode, "response-pattern");
  EXPECT_EQ(c.action, sim::kSlower);
  EXPECT_EQ(c.parse_mode, "last-digit");
  for (const Decision& d : {a, b, c}) {
    EXPECT_EQ(d.source, ActionSource::kExpert);
    EXPECT_FALSE(d.reasked);
    EXPECT_EQ(d.prompt_hash.size(), 16u);
  }
  EXPECT_EQ(server_.requests(), 3);
}

TEST_F(LlmExpertTest, OneReAskRepairsAnUnusableAnswer) {
  server_.script({answer("I am not sure what to do."), answer("Response to user:#### 3")});
  const Decision d = expert_.decide(context_);
  EXPECT_EQ(d.source, ActionSource::kExpert);
  EXPECT_EQ(d.action, sim::kFaster);
  EXPECT_TRUE(d.reasked);
  ASSERT_EQ(server_.requests(), 2);
  const nlohmann::json reask = nlohmann::json::parse(server_.bodies()[1]);
  EXPECT_EQ(reask["messages"].back()["role"], "user");
  EXPECT_EQ(reask["max_tokens"], 16);
}

TEST_F(LlmExpertTest, UnusableAnswersFallBackToTheRuleExpertWithTheirReason) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"Response to user:#### <Action_id>", "placeholder"},
      {"I cannot decide.", "no action"},
      {"Response to user:#### 0", "unavailable"},  // LANE_LEFT on the leftmost lane
      {"Response to user:#### 7", "out of range"},
  };
  RuleExpert rule;
  for (const auto& [text, reason] : cases) {
    server_.script({answer(text), answer(text)});
    const Decision d = expert_.decide(context_);
    EXPECT_EQ(d.source, ActionSource::kFallback) << text;
    EXPECT_EQ(d.fallback_reason, reason) << text;
    EXPECT_TRUE(d.reasked);
    EXPECT_EQ(d.action, rule.decide(context_).action);
  }
  server_.script({answer("Let me think about the car ahead", "length"), answer("Response", "length")});
  EXPECT_EQ(expert_.decide(context_).fallback_reason, "truncated");
}

TEST_F(LlmExpertTest, FailedCallsFallBackAndFatalOnesStopTheRun) {
  server_.script({{500, error_reply("InternalError", "boom"), "", 0, false}});
  const Decision d = expert_.decide(context_);
  EXPECT_EQ(d.source, ActionSource::kFallback);
  EXPECT_EQ(d.fallback_reason, "server_error");

  server_.script({{401, error_reply("InvalidApiKey", "Invalid API-key provided."), "", 0, false}});
  try {
    expert_.decide(context_);
    FAIL() << "a 401 did not stop the run";
  } catch (const llm::Failure& f) {
    EXPECT_EQ(f.kind(), llm::FailureKind::kAuth);
  }

  const StubReply refused{400, error_reply("InvalidParameter", "bad"), "", 0, false};
  server_.script({refused, refused});
  EXPECT_EQ(expert_.decide(context_).fallback_reason, "bad_request");
  EXPECT_EQ(expert_.decide(context_).fallback_reason, "bad_request");
  server_.script({refused});
  EXPECT_THROW(expert_.decide(context_), llm::Failure);  // the third in a row
}

TEST_F(LlmExpertTest, ABatchSendsItsPromptsAtOnce) {
  server_.set_responder([](const std::string& path, const nlohmann::json& request) {
    StubReply r = StubServer::idle_driver(path, request);
    r.delay_s = 0.2;
    return r;
  });
  std::vector<DecisionContext> contexts;
  for (uint64_t seed = 0; seed < 4; ++seed) {
    env_.reset(seed);
    contexts.push_back(context_of(env_, 0));
  }
  const std::vector<Decision> decisions = expert_.decide_batch(contexts);
  ASSERT_EQ(decisions.size(), 4u);
  for (const Decision& d : decisions) EXPECT_EQ(d.source, ActionSource::kExpert);
  EXPECT_EQ(server_.max_concurrent(), 4);
}

TEST_F(LlmExpertTest, RetrievedMemoriesBecomeFewShotTurns) {
  expert_.set_few_shots([](const DecisionContext&) {
    return std::vector<FewShot>{{"an earlier scene", "Lesson: keep the gap.\nResponse to user:#### 4"}};
  });
  server_.script({answer("Response to user:#### 1")});
  expert_.decide(context_);
  const nlohmann::json messages = nlohmann::json::parse(server_.bodies().at(0))["messages"];
  ASSERT_EQ(messages.size(), 4u);  // system, the shot's question and answer, the current scene
  EXPECT_EQ(messages[0]["role"], "system");
  EXPECT_EQ(messages[1]["content"], "an earlier scene");
  EXPECT_EQ(messages[2]["role"], "assistant");
  EXPECT_NE(messages[3]["content"].get<std::string>().find("#### Driving scenario description:"), std::string::npos);
}

TEST_F(LlmExpertTest, ReflectsOnTheDecisiveFrame) {
  CollisionContext crash;
  crash.config = &env_.config();
  env_.reset(5);
  for (int action : {sim::kFaster, sim::kLaneRight, sim::kSlower}) {
    crash.frames.push_back(env_.state());
    crash.actions.push_back(action);
    env_.step(action);
  }
  EXPECT_EQ(decisive_frame(crash), 1);  // the last action that was not SLOWER
  const auto prompt = reflection_prompt(crash, 1);
  ASSERT_EQ(prompt.size(), 2u);
  EXPECT_NE(prompt[1].content.find("Frame 2 of 3 (the decisive frame)"), std::string::npos);
  EXPECT_NE(prompt[1].content.find("Action taken: LANE_RIGHT (Action_id: 2)"), std::string::npos);

  server_.script({answer("Cause: the lane change cut in.\nLesson: check the rear gap before changing lanes.\n"
                         "Response to user:#### 1")});
  const std::optional<Reflection> r = expert_.reflect(crash);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->frame, 1);
  EXPECT_EQ(r->corrected_action, sim::kIdle);
  EXPECT_EQ(r->lesson, "check the rear gap before changing lanes.");
  EXPECT_EQ(r->source, ActionSource::kExpert);

  server_.script({answer("Lesson: none.\nResponse to user:#### 2")});  // the crash action itself: dropped
  EXPECT_FALSE(expert_.reflect(crash).has_value());

  server_.script({answer("no idea")});  // unusable: the rule expert's counterfactual search decides
  const std::optional<Reflection> fallback = expert_.reflect(crash);
  const std::optional<Reflection> rule = RuleExpert(RuleExpertOptions{}).reflect(crash);
  ASSERT_EQ(fallback.has_value(), rule.has_value());
  if (fallback) {
    EXPECT_EQ(fallback->source, ActionSource::kFallback);
    EXPECT_EQ(fallback->corrected_action, rule->corrected_action);
  }
}

// The LLM expert asking the loopback server with a given [llm] response_format.
class StructuredOutputTest : public ::testing::Test {
 protected:
  LlmExpert& expert_with(llm::ResponseFormat format) {
    llm::Settings settings = settings_for(server_);
    settings.response_format = format;
    client_ = std::make_unique<llm::Client>(settings);
    expert_ = std::make_unique<LlmExpert>(*client_, RuleExpertOptions{});
    return *expert_;
  }
  nlohmann::json first_request() const { return nlohmann::json::parse(server_.bodies().front()); }

  StubServer server_;
  sim::HighwayEnv env_{sim::make_preset("sarad")};
  std::unique_ptr<llm::Client> client_;
  std::unique_ptr<LlmExpert> expert_;
};

TEST_F(StructuredOutputTest, AsksForTheAvailableIdsAsAnEnumAndReadsTheJsonAnswer) {
  LlmExpert& expert = expert_with(llm::ResponseFormat::kJsonSchema);
  const DecisionContext context = left_lane_context(&env_);
  server_.script({answer(R"({"action": 4, "reason": "the leader is close"})"), answer(R"({"action": 0, "reason": "x"})")});
  const Decision d = expert.decide(context);
  EXPECT_EQ(d.action, sim::kSlower);
  EXPECT_EQ(d.parse_mode, "json");
  const nlohmann::json format = first_request()["response_format"];
  EXPECT_EQ(format["type"], "json_schema");
  std::vector<int> ids = format["json_schema"]["schema"]["properties"]["action"]["enum"].get<std::vector<int>>();
  std::vector<int> available(context.available.begin(), context.available.end());
  EXPECT_EQ(ids, available);  // LANE_LEFT is not among them on the leftmost lane
  // an id the schema did not allow (a server that ignores response_format) is still refused: re-asked
  const Decision refused = expert.decide(context);
  EXPECT_TRUE(refused.reasked);
  EXPECT_NE(refused.action, sim::kLaneLeft);
}

TEST_F(StructuredOutputTest, JsonObjectSendsLlamaCppPythonsForm) {
  LlmExpert& expert = expert_with(llm::ResponseFormat::kJsonObject);
  server_.script({answer(R"({"action": 1, "reason": "keep"})")});
  EXPECT_EQ(expert.decide(left_lane_context(&env_)).parse_mode, "json");
  const nlohmann::json format = first_request()["response_format"];
  EXPECT_EQ(format["type"], "json_object");
  EXPECT_EQ(format["schema"]["required"], nlohmann::json::parse(R"(["action", "reason"])"));
}

TEST_F(StructuredOutputTest, OffSendsNoResponseFormat) {
  expert_with(llm::ResponseFormat::kOff).decide(left_lane_context(&env_));
  EXPECT_FALSE(first_request().contains("response_format"));
}

}  // namespace
}  // namespace sarad::expert
