#include "expert/prompt.h"

#include <cctype>
#include <nlohmann/json.hpp>
#include <regex>

namespace sarad::expert {
namespace {

constexpr const char* kSystem =
    "You are a driving assistant that drives a car on a highway. The user sends several blocks of "
    "information, each starting with ####: the driving scenario, the driving intentions and the available "
    "actions. Think about the scenario step by step, then choose exactly one of the available actions. "
    "The last line of your reply must be `Response to user:#### <id>` where <id> is only the integer id of "
    "the chosen action, for example `Response to user:#### 1`. Never write a placeholder such as "
    "<Action_id> instead of the number.";

constexpr const char* kIntentions =
    "Drive safely and avoid collisions: keep a safe distance to the vehicles around you, drive as fast as "
    "is safe, and prefer the right lanes when they are free.";

std::string trim(const std::string& s) {
  size_t begin = 0, end = s.size();
  while (begin < end && std::isspace(static_cast<unsigned char>(s[begin]))) ++begin;
  while (end > begin && (std::isspace(static_cast<unsigned char>(s[end - 1])) || s[end - 1] == '.' || s[end - 1] == '`' ||
                         s[end - 1] == '*'))
    --end;
  while (begin < end && (s[begin] == '`' || s[begin] == '*')) ++begin;
  return s.substr(begin, end - begin);
}

// The action id of `text` when it is exactly one integer.
std::optional<int> whole_integer(const std::string& text) {
  if (text.empty() || text.size() > 3) return std::nullopt;
  for (char c : text) {
    if (!std::isdigit(static_cast<unsigned char>(c))) return std::nullopt;
  }
  return std::stoi(text);
}

}  // namespace

const char* parse_mode_name(ParseMode m) {
  switch (m) {
    case ParseMode::kJson: return "json";
    case ParseMode::kDelimiter: return "delimiter";
    case ParseMode::kResponsePattern: return "response-pattern";
    case ParseMode::kLastDigit: return "last-digit";
    case ParseMode::kFailed: return "failed";
  }
  return "?";
}

std::string decision_question(const std::string& description, const std::string& actions) {
  return "Here is the current scenario. The previous turns are successful decisions in similar scenarios.\n"
         "#### Driving scenario description:\n" + description +
         "#### Driving Intensions:\n" + kIntentions + "\n" +
         "#### Available actions:\n" + actions +
         "Stop reasoning once you have found a valid action, and end with `Response to user:#### <id>`.\n";
}

std::vector<llm::Message> decision_prompt(const std::string& description, const std::string& actions,
                                         const std::vector<FewShot>& shots) {
  std::vector<llm::Message> messages = {{"system", kSystem}};
  for (const FewShot& shot : shots) {
    messages.push_back({"user", shot.question});
    messages.push_back({"assistant", shot.answer});
  }
  messages.push_back({"user", decision_question(description, actions)});
  return messages;
}

std::string answer_schema(const sim::AvailableActions& available, const std::string& text_field) {
  nlohmann::json ids = nlohmann::json::array();
  for (int a : available) ids.push_back(a);
  // "action" first: a grammar-constrained server writes the properties in
  // this order, so even an answer cut at max_tokens names its action. No
  // maxLength: llama.cpp unrolls it into a grammar too deep to parse.
  const nlohmann::json schema = {
      {"type", "object"},
      {"properties", {{"action", {{"type", "integer"}, {"enum", ids}}}, {text_field, {{"type", "string"}}}}},
      {"required", {"action", text_field}},
      {"additionalProperties", false}};
  return schema.dump();
}

namespace {

// The answer as a JSON object, or null.
nlohmann::json json_object_of(const std::string& answer) {
  const nlohmann::json j = nlohmann::json::parse(answer, nullptr, false);
  return j.is_object() ? j : nlohmann::json();
}

}  // namespace

std::string json_text_field(const std::string& answer, const std::string& field) {
  const nlohmann::json j = json_object_of(answer);
  return j.is_object() && j.contains(field) && j[field].is_string() ? j[field].get<std::string>() : "";
}

ParsedAnswer parse_answer(const std::string& answer, const sim::AvailableActions& available, bool truncated) {
  ParsedAnswer out;
  std::optional<int> id;
  // 0. a structured answer's "action": the whole object, or (cut at
  // max_tokens) the {"action": N prefix the schema puts first
  static const std::regex structured(R"(^\s*\{\s*"action"\s*:\s*([0-9]+))");
  std::smatch prefix;
  if (const nlohmann::json j = json_object_of(answer); j.is_object() && j.contains("action") && j["action"].is_number_integer()) {
    id = j["action"].get<int>();
    out.mode = ParseMode::kJson;
  } else if (std::regex_search(answer, prefix, structured)) {
    id = std::stoi(prefix[1].str());
    out.mode = ParseMode::kJson;
  }
  if (!id && truncated) {
    out.reason = out.failure = "truncated";
    return out;
  }
  // 1. the integer after the last ####
  const size_t hashes = answer.rfind("####");
  if (!id && hashes != std::string::npos) {
    const std::string tail = trim(answer.substr(hashes + 4));
    if ((id = whole_integer(tail))) out.mode = ParseMode::kDelimiter;
    if (!id && tail.find('<') != std::string::npos && tail.find('>') != std::string::npos &&
        tail.find_first_of("0123456789") == std::string::npos) {
      out.reason = out.failure = "placeholder";
      return out;
    }
  }
  // 2. "Response to user: #### <placeholder>? d"
  if (!id) {
    static const std::regex pattern(R"(Response to user:?\s*#*\s*(?:<[^>]*>\s*)?([0-9]+))", std::regex::icase);
    for (auto it = std::sregex_iterator(answer.begin(), answer.end(), pattern); it != std::sregex_iterator(); ++it) {
      id = std::stoi((*it)[1].str());
      out.mode = ParseMode::kResponsePattern;
    }
  }
  // 3. the last standalone digit 0-4 (not part of a longer number or a decimal)
  if (!id) {
    for (size_t k = answer.size(); k-- > 0;) {
      const char c = answer[k];
      if (c < '0' || c > '4') continue;
      const bool left_free = k == 0 || !(std::isdigit(static_cast<unsigned char>(answer[k - 1])) || answer[k - 1] == '.');
      const bool right_free = k + 1 == answer.size() ||
                              !(std::isdigit(static_cast<unsigned char>(answer[k + 1])) ||
                                (answer[k + 1] == '.' && k + 2 < answer.size() &&
                                 std::isdigit(static_cast<unsigned char>(answer[k + 2]))));
      if (left_free && right_free) {
        id = c - '0';
        out.mode = ParseMode::kLastDigit;
        break;
      }
    }
  }
  if (!id) {
    out.mode = ParseMode::kFailed;
    out.reason = out.failure = "no action";
    return out;
  }
  if (*id < 0 || *id >= sim::kNumActions) {
    out.reason = "out of range";
    out.failure = "action id " + std::to_string(*id) + " out of range";
    return out;
  }
  if (!available.contains(*id)) {
    out.reason = "unavailable";
    out.failure = std::string("unavailable action ") + std::to_string(*id) + " (" + sim::action_name(*id) + ")";
    return out;
  }
  out.action = *id;
  return out;
}

}  // namespace sarad::expert
