#include "expert/llm_expert.h"

#include <future>
#include <sstream>

#include "scene/scene_text.h"
#include "llm/cache.h"
#include "llm/client.h"

namespace sarad::expert {
namespace {

constexpr int kMaxRefusalsInARow = 3;

constexpr const char* kReflectionSystem =
    "You are a driving instructor reviewing a highway collision of an autonomous car. The user gives the last "
    "decisions before the crash, each as a #### block with the scenario, the action taken and its outcome. "
    "Explain the cause step by step, then give a one-sentence lesson on a line starting with `Lesson:`, and end "
    "with the action the car should have taken in the decisive frame as the last line `Response to user:#### <id>` "
    "holding only the integer id.";

std::string prompt_hash(const std::vector<llm::Message>& messages) {
  std::string text;
  for (const llm::Message& m : messages) text += m.role + '\n' + m.content + '\0';
  return llm::sha256_hex(text).substr(0, 16);
}

std::string reask_text(const ParsedAnswer& parsed, const sim::AvailableActions& available) {
  std::string ids;
  for (int a : available) ids += (ids.empty() ? "" : ", ") + std::to_string(a);
  return "Your answer gave no valid action (" + parsed.failure + "). Reply with one line only: "
         "`Response to user:#### <id>` where <id> is one of " + ids + ".";
}

// A structured answer's "lesson", or the text after "Lesson:" up to the end of its line.
std::string lesson_of(const std::string& answer) {
  if (std::string lesson = json_text_field(answer, "lesson"); !lesson.empty()) return lesson;
  const size_t at = answer.rfind("Lesson:");
  if (at == std::string::npos) return "";
  const size_t begin = at + 7;
  std::string line = answer.substr(begin, answer.find('\n', begin) - begin);
  while (!line.empty() && (line.front() == ' ' || line.front() == '*')) line.erase(line.begin());
  while (!line.empty() && (line.back() == ' ' || line.back() == '*' || line.back() == '\r')) line.pop_back();
  return line;
}

}  // namespace

int decisive_frame(const CollisionContext& context) {
  for (size_t k = context.actions.size(); k-- > 0;) {
    if (context.actions[k] != sim::kSlower) return static_cast<int>(k);
  }
  return static_cast<int>(context.actions.size()) - 1;
}

std::vector<llm::Message> reflection_prompt(const CollisionContext& context, int decisive) {
  std::ostringstream user;
  const size_t n = context.frames.size();
  for (size_t k = 0; k < n; ++k) {
    const int action = context.actions[k];
    user << "#### Frame " << k + 1 << " of " << n << (static_cast<int>(k) == decisive ? " (the decisive frame)" : "")
         << ":\n"
         << scene::scene_description(*context.config, context.frames[k]) << "Action taken: " << sim::action_name(action)
         << " (Action_id: " << action << ")\n"
         << "Outcome: " << (k + 1 == n ? "a collision" : "no collision yet") << "\n";
  }
  user << "#### Task:\nWhy did the car crash? Which action in frame " << decisive + 1
       << " would have avoided the collision? Use only the ids 0 (Turn-left), 1 (IDLE), 2 (Turn-right), "
          "3 (Acceleration), 4 (Deceleration).\n";
  return {{"system", kReflectionSystem}, {"user", user.str()}};
}

LlmExpert::LlmExpert(llm::Client& client, RuleExpertOptions fallback, LlmExpertOptions options)
    : client_(client), rule_(fallback), options_(options) {}

LlmExpert::~LlmExpert() = default;

Decision LlmExpert::decide(const DecisionContext& context) { return decide_batch({context}).front(); }

Decision LlmExpert::fallback(const DecisionContext& context, const std::string& reason) {
  Decision d = rule_.decide(context);
  d.source = ActionSource::kFallback;
  d.fallback_reason = reason;
  return d;
}

llm::ChatRequest LlmExpert::request(std::vector<llm::Message> messages, std::optional<int> max_tokens,
                                     const sim::AvailableActions& available, const char* text_field) const {
  llm::ChatRequest r{std::move(messages), max_tokens, 0, ""};
  if (client_.settings().response_format != llm::ResponseFormat::kOff) {
    r.response_schema = answer_schema(available, text_field);
    r.response_schema_name = std::string("driving_") + text_field;
  }
  return r;
}

std::vector<Decision> LlmExpert::decide_batch(const std::vector<DecisionContext>& contexts) {
  const size_t n = contexts.size();
  std::vector<std::vector<llm::Message>> prompts(n);
  std::vector<std::future<llm::Completion>> answers(n);
  for (size_t i = 0; i < n; ++i) {
    const DecisionContext& c = contexts[i];
    const std::vector<FewShot> shots = few_shots_ ? few_shots_(c) : std::vector<FewShot>{};
    prompts[i] = decision_prompt(scene::scene_description(*c.config, c.state), scene::available_actions_text(c.available), shots);
    answers[i] = client_.submit(request(prompts[i], std::nullopt, c.available, "reason"));
  }
  std::vector<Decision> out(n);
  std::vector<ParsedAnswer> parsed(n);
  std::vector<std::string> texts(n);
  std::vector<bool> settled(n, false);
  std::optional<llm::Failure> fatal;
  for (size_t i = 0; i < n; ++i) out[i].prompt_hash = prompt_hash(prompts[i]);
  // The rule expert's decision for env i, keeping the LLM trace.
  const auto fall_back = [&](size_t i, const std::string& reason) {
    Decision d = fallback(contexts[i], reason);
    d.prompt_hash = out[i].prompt_hash;
    d.reasked = out[i].reasked;
    d.latency_s = out[i].latency_s;
    out[i] = std::move(d);
    settled[i] = true;
  };
  // Takes env i's answer into parsed[i]; on a failed call, falls back.
  const auto take = [&](size_t i, std::future<llm::Completion>& answer) {
    try {
      const llm::Completion c = answer.get();
      out[i].latency_s += c.latency_s;
      consecutive_refusals_ = 0;
      parsed[i] = parse_answer(c.text, contexts[i].available, c.finish_reason == "length");
      texts[i] = c.text;
    } catch (const llm::Failure& f) {
      if (f.kind() == llm::FailureKind::kBadRequest && ++consecutive_refusals_ >= kMaxRefusalsInARow)
        fatal = llm::Failure(f.kind(), f.status(),
                             std::string(f.what()) + " (" + std::to_string(kMaxRefusalsInARow) + " refused requests in a row)");
      if (llm::is_fatal(f.kind())) fatal = f;
      fall_back(i, llm::failure_kind_name(f.kind()));
    }
  };
  std::vector<std::future<llm::Completion>> reasks(n);
  for (size_t i = 0; i < n; ++i) {
    take(i, answers[i]);
    if (settled[i] || parsed[i].action || !options_.reask) continue;
    std::vector<llm::Message> again = prompts[i];
    again.push_back({"assistant", texts[i]});
    again.push_back({"user", reask_text(parsed[i], contexts[i].available)});
    reasks[i] = client_.submit(request(again, options_.reask_max_tokens, contexts[i].available, "reason"));
    out[i].reasked = true;
  }
  for (size_t i = 0; i < n; ++i) {
    if (out[i].reasked && !settled[i]) take(i, reasks[i]);
    if (settled[i]) continue;
    if (!parsed[i].action) {
      fall_back(i, parsed[i].reason);
      continue;
    }
    out[i].action = *parsed[i].action;
    out[i].source = ActionSource::kExpert;
    out[i].parse_mode = parse_mode_name(parsed[i].mode);
    out[i].rationale = texts[i];
  }
  if (fatal) throw *fatal;
  return out;
}

std::optional<Reflection> LlmExpert::reflect(const CollisionContext& context) {
  if (context.frames.empty()) return std::nullopt;
  const int decisive = decisive_frame(context);
  try {
    if (!scratch_ || scratch_->config() != *context.config) scratch_ = std::make_unique<sim::HighwayEnv>(*context.config);
    scratch_->restore(context.frames[static_cast<size_t>(decisive)]);
    const llm::Completion c = client_.chat(
        request(reflection_prompt(context, decisive), client_.settings().reflection_max_tokens, scratch_->available_actions(), "lesson"));
    const ParsedAnswer p = parse_answer(c.text, scratch_->available_actions(), c.finish_reason == "length");
    if (p.action) {
      if (*p.action == context.actions[static_cast<size_t>(decisive)]) return std::nullopt;
      return Reflection{decisive, *p.action, lesson_of(c.text), ActionSource::kExpert};
    }
  } catch (const llm::Failure& f) {
    if (llm::is_fatal(f.kind())) throw;
  }
  std::optional<Reflection> r = rule_.reflect(context);
  if (r) r->source = ActionSource::kFallback;
  return r;
}

}  // namespace sarad::expert
