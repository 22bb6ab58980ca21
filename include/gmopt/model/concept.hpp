#pragma once
// The model concept: what every solver in gmopt takes. TableModel, ParametricModel (Potts, truncated) and
// FunctorModel model it; a user type that provides the same members works too, without copying.
//
//   M::value_type                        energy type (double, float)
//   M::graph_type                        Graph or CompleteGraph (see graph/graph.hpp for the graph concept)
//   M::pairwise_kind                     PairwiseKind, a compile-time constant
//   m.num_nodes(), m.num_edges()
//   m.num_labels(u), m.max_labels()
//   m.graph()                            edges u < v
//   m.constant()                         the energy's constant term
//   m.unary(u, l)                        theta_u(l), may be +inf
//   m.pairwise(e, lu, lv)                theta_uv(lu, lv) for e = (u, v), u < v, lu the label of u; may be +inf
// and optionally m.pairwise_between(u, v, lu, lv) (costs from node data) or m.pairwise_at(e, u, v, lu, lv) (views
// that forward to another model); solvers call pairwise_cost(), which picks the cheapest.
// and, for the parametric kinds and tables, m.pairwise_function(e) returns the edge's Potts / TruncatedLinear /
// TruncatedQuadratic / TableView object.

#include <type_traits>
#include <utility>

#include "gmopt/model/pairwise_functions.hpp"

namespace gmopt {

template <class M>
inline constexpr PairwiseKind pairwise_kind_v = std::decay_t<M>::pairwise_kind;

/// Value type of a model.
template <class M>
using value_type_t = typename std::decay_t<M>::value_type;

namespace detail {
template <class M, class = void>
struct has_pairwise_between : std::false_type {};
template <class M>
struct has_pairwise_between<M, std::void_t<decltype(std::declval<const M&>().pairwise_between(0u, 1u, 0u, 0u))>>
    : std::true_type {};
template <class M, class = void>
struct has_pairwise_at : std::false_type {};
template <class M>
struct has_pairwise_at<M, std::void_t<decltype(std::declval<const M&>().pairwise_at(0u, 0u, 1u, 0u, 0u))>>
    : std::true_type {};

template <class M, class = void>
struct has_pairwise_table : std::false_type {};
template <class M>
struct has_pairwise_table<M, std::void_t<decltype(std::declval<const M&>().pairwise_table(
                                 0u, 1u, static_cast<typename M::value_type*>(nullptr)))>> : std::true_type {};
/// Models that keep their unaries in contiguous rows, as a UnaryTable does: unaries().row(u) points at u's costs.
template <class M, class = void>
struct has_unary_rows : std::false_type {};
template <class M>
struct has_unary_rows<M, std::void_t<decltype(std::declval<const M&>().unaries().row(0u))>>
    : std::is_convertible<decltype(std::declval<const M&>().unaries().row(0u)), const typename M::value_type*> {};
/// Models whose edges name their shared tables by dense ids (table_id(e) < num_tables()), as TableModel does.
template <class M, class = void>
struct has_table_ids : std::false_type {};
template <class M>
struct has_table_ids<M, std::void_t<decltype(std::declval<const M&>().table_id(0u)),
                                    decltype(std::declval<const M&>().num_tables())>> : std::true_type {};
/// Models that hand out each edge's function object (the parametric kinds and tables): m.pairwise_function(e).
template <class M, class = void>
struct has_pairwise_function : std::false_type {};
template <class M>
struct has_pairwise_function<M, std::void_t<decltype(std::declval<const M&>().pairwise_function(0u))>> : std::true_type {};
template <class M, class = void>
struct has_pairwise_min_convolve : std::false_type {};
template <class M>
struct has_pairwise_min_convolve<M, std::enable_if_t<M::has_min_convolve>> : std::true_type {};
}  // namespace detail

/// theta_uv(lu, lv) for the edge e joining u < v. Models that are views of another model provide
/// pairwise_at(e, u, v, lu, lv), which takes both the edge and its nodes and so can hand them to the parent without a
/// lookup; functor models provide the node-based pairwise_between; the rest answer pairwise(e, lu, lv).
template <class M>
value_type_t<M> pairwise_cost(const M& m, EdgeId e, NodeId u, NodeId v, Label lu, Label lv) {
  if constexpr (detail::has_pairwise_at<M>::value) {
    return m.pairwise_at(e, u, v, lu, lv);
  } else if constexpr (detail::has_pairwise_between<M>::value) {
    (void)e;
    return m.pairwise_between(u, v, lu, lv);
  } else {
    (void)u;
    (void)v;
    return m.pairwise(e, lu, lv);
  }
}

/// theta_uv with u's label first, whichever end of the edge e has the smaller id (solvers that walk a node's
/// neighbours see both orientations).
template <class M>
value_type_t<M> pairwise_cost_oriented(const M& m, EdgeId e, NodeId u, NodeId v, Label lu, Label lv) {
  return u < v ? pairwise_cost(m, e, u, v, lu, lv) : pairwise_cost(m, e, v, u, lv, lu);
}

}  // namespace gmopt
