#pragma once
// Boykov-Kolmogorov max-flow / min-cut (Y. Boykov and V. Kolmogorov, "An experimental comparison of min-cut/max-flow
// algorithms for energy minimization in vision", PAMI 2004).
//
// Two search trees, S from the source and T from the sink, grow through non-saturated residual arcs until they
// touch; the path found is augmented; the nodes it cut off (orphans) are re-attached to their tree or freed
// (adoption). Trees are kept between augmentations, which is what makes the algorithm fast on vision graphs. Parents
// are chosen by the distance-to-terminal heuristic with timestamps, as in the paper.
//
// Call order: add_node(s) / add_edge / add_terminal_weights, then maxflow(), then in_source_set(u). Capacities are a
// template parameter: integer types (exact) or floating point. Capacities must be finite and >= 0 (ModelError);
// callers with infinite costs cap them first (QPBO does, with a bound on any finite cut).
// Memory: per node 32 bytes + per arc pair 2 x (16 + sizeof(Cap)) bytes.
//
// The cut: after maxflow(), in_source_set(u) is true for the nodes reachable from the source in the residual graph
// (the minimum cut with the smallest source side).

#include <cstddef>
#include <cstdint>
#include <deque>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "gmopt/core/error.hpp"

namespace gmopt {

template <class Cap = double>
class BkMaxflow {
 public:
  using NodeIndex = std::uint32_t;
  using ArcIndex = std::uint32_t;

  BkMaxflow() = default;
  explicit BkMaxflow(std::size_t nodes, std::size_t edges_hint = 0) {
    add_nodes(nodes);
    arcs_.reserve(2 * edges_hint);
  }

  /// Adds n nodes, returns the index of the first.
  NodeIndex add_nodes(std::size_t n) {
    const auto first = static_cast<NodeIndex>(nodes_.size());
    if (nodes_.size() + n >= kNone) throw ModelError("BkMaxflow: too many nodes");
    nodes_.resize(nodes_.size() + n);
    return first;
  }
  std::size_t num_nodes() const noexcept { return nodes_.size(); }

  /// Capacities from the source (pay when u ends on the sink side) and to the sink (pay when u ends on the source
  /// side). Added to what u already has.
  void add_terminal_weights(NodeIndex u, Cap source_cap, Cap sink_cap) {
    check_cap(source_cap, "source capacity");
    check_cap(sink_cap, "sink capacity");
    check_node(u);
    // Only the difference matters for the flow; the smaller part is flow that must pass anyway.
    Node& n = nodes_[u];
    const Cap delta = n.tr_cap;  // > 0: residual to the source side; < 0: to the sink
    Cap s = source_cap, t = sink_cap;
    if (delta > 0) s += delta; else t -= delta;
    flow_ += s < t ? s : t;
    n.tr_cap = s - t;
  }

  /// Arc u -> v with capacity cap (paid when u is on the source side and v on the sink side) and v -> u with rev.
  void add_edge(NodeIndex u, NodeIndex v, Cap cap, Cap rev) {
    check_node(u);
    check_node(v);
    if (u == v) throw ModelError("BkMaxflow: self-loop on node " + std::to_string(u));
    check_cap(cap, "arc capacity");
    check_cap(rev, "reverse arc capacity");
    if (arcs_.size() + 2 >= kNone) throw ModelError("BkMaxflow: too many arcs");
    const auto a = static_cast<ArcIndex>(arcs_.size());
    arcs_.push_back(Arc{v, nodes_[u].first, cap});
    nodes_[u].first = a;
    arcs_.push_back(Arc{u, nodes_[v].first, rev});
    nodes_[v].first = a + 1;
  }

