#pragma once
// TRW-S: sequential tree-reweighted message passing (Kolmogorov, "Convergent tree-reweighted message passing for
// energy minimization", PAMI 2006).
//
// Minimises E(x) = const + sum_u theta_u(x_u) + sum_uv theta_uv(x_u, x_v) over any model of the model concept
// (model/concept.hpp): table, Potts, truncated linear / quadratic and functor models, sparse or complete graphs.
//
// The algorithm. Nodes are visited in an order (Params::order, default the model's node order; for grid_graph
// models that is raster order). Edges point from the earlier to the later node; every node i has a weight
// gamma_i = 1 / max(#earlier neighbours, #later neighbours), the weight of i in the monotonic chains of the paper's
// Sec. 4. One iteration is a forward pass (earlier to later) and a backward pass. At node i, with
//   D_i(x) = theta_i(x) + sum over all neighbours k of M_ki(x),
// each message to a neighbour j in the pass direction is
//   M_ij(x_j) = min_{x_i} [ gamma_i D_i(x_i) - M_ji(x_i) + theta_ij(x_i, x_j) ] - (its minimum)    (Eq. 11 / Fig. 3).
// One array per edge holds M_ij or M_ji, whichever was computed last, so memory per edge is
// max(L_u, L_v) * sizeof(Msg) for the message (rounded up to a power of two of bytes, or whole cache lines), plus two
// 12-byte adjacency entries (neighbour, edge, message index). Table models add 4 bytes per edge (which distinct table)
// and per distinct table its transposed copy and both orientations' row bounds, L_u L_v + 2 (L_u + L_v) values (the
// model's own table serves the other orientation; L_u L_v more when its value type is not Msg), plus 32 bytes.
//
// Lower bound. In the backward pass, the bound is the sum over nodes of min_x D_i(x) plus the normalisation
// constants of the backward messages computed from the normalised D_i, which is the value of the chain
// decomposition's dual for the current messages (Kolmogorov's TRW-S code computes it the same way, so bounds agree
// at equal iteration counts). It is a lower bound on the optimum after every iteration, in exact arithmetic. Its
// rounding is of the order of epsilon(Msg) times the magnitudes it is computed from: the result's bound is the
// computed value minus bound_margin = 16 epsilon(Msg) (|const| + sum over nodes of max |finite D_i(x)| + the
// normalisation constants' magnitudes), which stays a bound when huge finite costs (1e20 as a hard constraint) swamp
// the small ones (the tests check it against the exact optimum); precision_limited as in result.hpp. Optimality is
// claimed where the exact energy of the labelling meets that bound within optimality_tolerance.
//
// Primal. After a backward pass, labels are assigned sequentially in the order: x_i minimises
//   theta_i(x) + sum_{earlier k} theta_ki(x_k, x) + sum_{later j} M_ji(x)
// (ties: the smallest label). This reads what the next forward pass reads, so it is done inside that pass, and once
// more after the last iteration; Params::extract_every says how often (default: after every iteration). The result
// keeps the best labelling over all extractions; its energy is recomputed exactly with the model's own value type.
//
// Message cost: O(L) per message for Potts, truncated linear and truncated quadratic edges (distance transforms,
// detail/min_convolution.hpp), O(L_u L_v) for tables and functors (converted tables keep each row's minimum and
// maximum, so rows that cannot lower any entry of a message are skipped). Functor costs are computed on the fly and
// never stored; a functor whose callable has min_convolve(from, to, h, out) computes whole messages itself (for
// costs of type Msg), one that has table(u, v, out) is asked for whole tables (vectorisable).
//
// Infinity. A +inf cost is a forbidden label (pair). A label whose D_i(x) is +inf takes no part in messages
// (its gamma D_i - M_ji term is +inf, never inf - inf): such a label is infeasible in every finite labelling, because
// an infinite message entry M_ki(x) arises only when every feasible label of k is forbidden together with x. So
// TRW-S runs on the model restricted to the labels that can still be feasible, which has the same optimum; the bound
// stays valid and finite, and the energy finite, whenever a finite labelling exists. When none exists the bound
// becomes +inf and the status is infeasible.
//
// Msg (float or double) is the type of messages, unaries and converted tables; the bound is summed in double.
// With float, bounds and per-iteration energies carry float rounding (about 1e-7 relative).
//
// Stopping (Params): max_iterations; bound_tolerance (stop when an iteration raises the bound by no more than this,
// absolute; negative disables); time_limit_s; a progress callback returning false; and a proven optimum (the
// bound meets the energy within optimality_tolerance). The result's status says which.
//
// Thread-safety: trws() keeps all state in the call; the model is only read (a functor's callables must be safe to
// call concurrently only if trws() runs on one model from several threads at once).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <new>
#include <numeric>
#include <string>
#include <type_traits>
#include <unordered_map>
#include <utility>
#include <vector>

#include "gmopt/core/error.hpp"
#include "gmopt/core/types.hpp"
#include "gmopt/detail/large_buffer.hpp"
#include "gmopt/detail/min_convolution.hpp"
#include "gmopt/detail/no_unroll.hpp"
#include "gmopt/model/concept.hpp"
#include "gmopt/model/cost_scale.hpp"
#include "gmopt/model/energy.hpp"
#include "gmopt/solvers/feasibility.hpp"
#include "gmopt/model/pairwise_functions.hpp"
#include "gmopt/solvers/result.hpp"

