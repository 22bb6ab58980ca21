#pragma once
// The size of a model's small costs, the yardstick for the solvers' rounding margins (solvers/result.hpp).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "gmopt/core/types.hpp"
#include "gmopt/model/concept.hpp"

namespace gmopt {

namespace detail {

/// The 10th percentile of the nonzero finite |values| of `entries` (reordered); 0 when there are none.
inline double small_cost_of(std::vector<double>& entries) {
  const auto last = std::remove_if(entries.begin(), entries.end(), [](double c) { return c == 0 || std::isinf(c); });
  entries.erase(last, entries.end());
  if (entries.empty()) return 0;
  for (double& c : entries) c = std::abs(c);
  const auto at = entries.begin() + static_cast<std::ptrdiff_t>(entries.size() / 10);
  std::nth_element(entries.begin(), at, entries.end());
  return *at;
}

}  // namespace detail

/// The size of a model's small costs: the 10th percentile of the nonzero finite |entries| of up to `samples` evenly
/// spaced terms (the unaries, then the edges); 0 for a model without such entries. A percentile, not the median, so
/// that hard constraints written as huge finite costs, even on most entries, do not set the yardstick. Costs
/// O(samples * L^2) evaluations, whatever the model's size.
template <class M>
double small_cost_scale(const M& m, std::size_t samples = 4096) {
  const std::size_t n = m.num_nodes(), terms = n + m.num_edges();
  const std::size_t step = std::max<std::size_t>(1, terms / samples);
  std::vector<double> entries;
  for (std::size_t t = 0; t < terms; t += step) {
    if (t < n) {
      const auto u = static_cast<NodeId>(t);
      for (Label l = 0; l < m.num_labels(u); ++l) entries.push_back(static_cast<double>(m.unary(u, l)));
    } else {
      const auto e = static_cast<EdgeId>(t - n);
      const auto ed = m.graph().edge(e);
      for (Label a = 0; a < m.num_labels(ed.u); ++a)
        for (Label b = 0; b < m.num_labels(ed.v); ++b)
          entries.push_back(static_cast<double>(pairwise_cost(m, e, ed.u, ed.v, a, b)));
    }
  }
  return detail::small_cost_of(entries);
}

/// A rounding margin is too coarse for the model when it exceeds this share of its small costs.
inline constexpr double kPrecisionLimit = 1e-3;

/// The rounding margin of a bound summed in a type of machine epsilon `eps` from numbers of total magnitude
/// `magnitude` (solvers/result.hpp).
inline double rounding_margin(double magnitude, double eps) { return 16 * eps * magnitude; }

}  // namespace gmopt
