// The LLM expert's prompt and the parsing of its answer (spec
// llm-rag-safety.md s.1.2-1.3).
//
// The prompt puts its fixed system head first so servers can reuse the KV
// prefix, then one user/assistant pair per retrieved memory, then the current
// scene. The answer must end with "Response to user:#### <id>"; parsing tries
// a JSON object's "action" (structured output), that delimiter, then the
// "Response to user" pattern, then the last standalone 0-4, and rejects ids
// that are not available.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "llm/types.h"
#include "sim/highway_env.h"

namespace sarad::expert {

// A retrieved memory as a few-shot turn.
struct FewShot {
  std::string question;  // the stored user turn
  std::string answer;    // the stored assistant turn
};

// The messages of one decision. `description` and `actions` are the two
// parts of the scene text (scene_description, available_actions_text).
std::vector<llm::Message> decision_prompt(const std::string& description, const std::string& actions,
                                         const std::vector<FewShot>& shots);
// The user turn of the current scene alone (stored as a memory's question).
std::string decision_question(const std::string& description, const std::string& actions);

// The JSON schema of a structured answer ([llm] response_format):
// {"action": one of the available ids, `text_field`: a short string}
// ("reason" for decisions, "lesson" for reflections).
std::string answer_schema(const sim::AvailableActions& available, const std::string& text_field);
// The string `field` of an answer that is a JSON object, "" otherwise.
std::string json_text_field(const std::string& answer, const std::string& field);

// How an action was found in an answer: a structured (JSON) answer's
// "action", else the text chain below.
enum class ParseMode { kJson, kDelimiter, kResponsePattern, kLastDigit, kFailed };
const char* parse_mode_name(ParseMode m);

struct ParsedAnswer {
  std::optional<int> action;  // set when a valid, available action was found
  ParseMode mode = ParseMode::kFailed;
  std::string reason;         // why not: "truncated", "placeholder", "no action", "out of range", "unavailable"
  std::string failure;        // the same in full, e.g. "unavailable action 2 (LANE_RIGHT)"
};

// `truncated`: the server stopped for length (finish_reason "length").
ParsedAnswer parse_answer(const std::string& answer, const sim::AvailableActions& available, bool truncated);

}  // namespace sarad::expert