namespace gmopt {

/// What the progress callback sees after each iteration.
struct TrwsProgress {
  std::size_t iteration = 0;  ///< 1-based
  double lower_bound = 0;
  double energy = 0;       ///< energy of the latest labelling extracted (from the previous iteration's messages)
  double best_energy = 0;  ///< best so far
  double time_s = 0;       ///< since the start of trws()
  /// The labelling extracted in this iteration (from the previous iteration's messages), valid during the call;
  /// nullptr when this iteration extracted none (extract_every).
  const Labeling* labeling = nullptr;
};

struct TrwsParams {
  std::size_t max_iterations = 100;
  /// Stop when one iteration raises the bound by at most this much (absolute). Negative: never.
  double bound_tolerance = 1e-9;
  /// Stop when energy - bound <= optimality_tolerance * max(1, |energy|): the labelling is proven optimal.
  double optimality_tolerance = 1e-9;
  double time_limit_s = infinity<double>();
  /// Visiting order of the nodes (a permutation of the node ids); empty: the model's order.
  std::vector<NodeId> order;
  /// Called after every iteration; return false to stop.
  std::function<bool(const TrwsProgress&)> progress;
  /// Keep one record per iteration in the result's history.
  bool keep_history = true;
  /// Extract a labelling (and its energy) from every extract_every-th iteration's messages; 0: only after the last
  /// iteration. Extraction rides on the next forward pass but still costs about a quarter of an iteration (the
  /// pairwise rows of the chosen labels); Kolmogorov's code computes the energy only when it prints. The proof of
  /// optimality (bound meets energy) can only happen at an extraction.
  std::size_t extract_every = 1;
  /// Functor models: if both orientations of every edge's table, with their row bounds (2 (L_u L_v + L_u + L_v)
  /// values of Msg per edge), fit in this many bytes, compute them once at setup and pass messages as for a table
  /// model (each table is otherwise computed at every visit, twice per iteration). 0: never; the default keeps
  /// costs on the fly, as a functor model promises.
  std::size_t functor_table_cache_bytes = 0;
};

struct TrwsIteration {
  std::size_t iteration = 0;
  double lower_bound = 0;
  double energy = 0;  ///< of the labelling extracted from this iteration's messages (NaN: none extracted)
  double time_s = 0;  ///< since the start
};

template <class T = Energy>
struct TrwsResult : SolverResult<T> {
  std::vector<TrwsIteration> history;
  double setup_time_s = 0;   ///< building adjacency, unaries and tables, before the first iteration
  std::size_t message_bytes = 0;  ///< messages plus adjacency plus converted unaries and tables
};

namespace detail {

template <class M, bool parametric>
struct EdgeDataOf {
  using type = char;
};
template <class M>
struct EdgeDataOf<M, true> {
  using type = typename M::function_type;
};

/// State of one TRW-S run: adjacency by position in the order, messages, converted unaries and tables.
template <class M, class Msg>
class TrwsSolver {
 public:
  using T = value_type_t<M>;
  static constexpr PairwiseKind kKind = pairwise_kind_v<M>;
  /// A functor model whose callable computes whole messages (min_convolve); only when its costs are of type Msg.
  static constexpr bool kFusedFunctor = has_pairwise_min_convolve<M>::value && std::is_same_v<T, Msg>;

  TrwsSolver(const M& m, const TrwsParams& p) : m_(m), p_(p) {}

  TrwsResult<T> run() {
    const auto start = std::chrono::steady_clock::now();
    auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
    TrwsResult<T> r;
    setup();
    r.setup_time_s = elapsed();
    r.message_bytes = memory_bytes();
    r.has_lower_bound = true;
    const std::size_t n = m_.num_nodes();
    if (n == 0) {
      r.labeling.clear();
      r.energy = static_cast<T>(m_.constant());
      r.lower_bound = r.energy;
      r.status = SolverStatus::optimal;
      r.time_s = elapsed();
      return r;
    }
    // Uniform label counts get passes compiled for that count (constant trip counts: unrolled, vectorised loops).
    switch (uniform_labels_) {
      case 2: iterate<2>(r, elapsed); break;
      case 3: iterate<3>(r, elapsed); break;
      case 4: iterate<4>(r, elapsed); break;
      case 8: iterate<8>(r, elapsed); break;
      case 13: iterate<13>(r, elapsed); break;
      case 16: iterate<16>(r, elapsed); break;
      default: iterate<0>(r, elapsed); break;
    }
    r.energy = energy(m_, r.labeling);
    if (r.status == SolverStatus::infeasible) {
      r.energy = infinity<T>();
    } else {
      // The claim of optimality rests on the exact energy and the bound with its rounding margin.
      const double tol = p_.optimality_tolerance * std::max(1.0, std::isfinite(static_cast<double>(r.energy))
                                                                     ? std::abs(static_cast<double>(r.energy))
                                                                     : 0.0);
      r.precision_limited = r.bound_margin > kPrecisionLimit * small_cost_scale(m_);
      const bool meets = static_cast<double>(r.energy) - static_cast<double>(r.lower_bound) <= tol;
      if (meets) r.status = SolverStatus::optimal;  // (a finite energy: +inf - bound is never <= tol)
      else if (r.status == SolverStatus::optimal) r.status = SolverStatus::converged;
      repair_infinite_result(m_, r);
    }
    r.time_s = elapsed();
    return r;
  }

  template <Label kL, class Clock>
  void iterate(TrwsResult<T>& r, Clock& elapsed) {
    const std::size_t n = m_.num_nodes();
    // The labelling of iteration t's messages is extracted during the forward pass of iteration t + 1 (it needs
    // exactly what that pass reads, so it costs no extra sweep over memory), and once more at the end.
    Labeling x(n, 0);
    double best = infinity<double>();
    auto take = [&](double e, std::size_t of_iteration) {
      if (e < best || r.labeling.empty()) {
        best = e;
        r.labeling = x;
      }
      if (p_.keep_history && of_iteration > 0) r.history[of_iteration - 1].energy = e;
    };
    double prev_bound = -infinity<double>();
    r.status = SolverStatus::iteration_limit;
    bool pending = false;  // extract the labelling of the previous iteration's messages in this forward pass
    double latest = infinity<double>();
    for (std::size_t it = 1; it <= p_.max_iterations; ++it) {
      double e_prev = 0;
      bool feasible = forward_pass<kL>(pending ? &x : nullptr, e_prev);
      const bool extracted = pending && feasible;
      if (extracted) {
        take(e_prev, it - 1);
        latest = e_prev;
      }
      pending = false;
      const double raw_bound = feasible ? backward_pass<kL>() : infinity<double>();
      // Equation: certified bound = computed bound - 16 eps(Msg) * magnitude (see the header).
      const double margin = rounding_margin(bound_magnitude_, static_cast<double>(std::numeric_limits<Msg>::epsilon()));
      const double bound = raw_bound - margin;
      r.iterations = it;
      if (!feasible || !std::isfinite(bound)) {
        r.lower_bound = infinity<T>();
        r.status = SolverStatus::infeasible;
        break;
      }
      pending = p_.extract_every > 0 && it % p_.extract_every == 0;
      if (bound > static_cast<double>(r.lower_bound)) {
        r.lower_bound = static_cast<T>(bound);
        r.bound_margin = margin;
      }
      const double t = elapsed();
      if (p_.keep_history) r.history.push_back(TrwsIteration{it, bound, std::nan(""), t});
      if (std::isfinite(best) && best - bound <= p_.optimality_tolerance * std::max(1.0, std::abs(best))) {
        r.status = SolverStatus::optimal;
        break;
      }
      if (p_.progress && !p_.progress(TrwsProgress{it, bound, latest, best, t, extracted ? &x : nullptr})) {
        r.status = SolverStatus::stopped_by_callback;
        break;
      }
      if (p_.bound_tolerance >= 0 && it > 1 && raw_bound - prev_bound <= p_.bound_tolerance) {
        r.status = SolverStatus::converged;
        break;
      }
      if (t > p_.time_limit_s) {
        r.status = SolverStatus::time_limit;
        break;
      }
      prev_bound = raw_bound;
    }
    // The last iteration's messages always give a labelling, whatever extract_every says.
    const bool final_messages = r.iterations > 0 && r.status != SolverStatus::infeasible;
    if (final_messages || r.labeling.empty()) take(extract<kL>(x), final_messages ? r.iterations : 0);
    if (r.status != SolverStatus::infeasible && std::isfinite(best) && best - static_cast<double>(r.lower_bound) <=
                                                    p_.optimality_tolerance * std::max(1.0, std::abs(best)))
      r.status = SolverStatus::optimal;
  }

