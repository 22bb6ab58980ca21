#pragma once
// The model induced by a node subset V' (Michel et al. 2017, Definition 1): the nodes of V', every edge of the parent
// between two of them, the parent's costs unchanged. A light view: nothing is copied but the id maps (and, over a
// sparse parent graph, the induced edge list); costs are read from the parent on demand. to_table_model(view) makes a
// compact copy.
//
// Submodel node u' corresponds to parent node full_node(u'); the subset is sorted, so u' < v' exactly when their
// parent ids are ordered the same way and every edge keeps its orientation (and its tables their row order).
// Over a CompleteGraph parent the induced graph is the complete graph on |V'| nodes.

#include <algorithm>
#include <cstddef>
#include <string>
#include <type_traits>
#include <vector>

#include "gmopt/core/error.hpp"
#include "gmopt/core/types.hpp"
#include "gmopt/graph/complete_graph.hpp"
#include "gmopt/graph/graph.hpp"
#include "gmopt/model/concept.hpp"

namespace gmopt {

template <class M>
class InducedSubmodel {
  using ParentGraph = typename std::decay_t<M>::graph_type;
  static constexpr bool kComplete = std::is_same_v<ParentGraph, CompleteGraph>;

 public:
  using value_type = value_type_t<M>;
  using graph_type = std::conditional_t<kComplete, CompleteGraph, Graph>;
  static constexpr PairwiseKind pairwise_kind = pairwise_kind_v<M>;

  /// The submodel of `parent` on `nodes` (any order, no repeats). The parent must outlive the view.
  InducedSubmodel(const M& parent, std::vector<NodeId> nodes) : parent_(&parent), nodes_(std::move(nodes)) {
    std::sort(nodes_.begin(), nodes_.end());
    sub_.assign(parent.num_nodes(), kInvalidNode);
    for (std::size_t i = 0; i < nodes_.size(); ++i) {
      const NodeId u = nodes_[i];
      if (u >= parent.num_nodes())
        throw ModelError("InducedSubmodel: node " + std::to_string(u) + " is not a node of the model");
      if (sub_[u] != kInvalidNode) throw ModelError("InducedSubmodel: node " + std::to_string(u) + " given twice");
      sub_[u] = static_cast<NodeId>(i);
    }
    if constexpr (kComplete) {
      graph_ = CompleteGraph(nodes_.size());
    } else {
      std::vector<Edge> edges;
      for (std::size_t i = 0; i < nodes_.size(); ++i)
        for (const auto& nb : parent.graph().neighbours(nodes_[i])) {
          const NodeId j = sub_[nb.node];
          if (j != kInvalidNode && j > i) {
            edges.push_back(Edge{static_cast<NodeId>(i), j});
            parent_edge_.push_back(nb.edge);
          }
        }
      graph_ = Graph(nodes_.size(), std::move(edges));
    }
  }

  std::size_t num_nodes() const noexcept { return nodes_.size(); }
  std::size_t num_edges() const noexcept { return graph_.num_edges(); }
  Label num_labels(NodeId u) const { return parent_->num_labels(nodes_[u]); }
  Label max_labels() const {
    Label m = 1;
    for (NodeId u : nodes_) m = std::max(m, parent_->num_labels(u));
    return m;
  }
  const graph_type& graph() const noexcept { return graph_; }
  /// The parent's constant: with the nodes outside V' at label 0 in normal form, the energies then agree.
  value_type constant() const { return parent_->constant(); }
  value_type unary(NodeId u, Label l) const { return parent_->unary(nodes_[u], l); }
  value_type pairwise(EdgeId e, Label lu, Label lv) const {
    const Edge ed = graph_.edge(e);
    return pairwise_at(e, ed.u, ed.v, lu, lv);
  }
  /// theta for submodel edge e = (u, v): the parent's edge id comes from the induced edge list (sparse parent) or
  /// the complete graph's formula, never from a search.
  value_type pairwise_at(EdgeId e, NodeId u, NodeId v, Label lu, Label lv) const {
    const NodeId pu = nodes_[u], pv = nodes_[v];
    if constexpr (kComplete) {
      return pairwise_cost(*parent_, parent_->graph().edge_id(pu, pv), pu, pv, lu, lv);
    } else {
      return pairwise_cost(*parent_, parent_edge_[e], pu, pv, lu, lv);
    }
  }
  /// theta for two submodel nodes u < v (a search for the edge over a sparse parent).
  value_type pairwise_between(NodeId u, NodeId v, Label lu, Label lv) const {
    return pairwise_at(graph_.find_edge(u, v), u, v, lu, lv);
  }

  /// Parent id of submodel node u, and the submodel id of parent node v (kInvalidNode outside V').
  NodeId full_node(NodeId u) const { return nodes_[u]; }
  NodeId sub_node(NodeId v) const { return sub_[v]; }
  const std::vector<NodeId>& nodes() const noexcept { return nodes_; }

  /// A labelling of the submodel as one of the parent: nodes outside V' get label 0.
  Labeling lift(const Labeling& x) const {
    if (x.size() != nodes_.size()) throw ModelError("InducedSubmodel::lift: wrong labelling size");
    Labeling full(parent_->num_nodes(), 0);
    for (std::size_t i = 0; i < x.size(); ++i) full[nodes_[i]] = x[i];
    return full;
  }
  /// A partial labelling of the submodel as one of the parent: nodes outside V' are labelled zero (not unlabelled:
  /// that is what Proposition 1 and its corollary guarantee for them).
  PartialLabeling lift(const PartialLabeling& x) const {
    if (x.size() != nodes_.size()) throw ModelError("InducedSubmodel::lift: wrong labelling size");
    PartialLabeling full(parent_->num_nodes(), PartialLabel::zero);
    for (std::size_t i = 0; i < x.size(); ++i) full[nodes_[i]] = x[i];
    return full;
  }

 private:
  const M* parent_;
  std::vector<NodeId> nodes_;
  std::vector<NodeId> sub_;
  std::vector<EdgeId> parent_edge_;
  graph_type graph_;
};

}  // namespace gmopt
