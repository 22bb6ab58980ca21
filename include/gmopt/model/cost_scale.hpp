#pragma once
// The size of a model's small costs, the yardstick for the solvers' rounding margins (solvers/result.hpp).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "gmopt/core/types.hpp"
#include "gmopt/model/concept.hpp"

namespace gmopt {

/// The size of a model's small costs: the 10th percentile of the nonzero finite |entries| of up to `samples` evenly
/// spaced terms (the unaries, then the edges); 0 for a model without such entries. A percentile, not the median, so
/// that hard constraints written as huge finite costs, even on most entries, do not set the yardstick. Costs
/// O(samples * L^2) evaluations, whatever the model's size.
template <class M>
double small_cost_scale(const M& m, std::size_t samples = 4096) {
  const std::size_t n = m.num_nodes(), terms = n + m.num_edges();
  const std::size_t step = std::max<std::size_t>(1, terms / samples);
  std::vector<double> entries;
  const auto take = [&](double c) {
    if (c != 0 && !std::isinf(c)) entries.push_back(std::abs(c));
  };
  for (std::size_t t = 0; t < terms; t += step) {
    if (t < n) {
      const auto u = static_cast<NodeId>(t);
      for (Label l = 0; l < m.num_labels(u); ++l) take(static_cast<double>(m.unary(u, l)));
    } else {
      const auto e = static_cast<EdgeId>(t - n);
      const auto ed = m.graph().edge(e);
      for (Label a = 0; a < m.num_labels(ed.u); ++a)
        for (Label b = 0; b < m.num_labels(ed.v); ++b) take(static_cast<double>(pairwise_cost(m, e, ed.u, ed.v, a, b)));
    }
  }
  if (entries.empty()) return 0;
  const auto at = entries.begin() + static_cast<std::ptrdiff_t>(entries.size() / 10);
  std::nth_element(entries.begin(), at, entries.end());
  return *at;
}

/// A rounding margin is too coarse for the model when it exceeds this share of its small costs.
inline constexpr double kPrecisionLimit = 1e-3;

}  // namespace gmopt
