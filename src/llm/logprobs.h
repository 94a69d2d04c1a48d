// Probabilities from logprobs (spec llm-rag-safety.md s.2.5).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "llm/types.h"

namespace sarad::llm {

class Client;

struct YesNo {
  double p_yes = 0.5;   // P(yes) = p_yes / (p_yes + p_no)
  bool from_text = false;  // neither label among the alternatives: read from the text (0 or 1)
};

// P(yes) from the first generated token's alternatives: the mass of "yes",
// "Yes", " yes", "YES" against the same forms of "no". A label missing from
// the list gets at most the lowest listed probability. With neither listed,
// the answer's text decides; std::nullopt when that is neither yes nor no.
std::optional<YesNo> yes_probability(const Completion& completion);

// A yes/no question for one token and its `alternatives` logprobs, asked of
// `model` the way the settings' predictor_endpoint says: "chat" (a system
// message unless `system` is empty, then the question) or "completions" (the
// same text as one prompt ending in "Answer:"). Throws llm::Failure.
Completion ask_yes_no(Client& client, const std::string& system, const std::string& question, const std::string& model,
                      int alternatives);

}  // namespace sarad::llm