 private:
  struct Slot {
    NodeId other;     ///< the neighbour's node id
    EdgeId edge;      ///< the model's edge id
    std::uint32_t k;  ///< the edge's index in message order: edges sorted by (earlier end, later end) position
  };
  // Per-edge pairwise data copied in message order, so the hot loops never touch the model's own edge arrays.
  using EdgeData = typename EdgeDataOf<M, kKind == PairwiseKind::potts || kKind == PairwiseKind::truncated_linear ||
                                                kKind == PairwiseKind::truncated_quadratic>::type;

  // ---------------------------------------------------------------------------------------------------------------
  // Setup
  void setup() {
    const std::size_t n = m_.num_nodes();
    if (!p_.order.empty()) {
      if (p_.order.size() != n)
        throw ModelError("trws: order has " + std::to_string(p_.order.size()) + " entries, model has " +
                         std::to_string(n) + " nodes");
      order_ = p_.order;
      std::vector<std::uint8_t> seen(n, 0);
      for (NodeId u : order_) {
        if (u >= n || seen[u]) throw ModelError("trws: order is not a permutation (node " + std::to_string(u) + ")");
        seen[u] = 1;
      }
    } else {
      order_.resize(n);
      std::iota(order_.begin(), order_.end(), NodeId{0});
    }
    pos_.assign(n, 0);
    for (std::size_t p = 0; p < n; ++p) pos_[order_[p]] = static_cast<NodeId>(p);

    // Labels and unaries.
    lmax_ = 1;
    label_offset_.assign(n + 1, 0);
    for (std::size_t u = 0; u < n; ++u) {
      const Label l = m_.num_labels(static_cast<NodeId>(u));
      lmax_ = std::max(lmax_, l);
      label_offset_[u + 1] = label_offset_[u] + l;
    }
    uniform_labels_ = n > 0 ? m_.num_labels(0) : 0;
    for (std::size_t u = 1; u < n && uniform_labels_ != 0; ++u)
      if (m_.num_labels(static_cast<NodeId>(u)) != uniform_labels_) uniform_labels_ = 0;
    unary_.reset(label_offset_[n], false);  // every entry is written below
    for (std::size_t u = 0; u < n; ++u) {
      const auto uu = static_cast<NodeId>(u);
      const Label lu = static_cast<Label>(label_offset_[u + 1] - label_offset_[u]);
      Msg* __restrict dst = unary_.data() + label_offset_[u];
      unsigned invalid = 0;
      if constexpr (has_unary_rows<M>::value) {  // contiguous rows: a branch-free vector loop
        const T* __restrict src = m_.unaries().row(uu);
        for (Label l = 0; l < lu; ++l) {
          invalid |= static_cast<unsigned>(!is_valid_cost(src[l]));
          dst[l] = static_cast<Msg>(src[l]);
        }
      } else {
        for (Label l = 0; l < lu; ++l) {
          const T c = m_.unary(uu, l);
          invalid |= static_cast<unsigned>(!is_valid_cost(c));
          dst[l] = static_cast<Msg>(c);
        }
      }
      if (invalid != 0)
        for (Label l = 0; l < lu; ++l)
          if (!is_valid_cost(m_.unary(uu, l)))
            throw ModelError("trws: unary cost of node " + std::to_string(u) + " label " + std::to_string(l) + " is invalid");
    }

    labels_.resize(n);
    for (std::size_t u = 0; u < n; ++u) labels_[u] = m_.num_labels(static_cast<NodeId>(u));

    // Adjacency by position: earlier neighbours first, then later ones. Message k of an edge is numbered in the
    // order the forward pass first writes it, so a node's messages lie close together in memory.
    const auto& g = m_.graph();
    if (g.num_edges() >= std::numeric_limits<std::uint32_t>::max()) throw ModelError("trws: too many edges");
    slot_begin_.assign(n + 1, 0);
    fwd_begin_.assign(n, 0);
    for (std::size_t p = 0; p < n; ++p) slot_begin_[p + 1] = slot_begin_[p] + g.degree(order_[p]);
    slots_.reset(slot_begin_[n], false);  // every slot is written below
    gamma_.assign(n, Msg(0));
    // LargeBuffer, not vector: 4 KiB page faults on fresh memory were most of the pose graph's 141 ms setup.
    LargeBuffer<std::uint32_t> edge_k;  // edge id -> message index, written by the edge's earlier end
    edge_k.reset(g.num_edges(), false);
    std::uint32_t next_k = 0;
    std::size_t span = 0;  // the longest distance in the order from a node back to its earliest neighbour
    for (std::size_t p = 0; p < n; ++p) {
      const NodeId u = order_[p];
      std::size_t back = 0;
      for (const auto& nb : g.neighbours(u))
        if (pos_[nb.node] < p) {
          ++back;
          span = std::max(span, p - pos_[nb.node]);
        }
      std::size_t b = slot_begin_[p], f = slot_begin_[p] + back;
      fwd_begin_[p] = f;
      for (const auto& nb : g.neighbours(u)) {
        if (pos_[nb.node] < p) {
          slots_[b++] = Slot{nb.node, nb.edge, edge_k[nb.edge]};
        } else {
          edge_k[nb.edge] = next_k;
          slots_[f++] = Slot{nb.node, nb.edge, next_k++};
        }
      }
      const std::size_t fwd = slot_begin_[p + 1] - fwd_begin_[p];
      const std::size_t ni = std::max(back, fwd);
      gamma_[p] = ni > 0 ? Msg(1) / static_cast<Msg>(ni) : Msg(0);
    }
    // Message stride: a power of two of bytes up to a cache line, whole cache lines beyond, so no message straddles
    // more lines than it must; the buffer is cache-line aligned.
    const std::size_t bytes = lmax_ * sizeof(Msg);
    std::size_t stride_bytes = sizeof(Msg);
    while (stride_bytes < bytes && stride_bytes < 64) stride_bytes *= 2;
    if (stride_bytes < bytes) stride_bytes = (bytes + 63) / 64 * 64;
    stride_ = stride_bytes / sizeof(Msg);
    messages_.reset(g.num_edges() * stride_);
    // The extraction accumulator of the node at position p is written by its earlier neighbours, from position
    // p - span on, and read and cleared at p: a ring of more than span slots holds every live one (a grid in
    // raster order needs a row's worth, not the image). Models whose span is most of the order get a slot per node.
    std::size_t ring = 1;
    while (ring <= span) ring *= 2;
    acc_mask_ = ring < n ? ring - 1 : ~std::size_t{0};
    acc_.reset((ring < n ? ring : n) * lmax_);
    if constexpr (!std::is_same_v<EdgeData, char>) {
      edge_data_.resize(g.num_edges());
      for (std::size_t e = 0; e < g.num_edges(); ++e) edge_data_[edge_k[e]] = m_.pairwise_function(static_cast<EdgeId>(e));
    }

    if constexpr (kKind == PairwiseKind::table) setup_tables(edge_k);
    if constexpr (kKind == PairwiseKind::functor) setup_functor_cache(edge_k);

    di_.resize(lmax_);
    h_.resize(3 * static_cast<std::size_t>(lmax_));  // h in the middle third, +inf pads (truncated linear windows)
    out_.resize(lmax_);
    scratch_.resize(3 * static_cast<std::size_t>(lmax_) + 2);
    iscratch_.resize(lmax_ + 1);
    zscratch_.resize(lmax_ + 2);
    if constexpr (kKind == PairwiseKind::functor) {
      block_.resize(static_cast<std::size_t>(lmax_) * lmax_);
      block_t_.resize(static_cast<std::size_t>(lmax_) * lmax_);
    }
#ifndef NDEBUG
    // Debug builds poison the scratch buffers: a kernel that reads an entry it did not write (the trap of a known
    // implementation's Potts-as-general path) turns the bound into NaN, which the tests catch.
    for (auto* buf : {&di_, &h_, &out_, &scratch_, &block_, &block_t_})
      std::fill(buf->begin(), buf->end(), std::numeric_limits<Msg>::quiet_NaN());
#endif
    std::fill(h_.begin(), h_.begin() + lmax_, detail::kInf<Msg>);
    std::fill(h_.end() - lmax_, h_.end(), detail::kInf<Msg>);
  }

