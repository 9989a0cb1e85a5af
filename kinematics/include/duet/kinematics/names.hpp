#pragma once
/// Suggestions for mistyped names (JSON fields, options, subcommands): the nearest known name by edit distance,
/// for messages like "unknown field (expected a, b or c); did you mean 'b'?". Not a hot path; reentrant.
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace duet {

/// Optimal-string-alignment distance between `a` and `b`, ignoring ASCII case: the fewest insertions,
/// deletions, substitutions and swaps of two adjacent characters ("plna" -> "plan" is 1).
[[nodiscard]] std::size_t editDistance(std::string_view a, std::string_view b);

/// The candidate nearest to `word` when it is close enough to be a likely typo (at most max(1, |word| / 3)
/// edits, and fewer edits than |word|), else "". Ties go to the earlier candidate.
[[nodiscard]] std::string closestName(std::string_view word, const std::vector<std::string>& candidates);

/// "; did you mean 'x'?" for closestName(word, candidates) = x, else "".
[[nodiscard]] std::string didYouMean(std::string_view word, const std::vector<std::string>& candidates);

/// The names joined as "a, b or c" (`last` between the last two).
[[nodiscard]] std::string joinNames(const std::vector<std::string>& names, std::string_view last = " or ");

}  // namespace duet
