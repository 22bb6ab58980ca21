#pragma once
// Energy of a labelling and validation of a labelling, for any model of the model concept.

#include <cmath>
#include <cstddef>
#include <string>

#include "gmopt/core/error.hpp"
#include "gmopt/core/types.hpp"
#include "gmopt/detail/exact_sum.hpp"
#include "gmopt/model/concept.hpp"

namespace gmopt {

/// Throws ModelError unless x has one label per node, each within the node's label range.
template <class M>
void validate_labeling(const M& m, const Labeling& x) {
  if (x.size() != m.num_nodes())
    throw ModelError("labeling has " + std::to_string(x.size()) + " labels, model has " + std::to_string(m.num_nodes()) +
                     " nodes");
  for (std::size_t u = 0; u < x.size(); ++u)
    if (x[u] >= m.num_labels(static_cast<NodeId>(u)))
      throw ModelError("label " + std::to_string(x[u]) + " of node " + std::to_string(u) + " is out of range [0, " +
                       std::to_string(m.num_labels(static_cast<NodeId>(u))) + ")");
}

/// Each node's label of least unary cost (ties: the smallest label): the start of ICM and the move-making solvers.
template <class M>
Labeling unary_argmin_labeling(const M& m) {
  Labeling x(m.num_nodes(), 0);
  for (std::size_t u = 0; u < x.size(); ++u) {
    const auto uu = static_cast<NodeId>(u);
    for (Label l = 1; l < m.num_labels(uu); ++l)
      if (m.unary(uu, l) < m.unary(uu, x[u])) x[u] = l;
  }
  return x;
}

/// E(x) = const + sum_u theta_u(x_u) + sum_uv theta_uv(x_u, x_v); +inf when x violates a hard constraint.
/// Validates x first. The sum is exact (detail::ExactSum) and rounded once, so it does not depend on the order of
/// the terms, and a huge finite cost (a hard constraint written as 1e20) does not swallow the small ones.
/// Throws ModelError if a cost is NaN (possible only with a functor model).
template <class M>
value_type_t<M> energy(const M& m, const Labeling& x) {
  using T = value_type_t<M>;
  validate_labeling(m, x);
  detail::ExactSum<T> sum;
  auto add = [&](T v) {
    if (std::isnan(v)) throw ModelError("energy: a cost of the model is NaN");
    sum.add(v);
  };
  add(static_cast<T>(m.constant()));
  const std::size_t n = m.num_nodes();
  for (std::size_t u = 0; u < n; ++u) add(static_cast<T>(m.unary(static_cast<NodeId>(u), x[u])));
  const auto& g = m.graph();
  for (std::size_t uu = 0; uu < n; ++uu) {
    const auto u = static_cast<NodeId>(uu);
    for (const auto& nb : g.neighbours(u)) {
      if (nb.node <= u) continue;
      add(static_cast<T>(pairwise_cost(m, nb.edge, u, nb.node, x[u], x[nb.node])));
    }
  }
  const T e = sum.value();
  if (std::isnan(e)) throw ModelError("energy: the labelling has both a +inf and a -inf cost");
  return e;
}

}  // namespace gmopt