  /// A distinct table in both orientations (sender u's labels as rows, sender v's), each with its rows' minima
  /// and then maxima.
  struct TableRef {
    const Msg* u;
    const Msg* u_bounds;
    const Msg* v;
    const Msg* v_bounds;
  };

  // Tables in Msg, once per distinct table (shared tables stay shared) and orientation, each with its rows' bounds:
  // sender u's labels as rows (as the model stores it) and sender v's (transposed). When the model's values are
  // already Msg, the first is the model's own table and only its bounds are stored (1cb6: 19.8 -> 12.7 MB).
  static constexpr bool kOwnForward = !std::is_same_v<T, Msg>;
  void setup_tables(const LargeBuffer<std::uint32_t>& edge_k) {
    const std::size_t ne = m_.num_edges();
    // First each distinct table's place, then one allocation (growing a vector table by table touched fresh memory
    // again at every reallocation; page faults are the dear part of setup here).
    table_of_.resize(ne);
    std::vector<EdgeId> first_use;  // one edge per distinct table, in the order of table_refs_
    constexpr std::uint32_t kUnplaced = ~std::uint32_t{0};
    auto place = [&](std::uint32_t& index, EdgeId e) {
      if (index == kUnplaced) {
        index = static_cast<std::uint32_t>(first_use.size());
        first_use.push_back(e);
      }
      table_of_[edge_k[e]] = index;
    };
    if constexpr (has_table_ids<M>::value) {  // dense ids: an array, not a hash map (a tenth of 1cb6's setup)
      std::vector<std::uint32_t> by_id(m_.num_tables(), kUnplaced);
      for (std::size_t e = 0; e < ne; ++e) place(by_id[m_.table_id(static_cast<EdgeId>(e))], static_cast<EdgeId>(e));
    } else {
      std::unordered_map<const T*, std::uint32_t> by_data;
      for (std::size_t e = 0; e < ne; ++e) {
        const auto id = static_cast<EdgeId>(e);
        place(by_data.try_emplace(m_.pairwise_function(id).data, kUnplaced).first->second, id);
      }
    }
    std::vector<std::size_t> offset(first_use.size() + 1, 0);
    for (std::size_t i = 0; i < first_use.size(); ++i) {
      const auto t = m_.pairwise_function(first_use[i]);
      offset[i + 1] = offset[i] + stored_size(t.rows, t.cols);
    }
    table_store_.reset(offset.back(), false);  // every entry is written below
    table_refs_.resize(first_use.size());
    for (std::size_t i = 0; i < first_use.size(); ++i) {
      const EdgeId e = first_use[i];
      const auto t = m_.pairwise_function(e);
      const Label rows = t.rows, cols = t.cols;
      Msg* at = table_store_.data() + offset[i];
      Msg* bounds = at + (kOwnForward ? static_cast<std::size_t>(rows) * cols : 0);  // then the transposed copy
      // Check (and copy) in one branch-free pass per row (vector code; a throw inside the loop kept it scalar).
      unsigned invalid = 0;
      for (Label r = 0; r < rows; ++r) {
        const T* __restrict src = t.row(r);
        Msg* __restrict dst = at + static_cast<std::size_t>(r) * cols;
        for (Label j = 0; j < cols; ++j) {
          const T c = src[j];
          invalid |= static_cast<unsigned>(!is_valid_cost(c));
          if constexpr (kOwnForward) dst[j] = static_cast<Msg>(c);
        }
      }
      if (invalid != 0) throw ModelError("trws: pairwise cost of edge " + std::to_string(e) + " is invalid");
      table_refs_[i] = complete_copies(forward_entries(t, at), bounds, rows, cols);
    }
  }
  /// Values stored per distinct table: its forward copy unless the model's own is used, then the two copies' bounds
  /// and the transposed entries.
  static std::size_t stored_size(Label rows, Label cols) {
    return (kOwnForward ? static_cast<std::size_t>(rows) * cols : 0) + 2 * std::size_t{rows} + copy_size(cols, rows);
  }
  /// The entries with sender u's labels as rows: the model's own table, or its converted copy at `copy`.
  static const Msg* forward_entries(const TableView<T>& t, const Msg* copy) {
    if constexpr (kOwnForward) {
      (void)t;
      return copy;
    } else {
      (void)copy;
      return t.data;
    }
  }

