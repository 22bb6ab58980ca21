#pragma once
// The complete graph on n nodes, implicit: O(1) memory, edges and adjacency computed on demand.
// Edge ids enumerate pairs u < v in lexicographic order: id(u, v) = u (2n - u - 1) / 2 + (v - u - 1).

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <string>

#include "gmopt/core/error.hpp"
#include "gmopt/core/types.hpp"
#include "gmopt/graph/graph.hpp"

namespace gmopt {

class CompleteGraph {
 public:
  /// Forward range over the neighbours of one node of the complete graph (all other nodes, ascending).
  class NeighbourSequence {
   public:
    class iterator {
     public:
      using iterator_category = std::forward_iterator_tag;
      using value_type = Neighbour;
      using difference_type = std::ptrdiff_t;
      using pointer = void;
      using reference = Neighbour;

      iterator() = default;
      iterator(const CompleteGraph* g, NodeId u, NodeId v) : g_(g), u_(u), v_(v) { skip_self(); }
      Neighbour operator*() const { return Neighbour{v_, g_->edge_id(u_, v_)}; }
      iterator& operator++() {
        ++v_;
        skip_self();
        return *this;
      }
      iterator operator++(int) {
        iterator old = *this;
        ++*this;
        return old;
      }
      friend bool operator==(const iterator& a, const iterator& b) { return a.v_ == b.v_; }
      friend bool operator!=(const iterator& a, const iterator& b) { return a.v_ != b.v_; }

     private:
      void skip_self() {
        if (g_ != nullptr && v_ == u_) ++v_;
      }
      const CompleteGraph* g_ = nullptr;
      NodeId u_ = 0;
      NodeId v_ = 0;
    };

    NeighbourSequence(const CompleteGraph* g, NodeId u) : g_(g), u_(u) {}
    iterator begin() const { return iterator(g_, u_, 0); }
    iterator end() const { return iterator(g_, u_, static_cast<NodeId>(g_->num_nodes())); }
    std::size_t size() const { return g_->num_nodes() - 1; }

   private:
    const CompleteGraph* g_;
    NodeId u_;
  };

  CompleteGraph() = default;
  explicit CompleteGraph(std::size_t num_nodes) : n_(num_nodes) {
    // Edge ids must fit EdgeId.
    if (n_ > 92000) throw ModelError("CompleteGraph: " + std::to_string(n_) + " nodes exceed the edge-id range");
  }

  std::size_t num_nodes() const noexcept { return n_; }
  std::size_t num_edges() const noexcept { return n_ < 2 ? 0 : n_ * (n_ - 1) / 2; }
  std::size_t degree(NodeId) const noexcept { return n_ == 0 ? 0 : n_ - 1; }
  NeighbourSequence neighbours(NodeId u) const { return NeighbourSequence(this, u); }

  /// Id of edge {u, v}, u != v, in either order.
  EdgeId edge_id(NodeId u, NodeId v) const noexcept {
    if (u > v) std::swap(u, v);
    const std::uint64_t uu = u;
    return static_cast<EdgeId>(uu * (2 * n_ - uu - 1) / 2 + (v - u - 1));
  }
  EdgeId find_edge(NodeId u, NodeId v) const noexcept { return u == v ? kInvalidEdge : edge_id(u, v); }

  /// Inverse of edge_id: the row u is the largest with first(u) <= e, found from the quadratic formula and corrected.
  Edge edge(EdgeId e) const noexcept {
    const double nn = static_cast<double>(n_);
    const double ee = static_cast<double>(e);
    auto first = [this](std::uint64_t u) { return u * (2 * n_ - u - 1) / 2; };
    double guess = std::floor(((2 * nn - 1) - std::sqrt((2 * nn - 1) * (2 * nn - 1) - 8 * ee)) / 2);
    std::uint64_t u = guess < 0 ? 0 : static_cast<std::uint64_t>(guess);
    while (u > 0 && first(u) > e) --u;
    while (u + 1 < n_ && first(u + 1) <= e) ++u;
    const std::uint64_t v = e - first(u) + u + 1;
    return Edge{static_cast<NodeId>(u), static_cast<NodeId>(v)};
  }

 private:
  std::size_t n_ = 0;
};

}  // namespace gmopt
