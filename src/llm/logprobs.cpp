#include "llm/logprobs.h"

#include "llm/client.h"

#include <algorithm>
#include <cctype>
#include <cmath>

namespace sarad::llm {
namespace {

// "yes", "no" or "" for a token or answer, ignoring spaces, punctuation and case.
std::string label_of(const std::string& token) {
  std::string t;
  for (char ch : token) {
    if (std::isalpha(static_cast<unsigned char>(ch))) t += static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  }
  return t == "yes" || t == "no" ? t : "";
}

}  // namespace

std::optional<YesNo> yes_probability(const Completion& completion) {
  double p_yes = 0, p_no = 0, lowest = 0;
  bool any_yes = false, any_no = false;
  if (!completion.logprobs.empty()) {
    const TokenLogprobs& first = completion.logprobs.front();
    std::vector<std::pair<std::string, double>> alternatives = first.top;
    if (alternatives.empty()) alternatives.emplace_back(first.token, first.logprob);
    lowest = alternatives.front().second;
    for (const auto& [token, logprob] : alternatives) {
      lowest = std::min(lowest, logprob);
      const std::string label = label_of(token);
      if (label == "yes") {
        p_yes += std::exp(logprob);
        any_yes = true;
      } else if (label == "no") {
        p_no += std::exp(logprob);
        any_no = true;
      }
    }
  }
  if (any_yes || any_no) {
    if (!any_yes) p_yes = std::exp(lowest);
    if (!any_no) p_no = std::exp(lowest);
    return YesNo{p_yes / (p_yes + p_no), false};
  }
  const std::string label = label_of(completion.text);
  if (label.empty()) return std::nullopt;
  return YesNo{label == "yes" ? 1.0 : 0.0, true};
}

Completion ask_yes_no(Client& client, const std::string& system, const std::string& question, const std::string& model,
                      int alternatives) {
  if (client.settings().predictor_endpoint == PredictorEndpoint::kCompletions) {
    const std::string head = system.empty() ? "" : system + "\n\n";
    return client.complete(head + question + "\nAnswer:", 1, alternatives, model);
  }
  std::vector<Message> messages;
  if (!system.empty()) messages.push_back({"system", system});
  messages.push_back({"user", question});
  return client.chat({messages, 1, alternatives, model});
}

}  // namespace sarad::llm
