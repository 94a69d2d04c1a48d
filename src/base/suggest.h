// Spelling help for error messages.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace sarad {

// The candidate closest to `word` by edit distance, or "" when none is
// within a third of the word's length (at least 2 edits).
std::string closest_match(std::string_view word, const std::vector<std::string>& candidates);

// " (did you mean 'x'?)" or "" when nothing is close.
std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates);

}  // namespace sarad