  /// Computes the maximum flow (added to the flow already forced by the terminal weights).
  Cap maxflow() {
    init();
    NodeIndex current = kNone;
    for (;;) {
      // Take an active node: the one whose search continues, or the next in the queue.
      NodeIndex i = current;
      if (i != kNone && nodes_[i].parent == kNone) i = kNone;  // freed during the last adoption
      if (i == kNone) {
        i = next_active();
        if (i == kNone) break;
      }
      // Growth: look for an arc to the other tree.
      ArcIndex meet = kNone;
      Node& ni = nodes_[i];
      if (!ni.is_sink) {
        for (ArcIndex a = ni.first; a != kNone; a = arcs_[a].next) {
          if (arcs_[a].cap == Cap(0)) continue;
          const NodeIndex j = arcs_[a].head;
          Node& nj = nodes_[j];
          if (nj.parent == kNone) {
            nj.is_sink = false;
            nj.parent = a ^ 1;
            nj.ts = ni.ts;
            nj.dist = ni.dist + 1;
            set_active(j);
          } else if (nj.is_sink) {
            meet = a;
            break;
          } else if (nj.ts <= ni.ts && nj.dist > ni.dist) {
            nj.parent = a ^ 1;
            nj.ts = ni.ts;
            nj.dist = ni.dist + 1;
          }
        }
      } else {
        for (ArcIndex a = ni.first; a != kNone; a = arcs_[a].next) {
          if (arcs_[a ^ 1].cap == Cap(0)) continue;
          const NodeIndex j = arcs_[a].head;
          Node& nj = nodes_[j];
          if (nj.parent == kNone) {
            nj.is_sink = true;
            nj.parent = a ^ 1;
            nj.ts = ni.ts;
            nj.dist = ni.dist + 1;
            set_active(j);
          } else if (!nj.is_sink) {
            meet = a ^ 1;
            break;
          } else if (nj.ts <= ni.ts && nj.dist > ni.dist) {
            nj.parent = a ^ 1;
            nj.ts = ni.ts;
            nj.dist = ni.dist + 1;
          }
        }
      }
      if (meet != kNone) {
        current = i;  // continue growing from i after the augmentation
        ++time_;      // distance marks older than this augmentation are stale
        augment(meet);
        adopt_orphans();
      } else {
        current = kNone;
      }
    }
    return flow_;
  }

  /// After maxflow(): true if u is on the source side of the minimum cut.
  bool in_source_set(NodeIndex u) const {
    const Node& n = nodes_[u];
    return n.parent != kNone && !n.is_sink;
  }
  /// The flow value: after maxflow(), the capacity of the minimum cut.
  Cap flow() const noexcept { return flow_; }

  /// Residual capacity of arc index a (2k is the arc of the k-th add_edge, 2k + 1 its reverse).
  Cap residual(ArcIndex a) const { return arcs_[a].cap; }
  /// Residual capacity between u and its terminal: > 0 towards the source, < 0 towards the sink.
  Cap terminal_residual(NodeIndex u) const { return nodes_[u].tr_cap; }
  /// Arcs of u for residual-graph traversal: first_arc(u), then next_arc(a); head(a) is the other end.
  ArcIndex first_arc(NodeIndex u) const { return nodes_[u].first; }
  ArcIndex next_arc(ArcIndex a) const { return arcs_[a].next; }
  NodeIndex head(ArcIndex a) const { return arcs_[a].head; }
  static constexpr NodeIndex kNone = std::numeric_limits<NodeIndex>::max();

 private:
  static constexpr ArcIndex kTerminal = kNone - 1;  // parent marker: attached straight to its terminal

  struct Arc {
    NodeIndex head;
    ArcIndex next;  // next arc out of the same tail
    Cap cap;        // residual capacity
  };
  struct Node {
    ArcIndex first = kNone;
    ArcIndex parent = kNone;  // arc to the parent (from this node), kTerminal, or kNone (free)
    NodeIndex next_active = kNone;
    std::uint32_t ts = 0;
    std::uint32_t dist = 0;
    Cap tr_cap = Cap(0);
    bool is_sink = false;
    bool in_queue = false;
  };

