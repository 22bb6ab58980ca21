#pragma once
// The normal form of a binary pairwise model (Michel et al. 2017, Eq. 5, the condition of Proposition 1):
//   theta_uv(0, 0) = theta_uv(0, 1) = theta_uv(1, 0) = 0 on every edge.
// Any binary model with finite theta_uv(0,0), (0,1), (1,0) can be reparametrised into it without changing the energy
// of any labelling:
//   theta_uv(a, b) = A + (C - A) a + (B - A) b + (A + D - B - C) a b,   A, B, C, D = theta(0,0), (0,1), (1,0), (1,1)
// so A moves to the constant, C - A and B - A to the unaries' label 1, and A + D - B - C stays on (1, 1). The
// constant is the model's constant plus the sum of the A's: E_normal(x) = E(x) for every x, exactly up to rounding.
// theta(1,1) may be +inf; an infinite A, B or C has no normal form (ModelError).

#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "gmopt/core/error.hpp"
#include "gmopt/core/types.hpp"
#include "gmopt/graph/graph.hpp"
#include "gmopt/model/concept.hpp"
#include "gmopt/model/model_view.hpp"

namespace gmopt {

/// True if every node has two labels and every edge has theta(0,0) = theta(0,1) = theta(1,0) = 0.
template <class M>
bool is_normal_form(const M& m) {
  for (std::size_t u = 0; u < m.num_nodes(); ++u)
    if (m.num_labels(static_cast<NodeId>(u)) != 2) return false;
  for (std::size_t uu = 0; uu < m.num_nodes(); ++uu) {
    const auto u = static_cast<NodeId>(uu);
    for (const auto& nb : m.graph().neighbours(u)) {
      if (nb.node < u) continue;
      if (pairwise_cost(m, nb.edge, u, nb.node, 0, 0) != 0 || pairwise_cost(m, nb.edge, u, nb.node, 0, 1) != 0 ||
          pairwise_cost(m, nb.edge, u, nb.node, 1, 0) != 0)
        return false;
    }
  }
  return true;
}

/// A view of a binary model in normal form: same graph, unaries shifted, pairwise non-zero only at (1, 1).
/// Unary shifts and the constant are computed once (4 pairwise evaluations per edge); pairwise costs on demand.
template <class M>
class NormalFormView : public detail::BinaryModelView<M, NormalFormView<M>> {
 public:
  using value_type = value_type_t<M>;
  static constexpr PairwiseKind pairwise_kind = PairwiseKind::functor;

  explicit NormalFormView(const M& m) : detail::BinaryModelView<M, NormalFormView<M>>(m), shift_(m.num_nodes(), 0) {
    for (std::size_t u = 0; u < m.num_nodes(); ++u)
      if (m.num_labels(static_cast<NodeId>(u)) != 2)
        throw ModelError("normal form: node " + std::to_string(u) + " is not binary");
    long double c = m.constant();
    for (std::size_t uu = 0; uu < m.num_nodes(); ++uu) {
      const auto u = static_cast<NodeId>(uu);
      for (const auto& nb : m.graph().neighbours(u)) {
        const NodeId v = nb.node;
        if (v < u) continue;
        const double A = static_cast<double>(pairwise_cost(m, nb.edge, u, v, 0, 0));
        const double B = static_cast<double>(pairwise_cost(m, nb.edge, u, v, 0, 1));
        const double C = static_cast<double>(pairwise_cost(m, nb.edge, u, v, 1, 0));
        if (std::isinf(A) || std::isinf(B) || std::isinf(C))
          throw ModelError("normal form: edge (" + std::to_string(u) + ", " + std::to_string(v) +
                           ") has an infinite cost outside (1, 1)");
        c += A;
        shift_[u] += C - A;
        shift_[v] += B - A;
      }
    }
    constant_ = static_cast<value_type>(c);
  }

  value_type constant() const noexcept { return constant_; }
  value_type unary(NodeId u, Label l) const {
    return l == 0 ? this->m_->unary(u, 0) : static_cast<value_type>(this->m_->unary(u, 1) + shift_[u]);
  }
  /// A + D - B - C at (1, 1), zero elsewhere (e = (u, v), u < v).
  value_type pairwise_at(EdgeId e, NodeId u, NodeId v, Label a, Label b) const {
    if (a == 0 || b == 0) return 0;
    const M& m = *this->m_;
    const double D = static_cast<double>(pairwise_cost(m, e, u, v, 1, 1));
    if (std::isinf(D)) return infinity<value_type>();
    const double A = static_cast<double>(pairwise_cost(m, e, u, v, 0, 0));
    const double B = static_cast<double>(pairwise_cost(m, e, u, v, 0, 1));
    const double C = static_cast<double>(pairwise_cost(m, e, u, v, 1, 0));
    return static_cast<value_type>(A + D - B - C);
  }
  value_type pairwise_between(NodeId u, NodeId v, Label a, Label b) const {
    return pairwise_at(this->m_->graph().find_edge(u, v), u, v, a, b);
  }

 private:
  std::vector<double> shift_;
  value_type constant_ = 0;
};

}  // namespace gmopt