  /// A converted table copy: rows x cols entries (sender-major), then each row's minimum and maximum
  /// (min_convolve_table_bounded skips rows with them).
  static std::size_t copy_size(Label rows, Label cols) { return static_cast<std::size_t>(rows) * cols + 2 * std::size_t{rows}; }
  /// From a table's rows x cols entries at fwd: its rows' minima and maxima at `at` (rows each), then the transposed
  /// copy, then its own rows' bounds (the columns'): copy_size(cols, rows) + 2 rows values from `at`.
  static TableRef complete_copies(const Msg* __restrict fwd, Msg* at, Label rows, Label cols) {
    Msg* __restrict fwd_bounds = at;
    Msg* __restrict bwd = at + 2 * std::size_t{rows};
    Msg* __restrict col_lo = bwd + static_cast<std::size_t>(rows) * cols;
    // Each copy's row bounds are running minima and maxima down its columns, taken over the other copy's rows:
    // element-wise over contiguous rows (vector code; a per-row reduction is a serial compare chain without
    // -ffast-math). The transpose goes in square tiles, so neither side walks a whole column at a time.
    column_bounds(fwd, rows, cols, col_lo, col_lo + cols);
    constexpr Label kTile = 16;
    for (Label i0 = 0; i0 < rows; i0 += kTile) {
      const Label i1 = std::min<Label>(rows, i0 + kTile);
      for (Label j0 = 0; j0 < cols; j0 += kTile) {
        const Label j1 = std::min<Label>(cols, j0 + kTile);
        for (Label j = j0; j < j1; ++j)
          for (Label i = i0; i < i1; ++i) bwd[static_cast<std::size_t>(j) * rows + i] = fwd[static_cast<std::size_t>(i) * cols + j];
      }
    }
    column_bounds(bwd, cols, rows, fwd_bounds, fwd_bounds + rows);
    return TableRef{fwd, fwd_bounds, bwd, col_lo};
  }
  /// lo[j], hi[j]: the minimum and maximum of column j of the rows x cols entries at m.
  static void column_bounds(const Msg* __restrict m, Label rows, Label cols, Msg* __restrict lo, Msg* __restrict hi) {
    for (Label j = 0; j < cols; ++j) {
      lo[j] = detail::kInf<Msg>;
      hi[j] = -detail::kInf<Msg>;
    }
    for (Label i = 0; i < rows; ++i) {
      const Msg* __restrict r = m + static_cast<std::size_t>(i) * cols;
      for (Label j = 0; j < cols; ++j) {
        lo[j] = r[j] < lo[j] ? r[j] : lo[j];
        hi[j] = r[j] > hi[j] ? r[j] : hi[j];
      }
    }
  }
  /// The message kernel on converted copies: `table` with the sender's labels as rows and its rows' bounds at lo,
  /// `other` the same costs with the receiver's labels as rows. The bounded kernel needs rows worth skipping: for
  /// receivers with fewer than 8 labels the rows are too short (a scalar loop each), so `other` is read as a
  /// reduction over the sender's labels; senders with fewer than 8 labels take the plain kernel (1cb6, 100
  /// iterations: 143 -> 125 ms with both; triplepoint4 as 4 x 4 tables: 0.93 -> 2.3 ms per iteration with the
  /// bounded kernel, so two short ends stay with the plain one).
  static void min_convolve_copy(const Msg* h, Label rows, Label cols, const Msg* table, const Msg* lo, const Msg* other,
                                Msg* out) {
    if (rows < 8)
      detail::min_convolve_table(h, rows, cols, table, out);
    else if (cols < 8)
      detail::min_convolve_table_receiver_major(h, rows, cols, other, out);
    else
      detail::min_convolve_table_bounded(h, rows, cols, table, lo, lo + rows, out);
  }

  /// Functor tables computed once, both orientations, when they fit in p_.functor_table_cache_bytes.
  void setup_functor_cache(const LargeBuffer<std::uint32_t>& edge_k) {
    const auto& g = m_.graph();
    const std::size_t ne = g.num_edges();
    std::size_t entries = 0;
    for (std::size_t e = 0; e < ne; ++e) {
      const auto ed = g.edge(static_cast<EdgeId>(e));
      entries += copy_size(labels_[ed.u], labels_[ed.v]) + copy_size(labels_[ed.v], labels_[ed.u]);
    }
    if (p_.functor_table_cache_bytes == 0 || entries * sizeof(Msg) > p_.functor_table_cache_bytes) return;
    table_store_.reset(entries, false);  // every entry is written below
    table_refs_.resize(ne);
    table_of_.resize(ne);
    std::size_t at = 0;
    for (std::size_t e = 0; e < ne; ++e) {
      const auto ed = g.edge(static_cast<EdgeId>(e));
      const Label lu = labels_[ed.u], lv = labels_[ed.v];
      const std::size_t size = static_cast<std::size_t>(lu) * lv;
      Msg* fwd = table_store_.data() + at;
      fill_from_model(ed.u, ed.v, static_cast<EdgeId>(e), fwd);
      unsigned invalid = 0;  // branch-free, as in setup_tables
      for (std::size_t i = 0; i < size; ++i) invalid |= static_cast<unsigned>(!is_valid_cost(fwd[i]));
      if (invalid != 0) throw ModelError("trws: pairwise cost of edge " + std::to_string(e) + " is invalid");
      table_refs_[e] = complete_copies(fwd, fwd + size, lu, lv);
      table_of_[edge_k[e]] = static_cast<std::uint32_t>(e);
      at += copy_size(lu, lv) + copy_size(lv, lu);
    }
    functor_cached_ = true;
  }