  void check_node(NodeIndex u) const {
    if (u >= nodes_.size()) throw ModelError("BkMaxflow: node " + std::to_string(u) + " out of range");
  }
  static void check_cap(Cap c, const char* what) {
    if constexpr (std::is_floating_point_v<Cap>) {
      if (!(c >= Cap(0)) || c == std::numeric_limits<Cap>::infinity())
        throw ModelError(std::string("BkMaxflow: ") + what + " must be finite and >= 0");
    } else {
      if (c < Cap(0)) throw ModelError(std::string("BkMaxflow: ") + what + " must be >= 0");
    }
  }

  void init() {
    queue_head_ = queue_tail_ = kNone;
    orphans_.clear();
    time_ = 0;
    for (std::size_t u = 0; u < nodes_.size(); ++u) {
      Node& n = nodes_[u];
      n.next_active = kNone;
      n.in_queue = false;
      n.ts = 0;
      if (n.tr_cap > Cap(0)) {
        n.is_sink = false;
        n.parent = kTerminal;
        n.dist = 1;
        set_active(static_cast<NodeIndex>(u));
      } else if (n.tr_cap < Cap(0)) {
        n.is_sink = true;
        n.parent = kTerminal;
        n.dist = 1;
        set_active(static_cast<NodeIndex>(u));
      } else {
        n.parent = kNone;
      }
    }
  }

  void set_active(NodeIndex u) {
    Node& n = nodes_[u];
    if (n.in_queue) return;
    n.in_queue = true;
    n.next_active = kNone;
    if (queue_tail_ == kNone) {
      queue_head_ = u;
    } else {
      nodes_[queue_tail_].next_active = u;
    }
    queue_tail_ = u;
  }

  /// Pops active nodes until one still belongs to a tree.
  NodeIndex next_active() {
    while (queue_head_ != kNone) {
      const NodeIndex u = queue_head_;
      Node& n = nodes_[u];
      queue_head_ = n.next_active;
      if (queue_head_ == kNone) queue_tail_ = kNone;
      n.in_queue = false;
      n.next_active = kNone;
      if (n.parent != kNone) return u;
    }
    return kNone;
  }

  /// Augments along source -> ... -> tail(meet) -> head(meet) -> ... -> sink.
  void augment(ArcIndex meet) {
    // Bottleneck.
    Cap bottleneck = arcs_[meet].cap;
    const NodeIndex s_end = arcs_[meet ^ 1].head, t_end = arcs_[meet].head;
    for (NodeIndex i = s_end;;) {
      const ArcIndex a = nodes_[i].parent;
      if (a == kTerminal) break;
      const Cap c = arcs_[a ^ 1].cap;  // arc parent -> i
      if (c < bottleneck) bottleneck = c;
      i = arcs_[a].head;
    }
    if (nodes_[root(s_end)].tr_cap < bottleneck) bottleneck = nodes_[root(s_end)].tr_cap;
    for (NodeIndex i = t_end;;) {
      const ArcIndex a = nodes_[i].parent;
      if (a == kTerminal) break;
      const Cap c = arcs_[a].cap;  // arc i -> parent
      if (c < bottleneck) bottleneck = c;
      i = arcs_[a].head;
    }
    if (-nodes_[root(t_end)].tr_cap < bottleneck) bottleneck = -nodes_[root(t_end)].tr_cap;

    // Push.
    arcs_[meet].cap -= bottleneck;
    arcs_[meet ^ 1].cap += bottleneck;
    for (NodeIndex i = s_end;;) {
      Node& n = nodes_[i];
      const ArcIndex a = n.parent;
      if (a == kTerminal) {
        n.tr_cap -= bottleneck;
        if (n.tr_cap == Cap(0)) make_orphan(i);
        break;
      }
      arcs_[a].cap += bottleneck;
      arcs_[a ^ 1].cap -= bottleneck;
      if (arcs_[a ^ 1].cap == Cap(0)) make_orphan(i);
      i = arcs_[a].head;
    }
    for (NodeIndex i = t_end;;) {
      Node& n = nodes_[i];
      const ArcIndex a = n.parent;
      if (a == kTerminal) {
        n.tr_cap += bottleneck;
        if (n.tr_cap == Cap(0)) make_orphan(i);
        break;
      }
      arcs_[a ^ 1].cap += bottleneck;
      arcs_[a].cap -= bottleneck;
      if (arcs_[a].cap == Cap(0)) make_orphan(i);
      i = arcs_[a].head;
    }
    flow_ += bottleneck;
  }

