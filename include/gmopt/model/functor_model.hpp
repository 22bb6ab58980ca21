#pragma once
// A model whose costs are computed on the fly by user callables; nothing per edge is stored. This is the model for
// energies whose pairwise cost is a function of node data (e.g. the pose CRF, whose cost compares 3D distances), and
// the only way to put a fully connected model on many nodes: over a CompleteGraph it needs O(n) memory, not O(n^2).
//
// What the callables must provide:
//   unary(NodeId u, Label l) -> T                          theta_u(l)
//   pairwise(NodeId u, NodeId v, Label lu, Label lv) -> T  theta_uv(lu, lv), always called with u < v
// Optionally, the pairwise callable may also provide
//   table(NodeId a, NodeId b, T* out) const   out[i * L_b + j] = cost of x_a = i, x_b = j, for all labels
// a whole-table fill that can be vectorised. It is called with the edge's nodes in EITHER order (rows are always
// the labels of the first argument), so a solver sending a message from v to u needs no transpose. Solvers that
// need whole tables (TRW-S) call it once per edge instead of L_a * L_b scalar calls.
// and
//   min_convolve(NodeId from, NodeId to, const T* h, T* out) const
//     out[j] = min_i [ h[i] + theta(x_from = i, x_to = j) ]   for every label j of `to`
// the min-sum product that message passing computes per message (h may hold +inf, never NaN; out[j] is +inf when
// every term is). It is called with the edge's nodes in either order. A callable that knows its cost's structure can
// do far better here than any table (no table is written, labels that cannot win are skipped); TRW-S uses it in
// place of table() when both exist. It must give what the table would give (tests compare the two).
// Both may return +inf; they must never return NaN or -inf (energy() throws if a sum turns NaN). They must be pure
// (same arguments, same value) and, for use from several threads, safe to call concurrently.
// GraphT is Graph (explicit sparse) or CompleteGraph (implicit).

#include <algorithm>
#include <cstddef>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "gmopt/core/error.hpp"
#include "gmopt/core/types.hpp"
#include "gmopt/graph/complete_graph.hpp"
#include "gmopt/graph/graph.hpp"
#include "gmopt/model/pairwise_functions.hpp"

namespace gmopt {

namespace detail {
template <class F, class T, class = void>
struct has_table_fill : std::false_type {};
template <class F, class T>
struct has_table_fill<F, T, std::void_t<decltype(std::declval<const F&>().table(0u, 1u, static_cast<T*>(nullptr)))>>
    : std::true_type {};
template <class F, class T, class = void>
struct has_min_convolve_fill : std::false_type {};
template <class F, class T>
struct has_min_convolve_fill<F, T, std::void_t<decltype(std::declval<const F&>().min_convolve(
                                        0u, 1u, static_cast<const T*>(nullptr), static_cast<T*>(nullptr)))>>
    : std::true_type {};
}  // namespace detail

template <class GraphT, class UnaryFn, class PairwiseFn, class T = Energy>
class FunctorModel {
 public:
  using value_type = T;
  using graph_type = GraphT;
  static constexpr PairwiseKind pairwise_kind = PairwiseKind::functor;

  FunctorModel(GraphT graph, std::vector<Label> num_labels, UnaryFn unary, PairwiseFn pairwise, T constant = T(0))
      : graph_(std::move(graph)),
        num_labels_(std::move(num_labels)),
        unary_(std::move(unary)),
        pairwise_(std::move(pairwise)),
        constant_(constant) {
    if (num_labels_.size() != graph_.num_nodes())
      throw ModelError("FunctorModel: " + std::to_string(num_labels_.size()) + " label counts for a graph of " +
                       std::to_string(graph_.num_nodes()) + " nodes");
    for (std::size_t u = 0; u < num_labels_.size(); ++u) {
      if (num_labels_[u] == 0) throw ModelError("FunctorModel: node " + std::to_string(u) + " has no labels");
      max_labels_ = std::max(max_labels_, num_labels_[u]);
    }
    if (!is_valid_cost(constant_)) throw ModelError("FunctorModel: invalid constant term");
  }

  std::size_t num_nodes() const noexcept { return num_labels_.size(); }
  std::size_t num_edges() const noexcept { return graph_.num_edges(); }
  Label num_labels(NodeId u) const { return num_labels_[u]; }
  Label max_labels() const noexcept { return max_labels_; }
  const GraphT& graph() const noexcept { return graph_; }
  T constant() const noexcept { return constant_; }

  T unary(NodeId u, Label l) const { return unary_(u, l); }
  T pairwise(EdgeId e, Label lu, Label lv) const {
    const Edge ed = graph_.edge(e);
    return pairwise_(ed.u, ed.v, lu, lv);
  }
  /// theta_uv for a known pair u < v: saves the edge lookup when the caller already has both nodes.
  T pairwise_between(NodeId u, NodeId v, Label lu, Label lv) const { return pairwise_(u, v, lu, lv); }

  /// out[i * L_b + j] = cost of x_a = i, x_b = j on the edge {a, b}, a and b in either order; through the callable's
  /// table() where it has one.
  void pairwise_table(NodeId a, NodeId b, T* out) const {
    if constexpr (detail::has_table_fill<PairwiseFn, T>::value) {
      pairwise_.table(a, b, out);
    } else {
      const Label la = num_labels_[a], lb = num_labels_[b];
      for (Label i = 0; i < la; ++i)
        for (Label j = 0; j < lb; ++j)
          out[static_cast<std::size_t>(i) * lb + j] = a < b ? pairwise_(a, b, i, j) : pairwise_(b, a, j, i);
    }
  }

  /// Whether the callable has min_convolve() (see the file comment); pairwise_min_convolve() needs it.
  static constexpr bool has_min_convolve = detail::has_min_convolve_fill<PairwiseFn, T>::value;
  /// out[j] = min_i [ h[i] + theta(x_from = i, x_to = j) ], from and to the two ends of an edge in either order.
  void pairwise_min_convolve(NodeId from, NodeId to, const T* h, T* out) const {
    static_assert(has_min_convolve, "the pairwise callable has no min_convolve(from, to, h, out)");
    pairwise_.min_convolve(from, to, h, out);
  }

  const UnaryFn& unary_function() const noexcept { return unary_; }
  const PairwiseFn& pairwise_callable() const noexcept { return pairwise_; }

 private:
  GraphT graph_;
  std::vector<Label> num_labels_;
  UnaryFn unary_;
  PairwiseFn pairwise_;
  T constant_;
  Label max_labels_ = 0;
};

/// Deduces the callable types: `auto m = make_functor_model(CompleteGraph(n), labels, unary, pairwise);`
template <class T = Energy, class GraphT, class UnaryFn, class PairwiseFn>
FunctorModel<GraphT, UnaryFn, PairwiseFn, T> make_functor_model(GraphT graph, std::vector<Label> num_labels,
                                                                UnaryFn unary, PairwiseFn pairwise) {
  return FunctorModel<GraphT, UnaryFn, PairwiseFn, T>(std::move(graph), std::move(num_labels), std::move(unary),
                                                      std::move(pairwise));
}

}  // namespace gmopt