  std::size_t memory_bytes() const {
    return messages_.size() * sizeof(Msg) + slots_.size() * sizeof(Slot) + unary_.size() * sizeof(Msg) +
           edge_data_.capacity() * sizeof(EdgeData) + labels_.capacity() * sizeof(Label) +
           acc_.size() * sizeof(Msg) +
           table_store_.size() * sizeof(Msg) + table_refs_.capacity() * sizeof(TableRef) + table_of_.capacity() * sizeof(std::uint32_t) +
           (slot_begin_.capacity() + fwd_begin_.capacity() + label_offset_.capacity()) * sizeof(std::size_t) +
           (order_.capacity() + pos_.capacity()) * sizeof(NodeId) + gamma_.capacity() * sizeof(Msg);
  }

  // ---------------------------------------------------------------------------------------------------------------
  // Message passing

  Msg* message(std::uint32_t k) { return messages_.data() + static_cast<std::size_t>(k) * stride_; }

  /// Tables of Msg for every edge: a table model's, or a functor model's when they were cached at setup.
  bool has_tables() const { return kKind == PairwiseKind::table || functor_cached_; }
  /// The slot's table with the labels of `from` as rows (sender-major when `from` sends), `to` the slot's other end.
  const Msg* table_from(const Slot& s, NodeId from, NodeId to) const {
    const TableRef& t = table_refs_[table_of_[s.k]];
    return from < to ? t.u : t.v;
  }
  /// The message kernel on the slot's tables, `from` sending (min_convolve_copy).
  void min_convolve_tables(const Slot& s, NodeId from, const Msg* h, Label l_from, Label l_to, Msg* out) const {
    const TableRef& t = table_refs_[table_of_[s.k]];
    if (from < s.other)
      min_convolve_copy(h, l_from, l_to, t.u, t.u_bounds, t.v, out);
    else
      min_convolve_copy(h, l_from, l_to, t.v, t.v_bounds, t.u, out);
  }

  /// d[x] = base[x] + the messages of slots [first, last), x < L.
  template <Label kL>
  void sum_messages(const Msg* __restrict base, std::size_t first, std::size_t last, Label L_dynamic, Msg* __restrict d) {
    // __restrict and a local sum: the buffers never overlap, and the compiler keeps a fixed-length sum in vector
    // registers across the slots (a sum kept in d is unrolled into scalar loads and stores, as it cannot prove
    // that a store to d leaves the messages unchanged).
    if constexpr (kL > 0) {
      Msg sum[kL];
      for (Label x = 0; x < kL; ++x) sum[x] = base[x];
      for (std::size_t s = first; s < last; ++s) {
        const Msg* __restrict msg = message(slots_[s].k);
GMOPT_DETAIL_NO_UNROLL
        for (Label x = 0; x < kL; ++x) sum[x] += msg[x];
      }
      for (Label x = 0; x < kL; ++x) d[x] = sum[x];
    } else {
      const Label L = L_dynamic;
      for (Label x = 0; x < L; ++x) d[x] = base[x];  // a plain loop: std::copy of a few labels becomes a memmove call
      for (std::size_t s = first; s < last; ++s) {
        const Msg* __restrict msg = message(slots_[s].k);
        for (Label x = 0; x < L; ++x) d[x] += msg[x];
      }
    }
  }

  /// D_i = theta_i + all incoming messages, into di_.
  template <Label kL>
  void gather(std::size_t p, NodeId u, Label L) {
    sum_messages<kL>(unary_.data() + label_offset_[u], slot_begin_[p], slot_begin_[p + 1], L, di_.data());
  }

  /// Replaces the message on edge e (currently M_ji, into i = u) by M_ij (into j = other); returns its minimum,
  /// which has been subtracted.
  /// With kAccumulate, also adds theta_uv(xu, .) to the receiver's extraction accumulator acc_.
  template <Label kL, bool kAccumulate = false>
  Msg send(NodeId u, Label lu_dynamic, const Slot& s, Msg gamma, Label xu = 0) {
    const Label lu = kL > 0 ? kL : lu_dynamic;
    Msg* __restrict msg = message(s.k);  // message, D_i, h and out are distinct buffers (see gather)
    const Msg* __restrict d = di_.data();
    Msg* __restrict h = h_.data() + lmax_;
GMOPT_DETAIL_NO_UNROLL
    for (Label x = 0; x < lu; ++x) {
      const Msg t = gamma * d[x] - msg[x];  // NaN for inf - inf: replaced, as a select (vector blend), not a branch
      h[x] = d[x] == detail::kInf<Msg> ? detail::kInf<Msg> : t;
    }
    const NodeId v = s.other;
    const Label lv = kL > 0 ? kL : labels_[v];
    Msg* __restrict out = out_.data();
    if constexpr (kKind == PairwiseKind::functor && !kFusedFunctor)
      if (!functor_cached_) fill_functor_block(u, lu, v, lv, s.edge);
    if constexpr (kAccumulate) accumulate_row(u, xu, v, lv, s);
    if constexpr (kKind == PairwiseKind::table) {
      min_convolve_tables(s, u, h, lu, lv, out);
    } else if constexpr (kKind == PairwiseKind::potts) {
      const Msg w = static_cast<Msg>(edge_data_[s.k].weight);
      if (w >= Msg(0) && lu == lv) {
        // Fused kernel and normalisation: the minimum of the new message is min_x h(x), so
        // M(y) = min(h(y), min h + w) - min h = min(h(y) - min h, w).
        const Msg mh = min_of<kL>(h, lu);
        if (mh == detail::kInf<Msg>) {
          infeasible_ = true;
          std::fill(msg, msg + lv, Msg(0));
          return mh;
        }
GMOPT_DETAIL_NO_UNROLL
        for (Label y = 0; y < lv; ++y) {
          const Msg t = h[y] - mh;
          msg[y] = t < w ? t : w;
        }
        return mh;
      }
      min_convolve_potts(h, lu, lv, w, out);
    } else if constexpr (kKind == PairwiseKind::truncated_linear) {
      const auto& f = edge_data_[s.k];
      if constexpr (kL > 0) {  // every node has kL labels; the kernel normalises (its minimum is min h)
        const Msg mh = min_convolve_truncated_linear_fixed<kL>(h, static_cast<Msg>(f.weight), static_cast<Msg>(f.truncation), msg);
        if (mh == detail::kInf<Msg>) {
          infeasible_ = true;
          std::fill(msg, msg + lv, Msg(0));
        }
        return mh;
      } else {
        min_convolve_truncated_linear(h, lu, lv, static_cast<Msg>(f.weight), static_cast<Msg>(f.truncation), out,
                                    scratch_.data());
      }
    } else if constexpr (kKind == PairwiseKind::truncated_quadratic) {
      const auto& f = edge_data_[s.k];
      min_convolve_truncated_quadratic(h, lu, lv, static_cast<Msg>(f.weight), static_cast<Msg>(f.truncation), out,
                                       iscratch_.data(), zscratch_.data());
    } else if constexpr (kFusedFunctor) {
      if (functor_cached_)
        min_convolve_tables(s, u, h, lu, lv, out);
      else
        m_.pairwise_min_convolve(u, v, h, out);
    } else {
      if (functor_cached_)
        min_convolve_tables(s, u, h, lu, lv, out);
      else
        min_convolve_table(h, lu, lv, block_.data(), out);
    }
    const Msg mn = min_of<kL>(out, lv);
    if (mn == detail::kInf<Msg>) {
      infeasible_ = true;
      std::fill(msg, msg + lv, Msg(0));
      return mn;
    }
GMOPT_DETAIL_NO_UNROLL
    for (Label y = 0; y < lv; ++y) msg[y] = out[y] - mn;
    return mn;
  }

