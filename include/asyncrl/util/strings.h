// Small string helpers shared by the env registry and the config code.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace asyncrl {

// Levenshtein edit distance: the fewest single-character insertions, deletions and
// substitutions that turn a into b. Case-sensitive; O(|a|*|b|) time, O(|b|) memory.
std::size_t Levenshtein(std::string_view a, std::string_view b);

// The candidate closest to query by edit distance, ignoring ASCII case, for "did you
// mean ...?" messages. Returns "" when candidates is empty or no candidate is plausibly
// a misspelling (distance above max(2, |query| / 2)). Ties go to the earlier candidate.
std::string NearestMatch(const std::string& query, const std::vector<std::string>& candidates);

}  // namespace asyncrl
