// The LLM expert's prompt layout and its answer parser, on scripted answers.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "expert/prompt.h"

namespace sarad::expert {
namespace {

sim::AvailableActions all_but_right() {
  sim::AvailableActions a;
  for (int id : {sim::kIdle, sim::kLaneLeft, sim::kFaster, sim::kSlower}) a.ids[a.count++] = id;
  return a;
}

ParsedAnswer parse(const std::string& text, bool truncated = false) { return parse_answer(text, all_but_right(), truncated); }

TEST(PromptTest, SystemHeadFirstThenShotsThenTheScene) {
  const auto messages = decision_prompt("the scene\n", "IDLE - keep Action_id: 1\n", {{"q1", "a1"}, {"q2", "a2"}});
  ASSERT_EQ(messages.size(), 6u);
  EXPECT_EQ(messages[0].role, "system");
  EXPECT_NE(messages[0].content.find("Response to user:#### <id>"), std::string::npos);
  EXPECT_EQ(messages[1].content, "q1");
  EXPECT_EQ(messages[2].role, "assistant");
  EXPECT_EQ(messages[4].content, "a2");
  const std::string& current = messages[5].content;
  EXPECT_LT(current.find("#### Driving scenario description:\nthe scene"), current.find("#### Driving Intensions:"));
  EXPECT_LT(current.find("#### Driving Intensions:"), current.find("#### Available actions:\nIDLE - keep Action_id: 1"));
  // the head is the same for every scene: servers can reuse its KV cache
  EXPECT_EQ(decision_prompt("other", "x", {})[0].content, messages[0].content);
}

TEST(ParseAnswerTest, AcceptsTheFormatsModelsWrite) {
  EXPECT_EQ(parse("The car ahead is slow.\nResponse to user:#### 4").action, 4);
  EXPECT_EQ(parse("Response to user:#### 4").mode, ParseMode::kDelimiter);
  EXPECT_EQ(parse("reasoning...\n#### 3.").action, 3);
  EXPECT_EQ(parse("Response to user: #### `1`").action, 1);
  EXPECT_EQ(parse("**Response to user:#### 0**").action, 0);
  const ParsedAnswer pattern = parse("Response to user: <Action_id> 3 (accelerate)");
  EXPECT_EQ(pattern.action, 3);
  EXPECT_EQ(pattern.mode, ParseMode::kResponsePattern);
  const ParsedAnswer digit = parse("I keep a 12.5 m gap, so I choose action 4 to slow down");
  EXPECT_EQ(digit.action, 4);
  EXPECT_EQ(digit.mode, ParseMode::kLastDigit);
}

TEST(ParseAnswerTest, RejectsWhatCannotBeExecuted) {
  EXPECT_EQ(parse("Response to user:#### 2").failure, "unavailable action 2 (LANE_RIGHT)");
  EXPECT_EQ(parse("Response to user:#### 7").failure, "action id 7 out of range");
  EXPECT_EQ(parse("Response to user:#### <Action_id>").failure, "placeholder");
  EXPECT_EQ(parse("I am not sure what to do here.").failure, "no action");
  EXPECT_EQ(parse("speed 25.5 m/s at 30 m").failure, "no action");  // digits inside numbers do not count
  const ParsedAnswer cut = parse("Response to user:#### 1", /*truncated=*/true);
  EXPECT_FALSE(cut.action.has_value());
  EXPECT_EQ(cut.failure, "truncated");
}

TEST(ParseAnswerTest, ReadsStructuredAnswersEvenWhenCutShort) {
  const ParsedAnswer whole = parse(R"({"action": 3, "reason": "the lane ahead is free"})");
  EXPECT_EQ(whole.action, 3);
  EXPECT_EQ(whole.mode, ParseMode::kJson);
  // the schema puts "action" first, so an answer cut at max_tokens still names it
  const ParsedAnswer cut = parse(R"({"action": 4, "reason": "the leader brakes and the gap is sh)", /*truncated=*/true);
  EXPECT_EQ(cut.action, 4);
  EXPECT_EQ(cut.mode, ParseMode::kJson);
  EXPECT_EQ(parse(R"({"action": 2, "reason": "go right"})").failure, "unavailable action 2 (LANE_RIGHT)");
  EXPECT_EQ(json_text_field(R"({"action": 1, "lesson": "Keep a longer gap."})", "lesson"), "Keep a longer gap.");
  EXPECT_EQ(json_text_field("Lesson: not JSON", "lesson"), "");
}

TEST(AnswerSchemaTest, OffersOnlyTheAvailableActions) {
  const sim::AvailableActions available = all_but_right();
  const nlohmann::json schema = nlohmann::json::parse(answer_schema(available, "reason"));
  EXPECT_EQ(schema["properties"]["action"]["enum"].get<std::vector<int>>(), std::vector<int>(available.begin(), available.end()));
  EXPECT_EQ(schema["required"], nlohmann::json::parse(R"(["action", "reason"])"));
  EXPECT_EQ(schema["additionalProperties"], false);
}

}  // namespace
}  // namespace sarad::expert
