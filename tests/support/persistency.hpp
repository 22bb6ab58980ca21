#pragma once
// Checks of partial optimality against the list of all optima (from gmopt::all_optima).

#include <algorithm>
#include <vector>

#include "gmopt/core/types.hpp"

namespace gmopt::test {

/// x takes every label that p fixes.
inline bool agrees(const Labeling& x, const PartialLabeling& p) {
  for (std::size_t u = 0; u < p.size(); ++u)
    if (p[u] != PartialLabel::unlabeled && x[u] != static_cast<Label>(p[u])) return false;
  return true;
}

/// Some optimum agrees with every labelled node of p at once (p is partially optimal).
inline bool partially_optimal(const std::vector<Labeling>& optima, const PartialLabeling& p) {
  return std::any_of(optima.begin(), optima.end(), [&](const Labeling& x) { return agrees(x, p); });
}

}  // namespace gmopt::test
