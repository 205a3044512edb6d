#pragma once
/// \file "Did you mean" hints: the candidate nearest to a misspelt name (a model-file key,
/// a state given to --signal).

#include <algorithm>
#include <cstddef>
#include <string>
#include <string_view>

namespace shimmy::io {

/// Levenshtein distance: the fewest insertions, deletions and substitutions from a to b.
[[nodiscard]] std::size_t edit_distance(std::string_view a, std::string_view b);

/// The candidate nearest to `name` when it is a plausible misspelling (at most two edits,
/// and fewer than half the name's letters); empty otherwise, and for `name` itself.
template <typename Range>
[[nodiscard]] std::string nearest_name(const std::string& name, const Range& candidates) {
  std::string best;
  std::size_t best_d = std::min<std::size_t>(3, (name.size() + 1) / 2);
  for (const auto& c : candidates) {
    const std::string candidate(c);
    if (candidate == name) continue;
    const std::size_t d = edit_distance(name, candidate);
    if (d < best_d) {
      best_d = d;
      best = candidate;
    }
  }
  return best;
}

}  // namespace shimmy::io
