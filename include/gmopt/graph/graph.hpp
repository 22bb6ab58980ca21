#pragma once
// Undirected graphs for pairwise models.
//
// Graph concept (what solvers use; both Graph and CompleteGraph model it):
//   g.num_nodes(), g.num_edges()
//   g.edge(e)         -> Edge{u, v} with u < v
//   g.neighbours(u)   -> forward range of Neighbour{node, edge}, sorted by node
//   g.degree(u)
// Edge ids are stable: they are the order in which edges were given to the constructor.

#include <algorithm>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "gmopt/core/error.hpp"
#include "gmopt/core/types.hpp"

namespace gmopt {

/// An undirected edge, stored with u < v.
struct Edge {
  NodeId u = kInvalidNode;
  NodeId v = kInvalidNode;
  friend bool operator==(const Edge& a, const Edge& b) { return a.u == b.u && a.v == b.v; }
};

/// One entry of a node's adjacency: the neighbouring node and the id of the edge joining them.
struct Neighbour {
  NodeId node = kInvalidNode;
  EdgeId edge = kInvalidEdge;
};

/// A contiguous view of a node's adjacency list.
class NeighbourRange {
 public:
  NeighbourRange(const Neighbour* first, const Neighbour* last) : first_(first), last_(last) {}
  const Neighbour* begin() const { return first_; }
  const Neighbour* end() const { return last_; }
  std::size_t size() const { return static_cast<std::size_t>(last_ - first_); }
  bool empty() const { return first_ == last_; }
  const Neighbour& operator[](std::size_t i) const { return first_[i]; }

 private:
  const Neighbour* first_;
  const Neighbour* last_;
};

/// Sparse undirected graph in compressed sparse row form. Immutable once built.
/// Self-loops and repeated edges are rejected (ModelError): models that accumulate repeated factors merge them before
/// building the graph.
class Graph {
 public:
  Graph() = default;

  /// Builds the graph on `num_nodes` nodes from an edge list. An edge given as (v, u) with v > u is stored as (u, v);
  /// edge ids follow the order of `edges`.
  Graph(std::size_t num_nodes, std::vector<Edge> edges) : num_nodes_(num_nodes), edges_(std::move(edges)) {
    if (num_nodes_ >= kInvalidNode) throw ModelError("Graph: too many nodes (" + std::to_string(num_nodes_) + ")");
    if (edges_.size() >= kInvalidEdge) throw ModelError("Graph: too many edges (" + std::to_string(edges_.size()) + ")");
    std::vector<std::size_t> degree(num_nodes_ + 1, 0);
    for (std::size_t e = 0; e < edges_.size(); ++e) {
      Edge& ed = edges_[e];
      if (ed.u >= num_nodes_ || ed.v >= num_nodes_) {
        throw ModelError("Graph: edge " + std::to_string(e) + " (" + std::to_string(ed.u) + ", " +
                         std::to_string(ed.v) + ") refers to a node outside [0, " + std::to_string(num_nodes_) + ")");
      }
      if (ed.u == ed.v) throw ModelError("Graph: edge " + std::to_string(e) + " is a self-loop on node " + std::to_string(ed.u));
      if (ed.u > ed.v) std::swap(ed.u, ed.v);
      ++degree[ed.u + 1];
      ++degree[ed.v + 1];
    }
    offsets_.assign(num_nodes_ + 1, 0);
    for (std::size_t u = 0; u < num_nodes_; ++u) offsets_[u + 1] = offsets_[u] + degree[u + 1];
    adjacency_.resize(offsets_[num_nodes_]);
    std::vector<std::size_t> fill(offsets_.begin(), offsets_.end() - 1);
    for (std::size_t e = 0; e < edges_.size(); ++e) {
      const Edge ed = edges_[e];
      adjacency_[fill[ed.u]++] = Neighbour{ed.v, static_cast<EdgeId>(e)};
      adjacency_[fill[ed.v]++] = Neighbour{ed.u, static_cast<EdgeId>(e)};
    }
    for (std::size_t u = 0; u < num_nodes_; ++u) {
      auto first = adjacency_.begin() + static_cast<std::ptrdiff_t>(offsets_[u]);
      auto last = adjacency_.begin() + static_cast<std::ptrdiff_t>(offsets_[u + 1]);
      std::sort(first, last, [](const Neighbour& a, const Neighbour& b) { return a.node < b.node; });
      auto dup = std::adjacent_find(first, last, [](const Neighbour& a, const Neighbour& b) { return a.node == b.node; });
      if (dup != last) {
        throw ModelError("Graph: edges " + std::to_string(dup->edge) + " and " + std::to_string((dup + 1)->edge) +
                         " both join nodes " + std::to_string(std::min<NodeId>(static_cast<NodeId>(u), dup->node)) +
                         " and " + std::to_string(std::max<NodeId>(static_cast<NodeId>(u), dup->node)));
      }
    }
  }

  std::size_t num_nodes() const noexcept { return num_nodes_; }
  std::size_t num_edges() const noexcept { return edges_.size(); }
  const Edge& edge(EdgeId e) const { return edges_[e]; }
  const std::vector<Edge>& edges() const noexcept { return edges_; }
  NeighbourRange neighbours(NodeId u) const {
    const Neighbour* base = adjacency_.data();
    return {base + offsets_[u], base + offsets_[u + 1]};
  }
  std::size_t degree(NodeId u) const { return offsets_[u + 1] - offsets_[u]; }

  /// Id of the edge joining u and v, or kInvalidEdge. O(log degree).
  EdgeId find_edge(NodeId u, NodeId v) const {
    const NeighbourRange r = neighbours(u);
    auto it = std::lower_bound(r.begin(), r.end(), v, [](const Neighbour& a, NodeId x) { return a.node < x; });
    return (it != r.end() && it->node == v) ? it->edge : kInvalidEdge;
  }

 private:
  std::size_t num_nodes_ = 0;
  std::vector<Edge> edges_;
  std::vector<std::size_t> offsets_{0};
  std::vector<Neighbour> adjacency_;
};

}  // namespace gmopt