  template <Label kL>
  static Msg max_finite_abs(const Msg* x, Label n_dynamic) {
    const Label n = kL > 0 ? kL : n_dynamic;
    Msg mx = 0;
    for (Label i = 0; i < n; ++i) {
      const Msg a = std::abs(x[i]);
      mx = a != detail::kInf<Msg> && a > mx ? a : mx;
    }
    return mx;
  }
  template <Label kL>
  static Msg min_of(const Msg* x, Label n) {
    if constexpr (kL > 0) {
      (void)n;
      return detail::min_value_fixed<kL>(x);
    } else {
      return detail::min_value(x, n);
    }
  }

  /// acc_[v] += theta(xu, .) over the labels of v, for the sender u labelled xu (the row of the sender-major table).
  Msg* acc_of(std::size_t p) { return acc_.data() + (p & acc_mask_) * lmax_; }

  void accumulate_row(NodeId u, Label xu, NodeId v, Label lv, const Slot& s) {
    Msg* acc = acc_of(pos_[v]);
    if constexpr (kFusedFunctor) {
      if (!functor_cached_) {  // no table was written: the row from the model, one cost at a time
        for (Label y = 0; y < lv; ++y)
          acc[y] += static_cast<Msg>(u < v ? pairwise_cost(m_, s.edge, u, v, xu, y) : pairwise_cost(m_, s.edge, v, u, y, xu));
        return;
      }
    }
    if constexpr (kKind == PairwiseKind::table || kKind == PairwiseKind::functor) {
      // A functor's table is in block_ (filled by send) unless cached.
      const Msg* row = (has_tables() ? table_from(s, u, v) : block_.data()) + static_cast<std::size_t>(xu) * lv;
      for (Label y = 0; y < lv; ++y) acc[y] += row[y];
    } else {
      const auto& f = edge_data_[s.k];
      for (Label y = 0; y < lv; ++y) acc[y] += static_cast<Msg>(f(xu, y));
    }
  }

  /// Sender-major block (rows: labels of the sender u) from a functor model, into block_.
  void fill_functor_block(NodeId u, Label lu, NodeId v, Label lv, EdgeId e) {
    if constexpr (std::is_same_v<T, Msg> && has_pairwise_table<M>::value) {
      (void)lu;
      (void)lv;
      (void)e;
      m_.pairwise_table(u, v, block_.data());  // either order: rows are labels of the first node
    } else if (u < v) {
      fill_from_model(u, v, e, block_.data());
    } else {
      fill_from_model(v, u, e, block_t_.data());  // rows: labels of v (the receiver)
      for (Label a = 0; a < lu; ++a)
        for (Label b = 0; b < lv; ++b)
          block_[static_cast<std::size_t>(a) * lv + b] = block_t_[static_cast<std::size_t>(b) * lu + a];
    }
  }

  void fill_from_model(NodeId a, NodeId b, EdgeId e, Msg* out) {
    if constexpr (std::is_same_v<T, Msg> && has_pairwise_table<M>::value) {
      (void)e;
      m_.pairwise_table(a, b, out);
    } else {
      const Label la = m_.num_labels(a), lb = m_.num_labels(b);
      for (Label i = 0; i < la; ++i)
        for (Label j = 0; j < lb; ++j) out[static_cast<std::size_t>(i) * lb + j] = static_cast<Msg>(pairwise_cost(m_, e, a, b, i, j));
    }
  }

  /// One forward pass. With x given, also assigns the sequential labelling of the messages as they were before
  /// this pass (see extract()) and puts its energy in e.
  template <Label kL>
  bool forward_pass(Labeling* x, double& e) {
    infeasible_ = false;
    const std::size_t n = order_.size();
    e = static_cast<double>(m_.constant());
    for (std::size_t p = 0; p < n; ++p) {
      const NodeId u = order_[p];
      const Label L = kL > 0 ? kL : labels_[u];
      if (x != nullptr) {
        // Later neighbours' messages first: extraction and the pass share unary + sum of those (in out_, which
        // send() overwrites anyway; not h_, whose +inf pads the truncated linear kernel keeps between messages).
        const Msg* un = unary_.data() + label_offset_[u];
        Msg* sel = out_.data();
        sum_messages<kL>(un, fwd_begin_[p], slot_begin_[p + 1], L, sel);
        sum_messages<kL>(sel, slot_begin_[p], fwd_begin_[p], L, di_.data());  // D_u: plus the earlier ones
        // acc_ holds sum over earlier neighbours k of theta_ku(x_k, .), added by k when it sent its message.
        Msg* acc = acc_of(p);
        for (Label y = 0; y < L; ++y) sel[y] += acc[y];
        const Label best = argmin(sel, L);
        (*x)[u] = best;
        e += static_cast<double>(un[best]) + static_cast<double>(acc[best]);
        for (Label y = 0; y < L; ++y) acc[y] = Msg(0);
      } else {
        gather<kL>(p, u, L);
      }
      if (x != nullptr) {
        const Label xu = (*x)[u];
        for (std::size_t s = fwd_begin_[p]; s < slot_begin_[p + 1]; ++s) send<kL, true>(u, L, slots_[s], gamma_[p], xu);
      } else {
        for (std::size_t s = fwd_begin_[p]; s < slot_begin_[p + 1]; ++s) send<kL>(u, L, slots_[s], gamma_[p]);
      }
      if (infeasible_) return false;
    }
    return true;
  }

  static Label argmin(const Msg* d, Label L) { return argmin_first(d, L); }

