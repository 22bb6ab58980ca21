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
// Memory: per node 32 bytes (with double capacities) + per arc pair 2 x (8 + sizeof(Cap)) bytes. Layout: each node's
// arcs form a list, newest first (the order BK's running time on vision grids is known to like), and the arcs of an
// add_edge() are neighbours (a and sister<C>(a)), which is how an arc finds its reverse without a load. On dense graphs
// (more than 16 arcs per node on average) maxflow() first moves every list into one contiguous block, so that the
// growth and adoption scans read memory in order, and keeps the reverses in an extra array (4 bytes per arc); on
// sparse graphs the lists are local enough and the move would cost more than it saves.
//
// Incremental use: after maxflow(), more nodes, arcs and terminal weights may be added (terminal weights of any node,
// which is how a caller clamps a node); the next maxflow() starts from the current flow and search trees instead of
// from scratch (Kohli and Torr's dynamic graph cuts, with Kolmogorov's tree reuse): only the nodes touched since are
// re-examined. append_mirror() adds the reversed copy of the whole network in its current state, which is how QPBO
// turns the max-flow of a model's submodular part into a start for the doubled graph.
//
// Floating-point capacities: a residual capacity an augmentation leaves within 64 ulp of the largest capacity given
// is set to 0 (note_capacity), so that rounding cannot keep saturated arcs open.
//
// The cut: after maxflow(), in_source_set(u) is true for the nodes reachable from the source in the residual graph
// (the minimum cut with the smallest source side) and in_sink_set(u) for the nodes that reach the sink; the others
// are free and lie on either side of some minimum cut.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "gmopt/core/error.hpp"
#include "gmopt/detail/cold.hpp"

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

  /// Empties the graph and gives it `nodes` fresh nodes, keeping the memory: for callers that solve many graphs in
  /// a row (move-making solvers build one per move).
  void reset(std::size_t nodes) {
    nodes_.assign(nodes, Node{});
    arcs_.clear();
    path_orphans_.clear();
    later_orphans_.clear();
    later_head_ = 0;
    changed_.clear();
    solved_ = false;
    contiguous_ = false;
    sisters_.clear();
    row_start_.clear();
    contiguous_arcs_ = 0;
    max_capacity_ = zero_tolerance_ = Cap(0);
    queue_head_ = queue_tail_ = kNone;
    time_ = 0;
    flow_ = Cap(0);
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
  /// side). Added to what u already has (after maxflow(): to its residual capacities).
  void add_terminal_weights(NodeIndex u, Cap source_cap, Cap sink_cap) {
    if (!valid_cap(source_cap) || !valid_cap(sink_cap) || u >= nodes_.size()) reject_terminal(u, source_cap, sink_cap);
    // Only the difference matters for the flow; the smaller part is flow that must pass anyway.
    Node& n = nodes_[u];
    const Cap delta = n.tr_cap;  // > 0: residual to the source side; < 0: to the sink
    Cap s = source_cap, t = sink_cap;
    if (delta > 0) s += delta; else t -= delta;
    flow_ += s < t ? s : t;
    note_capacity(s < t ? t : s);
    n.tr_cap = s - t;
    if constexpr (std::is_floating_point_v<Cap>) {
      if (n.tr_cap <= zero_tolerance_ && -n.tr_cap <= zero_tolerance_) n.tr_cap = Cap(0);
    }
    if (solved_ && !n.changed) {  // the trees around u are repaired at the next maxflow()
      n.changed = true;
      changed_.push_back(u);
    }
  }

  /// Arc u -> v with capacity cap (paid when u is on the source side and v on the sink side) and v -> u with rev.
  void add_edge(NodeIndex u, NodeIndex v, Cap cap, Cap rev) {
    if (u >= nodes_.size() || v >= nodes_.size() || u == v || !valid_cap(cap) || !valid_cap(rev) ||
        arcs_.size() + 2 >= kNone)
      reject_edge(u, v, cap, rev);
    note_capacity(cap < rev ? rev : cap);
    const auto a = static_cast<ArcIndex>(arcs_.size());
    // Both arcs written in place: an Arc built on the stack and copied in was stored in two parts and loaded in one,
    // which stalls store forwarding on every edge (a sixth of a move's time in alpha-expansion).
    if (arcs_.size() + 2 > arcs_.capacity()) arcs_.reserve(std::max<std::size_t>(64, 2 * arcs_.capacity()));
    arcs_.emplace_back();
    arcs_.emplace_back();
    Arc* pair = arcs_.data() + a;
    pair[0].head = v;
    pair[0].next = nodes_[u].first;
    pair[0].cap = cap;
    pair[1].head = u;
    pair[1].next = nodes_[v].first;
    pair[1].cap = rev;
    nodes_[u].first = a;
    nodes_[v].first = a + 1;
    if (contiguous_) {
      sisters_.push_back(a + 1);
      sisters_.push_back(a);
    }
    if (solved_) {  // a new residual arc: the tree nodes at its ends may grow through it
      if (nodes_[u].parent != kNone) set_active(u);
      if (nodes_[v].parent != kNone) set_active(v);
    }
  }

  /// Appends the mirror of the network in its current state: for every node u a node u + n (n = num_nodes() before
  /// the call), for every arc p -> q of residual capacity c an arc q + n -> p + n of capacity c, and source and
  /// sink swapped (u's terminal residual becomes u + n's, with the other terminal). The current flow is mirrored
  /// too, so flow() doubles and, after a maxflow(), the search trees are mirrored as well and stay valid. The mirror
  /// of arc b is arc m + b (m = the number of arcs before the call).
  void append_mirror() {
    const std::size_t n = nodes_.size(), m = arcs_.size();
    if (2 * n >= kNone || 2 * m + 2 >= kNone) throw ModelError("BkMaxflow: too many nodes or arcs for a mirror");
    const auto shift_node = static_cast<NodeIndex>(n);
    const auto shift_arc = static_cast<ArcIndex>(m);
    nodes_.resize(2 * n);
    arcs_.resize(2 * m);
    if (contiguous_) sisters_.resize(2 * m);
    // b: t -> h has the mirror h' -> t' at shift + b, with b's capacity. The arcs out of h' are the mirrors of the
    // arcs into h, that is of the sisters of h's list, in the same order.
    const auto mirror_of_sister = [&](ArcIndex c) { return c == kNone ? kNone : shift_arc + any_sister(c); };
    for (std::size_t bb = 0; bb < m; ++bb) {
      const auto b = static_cast<ArcIndex>(bb);
      const ArcIndex c = any_sister(b);  // h -> t, in h's list
      Arc& y = arcs_[shift_arc + b];
      y.head = arcs_[c].head + shift_node;
      y.cap = arcs_[b].cap;
      y.next = mirror_of_sister(arcs_[c].next);
      if (contiguous_) sisters_[shift_arc + b] = shift_arc + c;
    }
    for (std::size_t u = 0; u < n; ++u) {
      const Node& x = nodes_[u];
      Node& y = nodes_[u + n];
      y = Node{};
      y.first = mirror_of_sister(x.first);
      y.tr_cap = -x.tr_cap;
      if (solved_ && x.parent != kNone) {
        // u's tree path is mirrored into the other tree: with the parent arc u -> p, the arc u' -> p' is the mirror
        // of p -> u, the parent arc's sister.
        y.parent = x.parent == kTerminal ? kTerminal : mirror_of_sister(x.parent);
        y.is_sink = !x.is_sink;
        y.ts = x.ts;
        y.dist = x.dist;
      }
    }
    if (solved_) {
      // Changes not yet flowed (terminal weights, new arcs' active ends) are mirrored too.
      for (std::size_t i = 0, k = changed_.size(); i < k; ++i) {
        const NodeIndex u = changed_[i] + shift_node;
        nodes_[u].changed = true;
        changed_.push_back(u);
      }
      for (std::size_t u = 0; u < n; ++u)
        if (nodes_[u].in_queue) set_active(static_cast<NodeIndex>(u + n));
    }
    flow_ += flow_;
  }

  /// Computes the maximum flow (added to the flow already forced by the terminal weights). A second call continues
  /// from the first one's flow and trees.
  Cap maxflow() {
    // Once contiguous, always: run<true> needs every list to be a block, so arcs or nodes added since are moved in.
    const bool changed = arcs_.size() != contiguous_arcs_ || row_start_.size() != nodes_.size() + 1;
    if ((contiguous_ || arcs_.size() > 16 * nodes_.size()) && changed) make_lists_contiguous();
    return contiguous_ ? run<true>() : run<false>();
  }

  /// After maxflow(): true if u is on the source side of the minimum cut.
  bool in_source_set(NodeIndex u) const {
    const Node& n = nodes_[u];
    return n.parent != kNone && !n.is_sink;
  }
  /// After maxflow(): true if u reaches the sink in the residual graph (it is on the sink side of every minimum cut).
  bool in_sink_set(NodeIndex u) const {
    const Node& n = nodes_[u];
    return n.parent != kNone && n.is_sink;
  }
  /// The flow value: after maxflow(), the capacity of the minimum cut.
  Cap flow() const noexcept { return flow_; }

  /// Residual capacity of arc a (ids from first_arc / next_arc; maxflow() renumbers the arcs of dense graphs).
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
  struct Node {  // tr_cap first: 32 bytes with double capacities, not 40
    Cap tr_cap = Cap(0);
    ArcIndex first = kNone;
    ArcIndex parent = kNone;  // arc to the parent (from this node), kTerminal, or kNone (free)
    NodeIndex next_active = kNone;
    std::uint32_t ts = 0;
    std::uint32_t dist = 0;
    bool is_sink = false;
    bool in_queue = false;
    bool changed = false;  // terminal capacity changed since the last maxflow()
  };

  /// Floating point: residues below 64 ulp of the largest capacity given count as 0. Without this, rounding leaves
  /// 1e-16 on arcs that an augmentation saturated, they look open, and the cut (which nodes the source reaches,
  /// all QPBO's labels depend on) comes out wrong.
  void note_capacity(Cap c) {
    if constexpr (std::is_floating_point_v<Cap>) {
      if (c > max_capacity_) {
        max_capacity_ = c;
        zero_tolerance_ = 64 * std::numeric_limits<Cap>::epsilon() * c;
      }
    }
  }

  /// The reverse of arc a: its pair neighbour, or after make_lists_contiguous() the one recorded.
  template <bool C>
  ArcIndex sister(ArcIndex a) const {
    if constexpr (C) {
      return sisters_[a];
    } else {
      return a ^ 1;
    }
  }
  ArcIndex any_sister(ArcIndex a) const { return contiguous_ ? sisters_[a] : a ^ 1; }
  /// Arc iteration: contiguous lists are index ranges (no load to find the next arc), the others linked lists.
  template <bool C>
  ArcIndex first_of(NodeIndex u) const {
    if constexpr (C) {
      return row_start_[u];
    } else {
      return nodes_[u].first;
    }
  }
  template <bool C>
  ArcIndex end_of(NodeIndex u) const {
    if constexpr (C) {
      return row_start_[u + 1];
    } else {
      return kNone;
    }
  }
  template <bool C>
  ArcIndex after(ArcIndex a) const {
    if constexpr (C) {
      return a + 1;
    } else {
      return arcs_[a].next;
    }
  }

  /// Renumbers the arcs so that every node's list is one block in list order, in place (fresh memory costs page
  /// faults, which on large graphs cost about what the move does); reverses, list links and tree parents follow.
  void make_lists_contiguous() {
    const std::size_t n = nodes_.size(), m = arcs_.size();
    std::vector<ArcIndex> moved_to(m);
    ArcIndex position = 0;
    row_start_.resize(n + 1);
    for (std::size_t u = 0; u < n; ++u) {
      row_start_[u] = position;
      for (ArcIndex a = nodes_[u].first; a != kNone; a = arcs_[a].next) moved_to[a] = position++;
    }
    row_start_[n] = position;
    std::vector<ArcIndex> sisters(m);
    for (std::size_t a = 0; a < m; ++a) sisters[moved_to[a]] = moved_to[any_sister(static_cast<ArcIndex>(a))];
    sisters_.swap(sisters);
    contiguous_ = true;
    for (Arc& x : arcs_)
      if (x.next != kNone) x.next = moved_to[x.next];
    for (Node& x : nodes_) {
      if (x.first != kNone) x.first = moved_to[x.first];
      if (x.parent != kNone && x.parent != kTerminal && x.parent != kOrphan) x.parent = moved_to[x.parent];
    }
    // Apply the permutation by following its cycles; a done slot is marked kNone.
    for (std::size_t a = 0; a < m; ++a) {
      ArcIndex to = moved_to[a];
      if (to == kNone) continue;
      Arc carried = arcs_[a];
      moved_to[a] = kNone;
      while (to != a) {
        std::swap(carried, arcs_[to]);
        const ArcIndex next_to = moved_to[to];
        moved_to[to] = kNone;
        to = next_to;
      }
      arcs_[a] = carried;
    }
    contiguous_arcs_ = m;
  }

  static bool valid_cap(Cap c) {
    if constexpr (std::is_floating_point_v<Cap>) {
      return c >= Cap(0) && c != std::numeric_limits<Cap>::infinity();  // false for NaN too
    } else {
      return c >= Cap(0);
    }
  }
  static const char* cap_rule() {
    return std::is_floating_point_v<Cap> ? " must be finite and >= 0" : " must be >= 0";
  }
  // The messages are built out of line, so that the checks on the hot paths stay a few compares.
  [[noreturn]] GMOPT_DETAIL_COLD void reject_edge(NodeIndex u, NodeIndex v, Cap cap, Cap rev) const {
    if (u >= nodes_.size()) throw ModelError("BkMaxflow: node " + std::to_string(u) + " out of range");
    if (v >= nodes_.size()) throw ModelError("BkMaxflow: node " + std::to_string(v) + " out of range");
    if (u == v) throw ModelError("BkMaxflow: self-loop on node " + std::to_string(u));
    if (!valid_cap(cap)) throw ModelError(std::string("BkMaxflow: arc capacity") + cap_rule());
    if (!valid_cap(rev)) throw ModelError(std::string("BkMaxflow: reverse arc capacity") + cap_rule());
    throw ModelError("BkMaxflow: too many arcs");
  }
  [[noreturn]] GMOPT_DETAIL_COLD void reject_terminal(NodeIndex u, Cap source_cap, Cap sink_cap) const {
    if (!valid_cap(source_cap)) throw ModelError(std::string("BkMaxflow: source capacity") + cap_rule());
    if (!valid_cap(sink_cap)) throw ModelError(std::string("BkMaxflow: sink capacity") + cap_rule());
    throw ModelError("BkMaxflow: node " + std::to_string(u) + " out of range");
  }

  /// The BK loop; C: the arc lists are contiguous and reverses are looked up.
  template <bool C>
  Cap run() {
    if (solved_) {
      reuse_trees<C>();
    } else {
      init();
    }
    solved_ = true;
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
      const ArcIndex meet = nodes_[i].is_sink ? grow<C, true>(i) : grow<C, false>(i);
      if (meet != kNone) {
        current = i;  // continue growing from i after the augmentation
        ++time_;      // distance marks older than this augmentation are stale
        augment<C>(meet);
        adopt_orphans<C>();
      } else {
        current = kNone;
      }
    }
    return flow_;
  }

  /// Grows i's tree (Sink: the sink tree) through its residual arcs: free neighbours join it as i's children,
  /// neighbours of the tree farther from the terminal are re-parented to i. Returns the first arc found from the
  /// source tree to the sink tree (source side -> sink side), or kNone.
  template <bool C, bool Sink>
  ArcIndex grow(NodeIndex i) {
    Node& ni = nodes_[i];
    for (ArcIndex a = first_of<C>(i), a_end = end_of<C>(i); a != a_end; a = after<C>(a)) {
      // The arc from parent to child: i -> j in the source tree, j -> i in the sink tree.
      if ((Sink ? arcs_[sister<C>(a)].cap : arcs_[a].cap) == Cap(0)) continue;
      const NodeIndex j = arcs_[a].head;
      Node& nj = nodes_[j];
      if (nj.parent == kNone) {
        nj.is_sink = Sink;
        nj.parent = sister<C>(a);
        nj.ts = ni.ts;
        nj.dist = ni.dist + 1;
        set_active(j);
      } else if (nj.is_sink != Sink) {
        return Sink ? sister<C>(a) : a;
      } else if (nj.ts <= ni.ts && nj.dist > ni.dist) {
        nj.parent = sister<C>(a);
        nj.ts = ni.ts;
        nj.dist = ni.dist + 1;
      }
    }
    return kNone;
  }

  void init() {
    queue_head_ = queue_tail_ = kNone;
    path_orphans_.clear();
    later_orphans_.clear();
    later_head_ = 0;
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

  /// Before a maxflow() that continues an earlier one: the trees stay, except around nodes whose terminal capacity
  /// changed; these are re-attached to the terminal they now have residual capacity to, or, with none left, become
  /// orphans; a node that changes trees leaves the old one as a freed orphan would. Arcs added since made their ends
  /// active. Invariant kept (as in BK): a tree node with a residual arc out of its tree (into it, for the sink tree)
  /// is active, so the trees are maximal when the queue runs dry.
  template <bool C>
  void reuse_trees() {
    ++time_;  // distance marks from before the changes are stale
    for (const NodeIndex u : changed_) {
      Node& n = nodes_[u];
      n.changed = false;
      if (n.tr_cap == Cap(0)) {
        if (n.parent == kTerminal) make_orphan_later(u);
        continue;
      }
      const bool sink = n.tr_cap < Cap(0);
      if (n.parent != kNone && n.is_sink != sink) leave_tree<C>(u);
      n.is_sink = sink;
      n.parent = kTerminal;
      n.ts = time_;
      n.dist = 1;
      set_active(u);
    }
    changed_.clear();
    adopt_orphans<C>();
  }

  /// u is about to leave its tree: the nodes whose parent it is become orphans, and the tree neighbours that could
  /// grow into u through a residual arc become active (as when an orphan is freed), so the tree stays maximal.
  template <bool C>
  void leave_tree(NodeIndex u) {
    const bool sink = nodes_[u].is_sink;
    for (ArcIndex a = first_of<C>(u), a_end = end_of<C>(u); a != a_end; a = after<C>(a)) {
      const NodeIndex j = arcs_[a].head;
      Node& nj = nodes_[j];
      if (nj.parent == kNone || nj.is_sink != sink) continue;
      if ((sink ? arcs_[a].cap : arcs_[sister<C>(a)].cap) > Cap(0)) set_active(j);
      if (nj.parent != kTerminal && nj.parent != kOrphan && arcs_[nj.parent].head == u) make_orphan_later(j);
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

  /// c - b for a residual capacity c >= b; with floating-point capacities a result within rounding of 0 is 0.
  Cap reduced(Cap c, Cap b) const {
    const Cap r = c - b;
    if constexpr (std::is_floating_point_v<Cap>) {
      if (r <= zero_tolerance_) return Cap(0);
    }
    return r;
  }

  /// Augments along source -> ... -> tail(meet) -> head(meet) -> ... -> sink.
  template <bool C>
  void augment(ArcIndex meet) {
    // Bottleneck, and the two roots.
    Cap bottleneck = arcs_[meet].cap;
    NodeIndex s_root = arcs_[sister<C>(meet)].head, t_root = arcs_[meet].head;
    for (;;) {
      const ArcIndex a = nodes_[s_root].parent;
      if (a == kTerminal) break;
      const Cap c = arcs_[sister<C>(a)].cap;  // arc parent -> s_root
      if (c < bottleneck) bottleneck = c;
      s_root = arcs_[a].head;
    }
    if (nodes_[s_root].tr_cap < bottleneck) bottleneck = nodes_[s_root].tr_cap;
    for (;;) {
      const ArcIndex a = nodes_[t_root].parent;
      if (a == kTerminal) break;
      const Cap c = arcs_[a].cap;  // arc t_root -> parent
      if (c < bottleneck) bottleneck = c;
      t_root = arcs_[a].head;
    }
    if (-nodes_[t_root].tr_cap < bottleneck) bottleneck = -nodes_[t_root].tr_cap;

    // Push.
    arcs_[meet].cap = reduced(arcs_[meet].cap, bottleneck);
    arcs_[sister<C>(meet)].cap += bottleneck;
    for (NodeIndex i = arcs_[sister<C>(meet)].head;;) {
      Node& n = nodes_[i];
      const ArcIndex a = n.parent;
      if (a == kTerminal) {
        n.tr_cap = reduced(n.tr_cap, bottleneck);
        if (n.tr_cap == Cap(0)) make_orphan(i);
        break;
      }
      arcs_[a].cap += bottleneck;
      arcs_[sister<C>(a)].cap = reduced(arcs_[sister<C>(a)].cap, bottleneck);
      if (arcs_[sister<C>(a)].cap == Cap(0)) make_orphan(i);
      i = arcs_[a].head;
    }
    for (NodeIndex i = arcs_[meet].head;;) {
      Node& n = nodes_[i];
      const ArcIndex a = n.parent;
      if (a == kTerminal) {
        n.tr_cap = -reduced(-n.tr_cap, bottleneck);
        if (n.tr_cap == Cap(0)) make_orphan(i);
        break;
      }
      arcs_[sister<C>(a)].cap += bottleneck;
      arcs_[a].cap = reduced(arcs_[a].cap, bottleneck);
      if (arcs_[a].cap == Cap(0)) make_orphan(i);
      i = arcs_[a].head;
    }
    flow_ += bottleneck;
  }

  void make_orphan(NodeIndex i) {  // during augmentation: processed first
    nodes_[i].parent = kOrphan;
    path_orphans_.push_back(i);
  }
  void make_orphan_later(NodeIndex i) {  // during adoption: after the ones already waiting
    nodes_[i].parent = kOrphan;
    later_orphans_.push_back(i);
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

  template <bool C>
  void adopt_orphans() {
    for (;;) {
      // Kolmogorov's order: the augmentation's orphans last-in first, then the ones adoption made, first-in first.
      NodeIndex i;
      if (!path_orphans_.empty()) {
        i = path_orphans_.back();
        path_orphans_.pop_back();
      } else if (later_head_ < later_orphans_.size()) {
        i = later_orphans_[later_head_++];
      } else {
        later_orphans_.clear();
        later_head_ = 0;
        break;
      }
      Node& ni = nodes_[i];
      if (ni.parent != kOrphan) continue;  // re-attached to its terminal since (reuse_trees)
      const bool sink = ni.is_sink;
      // Find a new parent: a neighbour in the same tree, through a non-saturated arc towards i's terminal,
      // whose own path reaches the terminal; prefer the one closest to it.
      ArcIndex best = kNone;
      std::uint32_t best_dist = kNoDist;
      for (ArcIndex a = first_of<C>(i), a_end = end_of<C>(i); a != a_end; a = after<C>(a)) {
        const Cap c = sink ? arcs_[a].cap : arcs_[sister<C>(a)].cap;  // i -> j for the sink tree, j -> i for the source tree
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
      for (ArcIndex a = first_of<C>(i), a_end = end_of<C>(i); a != a_end; a = after<C>(a)) {
        const NodeIndex j = arcs_[a].head;
        Node& nj = nodes_[j];
        if (nj.is_sink != sink || nj.parent == kNone) continue;
        const Cap c = sink ? arcs_[a].cap : arcs_[sister<C>(a)].cap;
        if (c > Cap(0)) set_active(j);
        if (nj.parent != kTerminal && nj.parent != kOrphan && arcs_[nj.parent].head == i) make_orphan_later(j);
      }
    }
  }

  static constexpr ArcIndex kOrphan = kNone - 2;
  static constexpr std::uint32_t kNoDist = std::numeric_limits<std::uint32_t>::max();

  std::vector<Node> nodes_;
  std::vector<Arc> arcs_;
  std::vector<NodeIndex> path_orphans_;   // made by the augmentation: a stack
  std::vector<NodeIndex> later_orphans_;  // made by adoption: a queue from later_head_
  std::size_t later_head_ = 0;
  std::vector<NodeIndex> changed_;  // nodes whose terminal capacity changed after maxflow()
  bool solved_ = false;
  bool contiguous_ = false;           // make_lists_contiguous() ran: reverses are in sisters_
  std::vector<ArcIndex> sisters_;     // the reverse of each arc, once contiguous_
  std::vector<ArcIndex> row_start_;   // once contiguous_: node u's arcs are row_start_[u] .. row_start_[u + 1] - 1
  std::size_t contiguous_arcs_ = 0;   // arcs_.size() at the last make_lists_contiguous()
  Cap max_capacity_ = Cap(0), zero_tolerance_ = Cap(0);
  NodeIndex queue_head_ = kNone, queue_tail_ = kNone;
  std::uint32_t time_ = 0;
  Cap flow_ = Cap(0);
};

}  // namespace gmopt