  NodeIndex root(NodeIndex i) const {
    while (nodes_[i].parent != kTerminal) i = arcs_[nodes_[i].parent].head;
    return i;
  }

  void make_orphan(NodeIndex i) {  // during augmentation: processed first
    nodes_[i].parent = kOrphan;
    orphans_.push_front(i);
  }
  void make_orphan_later(NodeIndex i) {  // during adoption: after the ones already waiting
    nodes_[i].parent = kOrphan;
    orphans_.push_back(i);
  }

  /// Distance from j to its tree's terminal along parent arcs, or kNoDist if the path hits an orphan.
  std::uint32_t origin_distance(NodeIndex j) {
    std::uint32_t d = 0;
    NodeIndex k = j;
    for (;;) {
      const Node& n = nodes_[k];
      if (n.ts == time_) {
        d += n.dist;
        break;
      }
      const ArcIndex a = n.parent;
      ++d;
      if (a == kTerminal) {
        nodes_[k].ts = time_;
        nodes_[k].dist = 1;
        break;
      }
      if (a == kOrphan || a == kNone) return kNoDist;
      k = arcs_[a].head;
    }
    // Mark the path with the distances found, so later searches stop early.
    const std::uint32_t found = d;
    for (NodeIndex m = j; nodes_[m].ts != time_; m = arcs_[nodes_[m].parent].head) {
      nodes_[m].ts = time_;
      nodes_[m].dist = d--;
    }
    return found;
  }

  void adopt_orphans() {
    while (!orphans_.empty()) {
      const NodeIndex i = orphans_.front();
      orphans_.pop_front();
      Node& ni = nodes_[i];
      const bool sink = ni.is_sink;
      // Find a new parent: a neighbour in the same tree, through a non-saturated arc towards i's terminal,
      // whose own path reaches the terminal; prefer the one closest to it.
      ArcIndex best = kNone;
      std::uint32_t best_dist = kNoDist;
      for (ArcIndex a = ni.first; a != kNone; a = arcs_[a].next) {
        const Cap c = sink ? arcs_[a].cap : arcs_[a ^ 1].cap;  // i -> j for the sink tree, j -> i for the source tree
        if (c == Cap(0)) continue;
        const NodeIndex j = arcs_[a].head;
        const Node& nj = nodes_[j];
        if (nj.is_sink != sink || nj.parent == kNone) continue;
        const std::uint32_t d = origin_distance(j);
        if (d < best_dist) {
          best_dist = d;
          best = a;
        }
      }
      if (best != kNone) {
        ni.parent = best;
        ni.ts = time_;
        ni.dist = best_dist + 1;
        continue;
      }
      // No parent: i becomes free; its children become orphans, its tree neighbours active.
      ni.parent = kNone;
      for (ArcIndex a = ni.first; a != kNone; a = arcs_[a].next) {
        const NodeIndex j = arcs_[a].head;
        Node& nj = nodes_[j];
        if (nj.is_sink != sink || nj.parent == kNone) continue;
        const Cap c = sink ? arcs_[a].cap : arcs_[a ^ 1].cap;
        if (c > Cap(0)) set_active(j);
        if (nj.parent != kTerminal && nj.parent != kOrphan && arcs_[nj.parent].head == i) make_orphan_later(j);
      }
    }
  }

  static constexpr ArcIndex kOrphan = kNone - 2;
  static constexpr std::uint32_t kNoDist = std::numeric_limits<std::uint32_t>::max();

  std::vector<Node> nodes_;
  std::vector<Arc> arcs_;
  std::deque<NodeIndex> orphans_;
  NodeIndex queue_head_ = kNone, queue_tail_ = kNone;
  std::uint32_t time_ = 0;
  Cap flow_ = Cap(0);
};

}  // namespace gmopt
