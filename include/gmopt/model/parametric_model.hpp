#pragma once
// A dense model whose pairwise terms are all of one parametric kind (Potts, TruncatedLinear, TruncatedQuadratic),
// with per-edge parameters. Solvers see the kind at compile time (Model::pairwise_kind) and use O(L) messages.
//
//   PottsModel<T>, TruncatedLinearModel<T>, TruncatedQuadraticModel<T>
//   ArrayModel<F, T>   the same over a UnaryArray: unaries the caller owns, not copied; with F = TableView<T> the
//                      pairwise tables may be the caller's too (one view per edge)
//
// Unary costs may be +inf; pairwise parameters are validated by the function's validate().

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "gmopt/core/error.hpp"
#include "gmopt/core/types.hpp"
#include "gmopt/graph/graph.hpp"
#include "gmopt/model/pairwise_functions.hpp"
#include "gmopt/model/unary_table.hpp"

namespace gmopt {

template <class F, class T = Energy, class Unaries = UnaryTable<T>>
class ParametricModel {
 public:
  using value_type = T;
  using graph_type = Graph;
  using function_type = F;
  static constexpr PairwiseKind pairwise_kind = F::kind;

  ParametricModel() = default;

  /// One function per edge of `graph`, in edge-id order.
  ParametricModel(Unaries unaries, Graph graph, std::vector<F> functions, T constant = T(0))
      : unary_(std::move(unaries)), graph_(std::move(graph)), functions_(std::move(functions)), constant_(constant) {
    if (unary_.num_nodes() != graph_.num_nodes())
      throw ModelError("ParametricModel: " + std::to_string(unary_.num_nodes()) + " unary rows for a graph of " +
                       std::to_string(graph_.num_nodes()) + " nodes");
    if (functions_.size() != graph_.num_edges())
      throw ModelError("ParametricModel: " + std::to_string(functions_.size()) + " functions for " +
                       std::to_string(graph_.num_edges()) + " edges");
    for (std::size_t e = 0; e < functions_.size(); ++e) {
      if constexpr (F::kind == PairwiseKind::table) {
        const Edge& ed = graph_.edge(static_cast<EdgeId>(e));
        if (functions_[e].rows != unary_.num_labels(ed.u) || functions_[e].cols != unary_.num_labels(ed.v))
          throw ModelError("edge " + std::to_string(e) + ": a " + std::to_string(functions_[e].rows) + " x " +
                           std::to_string(functions_[e].cols) + " table for nodes with " +
                           std::to_string(unary_.num_labels(ed.u)) + " and " + std::to_string(unary_.num_labels(ed.v)) +
                           " labels");
      }
      try {
        functions_[e].validate();
      } catch (const ModelError& err) {
        throw ModelError("edge " + std::to_string(e) + ": " + err.what());
      }
    }
    if (!is_valid_cost(constant_)) throw ModelError("ParametricModel: invalid constant term");
  }

  /// The same function on every edge.
  ParametricModel(Unaries unaries, Graph graph, F function, T constant = T(0))
      : ParametricModel(std::move(unaries), graph, std::vector<F>(graph.num_edges(), function), constant) {}

  std::size_t num_nodes() const noexcept { return unary_.num_nodes(); }
  std::size_t num_edges() const noexcept { return graph_.num_edges(); }
  Label num_labels(NodeId u) const { return unary_.num_labels(u); }
  Label max_labels() const noexcept { return unary_.max_labels(); }
  const Graph& graph() const noexcept { return graph_; }
  T constant() const noexcept { return constant_; }

  T unary(NodeId u, Label l) const { return unary_(u, l); }
  const Unaries& unaries() const noexcept { return unary_; }
  Unaries& mutable_unaries() noexcept { return unary_; }
  T pairwise(EdgeId e, Label lu, Label lv) const { return functions_[e](lu, lv); }
  const F& pairwise_function(EdgeId e) const { return functions_[e]; }
  std::size_t memory_bytes() const noexcept { return unary_.memory_bytes() + functions_.capacity() * sizeof(F); }

 private:
  Unaries unary_;
  Graph graph_;
  std::vector<F> functions_;
  T constant_ = T(0);
};

template <class F, class T = Energy>
using ArrayModel = ParametricModel<F, T, UnaryArray<T>>;
template <class T = Energy>
using PottsModel = ParametricModel<Potts<T>, T>;
template <class T = Energy>
using TruncatedLinearModel = ParametricModel<TruncatedLinear<T>, T>;
template <class T = Energy>
using TruncatedQuadraticModel = ParametricModel<TruncatedQuadratic<T>, T>;

}  // namespace gmopt