  /// theta_u(x_u) + sum over earlier neighbours k of theta_ku(x_k, x_u): node u's share of E(x), in double.
  double fixed_cost(NodeId u, Label xu, const Labeling& x, std::size_t p) {
    double c = static_cast<double>(unary_[label_offset_[u] + xu]);
    for (std::size_t s = slot_begin_[p]; s < fwd_begin_[p]; ++s) {
      const Slot& sl = slots_[s];
      const NodeId k = sl.other;
      c += static_cast<double>(k < u ? pairwise_value(sl, k, u, x[k], xu) : pairwise_value(sl, u, k, xu, x[k]));
    }
    return c;
  }

  /// theta_ab(la, lb) of the slot's edge, a < b the model's orientation.
  Msg pairwise_value(const Slot& sl, NodeId a, NodeId b, Label la, Label lb) const {
    if constexpr (kKind == PairwiseKind::table || kKind == PairwiseKind::functor) {
      if (has_tables()) return table_from(sl, a, b)[static_cast<std::size_t>(la) * labels_[b] + lb];
      return static_cast<Msg>(pairwise_cost(m_, sl.edge, a, b, la, lb));
    } else {
      (void)a;
      (void)b;
      return static_cast<Msg>(edge_data_[sl.k](la, lb));
    }
  }

  template <Label kL>
  double backward_pass() {
    infeasible_ = false;
    double bound = static_cast<double>(m_.constant());
    double magnitude = std::abs(bound);  // of the numbers the bound is computed from, for its rounding margin
    for (std::size_t p = order_.size(); p-- > 0;) {
      const NodeId u = order_[p];
      const Label L = kL > 0 ? kL : labels_[u];
      gather<kL>(p, u, L);
      Msg* __restrict d = di_.data();
      const Msg mn = min_of<kL>(d, L);
      if (mn == detail::kInf<Msg>) return infinity<double>();
      magnitude += static_cast<double>(max_finite_abs<kL>(d, L));
GMOPT_DETAIL_NO_UNROLL
      for (Label x = 0; x < L; ++x) d[x] -= mn;  // inf - finite stays inf
      bound += static_cast<double>(mn);
      for (std::size_t s = slot_begin_[p]; s < fwd_begin_[p]; ++s) {
        const double c = static_cast<double>(send<kL>(u, L, slots_[s], gamma_[p]));
        bound += c;
        magnitude += std::abs(c);
        if (infeasible_) return infinity<double>();
      }
    }
    bound_magnitude_ = magnitude;
    return bound;
  }

  /// Sequential labelling from the current messages: x_u minimises theta_u + costs to the already labelled earlier
  /// neighbours + messages from the later ones. Returns its energy (in double, from Msg-precision costs).
  template <Label kL>
  double extract(Labeling& x) {
    const std::size_t n = order_.size();
    double e = static_cast<double>(m_.constant());
    for (std::size_t p = 0; p < n; ++p) {
      const NodeId u = order_[p];
      const Label L = kL > 0 ? kL : labels_[u];
      const Msg* un = unary_.data() + label_offset_[u];
      Msg* d = di_.data();
      for (Label y = 0; y < L; ++y) d[y] = un[y];
      for (std::size_t s = slot_begin_[p]; s < fwd_begin_[p]; ++s) add_column<kL>(u, L, slots_[s], x[slots_[s].other], d);
      for (std::size_t s = fwd_begin_[p]; s < slot_begin_[p + 1]; ++s) {
        const Msg* msg = message(slots_[s].k);
        for (Label y = 0; y < L; ++y) d[y] += msg[y];
      }
      x[u] = argmin(d, L);
      e += fixed_cost(u, x[u], x, p);
    }
    return e;
  }

  /// column[y] += theta(x_k, y) for the earlier neighbour k = s.other labelled xk, y over the labels of u.
  template <Label kL>
  void add_column(NodeId u, Label lu_dynamic, const Slot& s, Label xk, Msg* column) {
    const Label lu = kL > 0 ? kL : lu_dynamic;
    const NodeId k = s.other;
    if constexpr (kKind == PairwiseKind::table || kKind == PairwiseKind::functor) {
      if (has_tables()) {
        const Msg* row = table_from(s, k, u) + static_cast<std::size_t>(xk) * lu;
        for (Label y = 0; y < lu; ++y) column[y] += row[y];
        return;
      }
      for (Label y = 0; y < lu; ++y)
        column[y] += static_cast<Msg>(k < u ? pairwise_cost(m_, s.edge, k, u, xk, y) : pairwise_cost(m_, s.edge, u, k, y, xk));
    } else {
      const auto& f = edge_data_[s.k];
      for (Label y = 0; y < lu; ++y) column[y] += static_cast<Msg>(f(xk, y));
    }
  }

  const M& m_;
  const TrwsParams& p_;
  std::vector<NodeId> order_, pos_;
  std::vector<std::size_t> label_offset_, slot_begin_, fwd_begin_;
  LargeBuffer<Slot> slots_;
  std::vector<EdgeData> edge_data_;
  std::vector<Label> labels_;
  std::vector<Msg> gamma_;
  LargeBuffer<Msg> table_store_;
  LargeBuffer<Msg> unary_;
  LargeBuffer<Msg> messages_;
  std::size_t stride_ = 1;
  std::vector<TableRef> table_refs_;
  std::vector<std::uint32_t> table_of_;  ///< message index -> its edge's entry in table_refs_
  std::vector<Msg> di_, h_, out_, scratch_, block_, block_t_;
  LargeBuffer<Msg> acc_;  ///< costs to the already labelled earlier neighbours, lmax_ per slot of a ring (acc_of)
  std::size_t acc_mask_ = ~std::size_t{0};  ///< position -> ring slot; all ones: a slot per position
  std::vector<Label> iscratch_;
  std::vector<double> zscratch_;
  Label lmax_ = 1;
  Label uniform_labels_ = 0;  ///< the label count of every node, or 0 if they differ
  bool infeasible_ = false;
  double bound_magnitude_ = 0;  ///< of the last backward pass's bound, for its rounding margin
  bool functor_cached_ = false;  ///< a functor model's tables are in table_store_ (setup_functor_cache)
};

}  // namespace detail

/// Runs TRW-S on m. Msg is the message type (double or float).
template <class Msg = double, class M>
TrwsResult<value_type_t<M>> trws(const M& m, const TrwsParams& params = {}) {
  static_assert(std::is_floating_point_v<Msg>, "TRW-S messages are float or double");
  return detail::TrwsSolver<M, Msg>(m, params).run();
}

}  // namespace gmopt
