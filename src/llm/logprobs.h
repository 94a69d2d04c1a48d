// Probabilities from logprobs (spec llm-rag-safety.md s.2.5).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "llm/types.h"

namespace sarad::llm {

struct YesNo {
  double p_yes = 0.5;   // P(yes) = p_yes / (p_yes + p_no)
  bool from_text = false;  // neither label among the alternatives: read from the text (0 or 1)
};

// P(yes) from the first generated token's alternatives: the mass of "yes",
// "Yes", " yes", "YES" against the same forms of "no". A label missing from
// the list gets at most the lowest listed probability. With neither listed,
// the answer's text decides; std::nullopt when that is neither yes nor no.
std::optional<YesNo> yes_probability(const Completion& completion);

}  // namespace sarad::llm
