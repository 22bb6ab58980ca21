#pragma once
// Move-making solvers: alpha-expansion and alpha-beta swap (Y. Boykov, O. Veksler, R. Zabih, "Fast approximate energy
// minimization via graph cuts", PAMI 2001), each move an exact binary problem solved by BK max-flow.
//
// Minimise E(x) = const + sum_u theta_u(x_u) + sum_uv theta_uv(x_u, x_v) for any model of the model concept.
//
// Expansion on alpha: every node keeps its label (binary 0) or takes alpha (1). With A = theta(x_u, x_v),
// B = theta(x_u, alpha), C = theta(alpha, x_v), D = theta(alpha, alpha) the move's pairwise term is submodular iff
// A + D <= B + C, which holds for every move when theta_uv is a metric (Potts, truncated linear). Swap on (alpha,
// beta): the nodes labelled alpha or beta choose between the two (0 = alpha, 1 = beta), the others stay; its terms
// are submodular when theta_uv is a semimetric (also truncated quadratic). The solvers check this on every term of
// every move they make and throw ModelError naming the edge and labels otherwise (fusion moves, fusion.hpp, take any
// energy). A move is applied when it lowers the energy. Swap's cycle visits every label pair in
// Params::label_order and the solver stops after a cycle without improvement (status converged); expansion runs
// adaptive cycles by default (a pass revisits only the labels whose move just gained, while they are few; see
// run_adaptive_expansion) and stops when no label's move gains on the final labelling, or with full cycles as swap
// does. Both also stop after max_cycles passes, at the time limit or when the progress callback returns false. The
// start is every node at label 0 unless Params::initial says otherwise.
//
// Guarantees: the energy never rises (each cycle's labelling is kept only if its exact energy is not above the
// previous one's); with a metric, a local optimum of expansion moves is within 2 max(theta_uv(a,b), a != b) /
// min(theta_uv(a,b), a != b) of the optimum (2 for Potts; the tests check it against exhaustive search).
//
// Infinite costs: inside a move +inf is replaced by K = 1 + 2 (sum over the move's terms of their largest finite
// |entry|), so a move never chooses an infinite term when a finite choice exists and no capacity is infinite. A
// labelling still +inf at the end goes through the feasibility repair (feasibility.hpp). No lower bound.
//
// Cost per move: the moving nodes are listed (with the map from model nodes, kept for the whole run), leaving out
// those whose unaries alone decide (a gain of keeping their choice larger than everything their edges can change,
// node_pairwise_ranges: they keep it in every optimum of the move); then one walk over their terms writes them
// straight into a BkMaxflow, reset and reused from move to move, and sums the energy of "no move" on the way. A
// move with a +inf term is walked twice more (for K, then with it), so only such moves pay for K. A move that
// failed is not solved again while the labelling has not changed.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "gmopt/core/error.hpp"
#include "gmopt/detail/cold.hpp"
#include "gmopt/core/types.hpp"
#include "gmopt/maxflow/binary_terms.hpp"
#include "gmopt/maxflow/bk_maxflow.hpp"
#include "gmopt/model/concept.hpp"
#include "gmopt/model/energy.hpp"
#include "gmopt/solvers/feasibility.hpp"
#include "gmopt/solvers/result.hpp"

namespace gmopt {

struct MoveProgress {
  std::size_t cycle = 0;  ///< 1-based
  double energy = 0;      ///< exact energy after the cycle
  double time_s = 0;      ///< since the start
};

struct MoveParams {
  std::size_t max_cycles = 100;
  double time_limit_s = infinity<double>();  ///< checked after every move
  std::vector<Label> label_order;            ///< the labels in the order they are visited; empty: 0, 1, ...
  /// The start; empty: every node at label 0, as gco and OpenGM start, so that results compare like for like
  /// (unary_argmin_labeling(m) is the other common start; on tsukuba it ends expansion 127 higher and swap 203
  /// lower: neither start is better in general).
  Labeling initial;
  std::function<bool(const MoveProgress&)> progress;  ///< after every cycle; return false to stop
  /// Expansion: adaptive cycles (after a pass, the next one visits only the labels whose move gained, while they
  /// are fewer than half; see run_adaptive_expansion), the schedule of gco v3's expansion. false: every cycle
  /// visits every label. Both end in a labelling no expansion move improves. Swap always runs full cycles.
  bool adaptive_cycles = true;
};

struct MoveCycle {
  std::size_t cycle = 0;
  double energy = 0;
  double time_s = 0;
};

template <class T = Energy>
struct MoveResult : SolverResult<T> {
  std::vector<MoveCycle> history;  ///< energy after every cycle (cycle 0: the start)
  std::size_t moves = 0;           ///< moves applied
  double setup_time_s = 0;         ///< the start labelling and its energy
};

namespace detail {

/// The move's nodes and their two labels (choice 0 and 1), with the map back from model nodes.
struct MoveNodes {
  struct Entry {
    NodeId node;
    std::array<Label, 2> labels;
    bool now;  ///< the node's choice in "no move"
    double unary[2];  ///< theta_u(labels[0]), theta_u(labels[1])
  };
  std::vector<Entry> entries;
  std::vector<std::uint32_t> index;  ///< model node -> move node, UINT32_MAX for nodes that keep their label
};

[[noreturn]] GMOPT_DETAIL_COLD inline void reject_move_term(const char* solver, const char* property, NodeId u, NodeId v,
                                          const std::array<Label, 2>& lu, const std::array<Label, 2>& lv) {
  throw ModelError(std::string(solver) + ": the pairwise term of edge (" + std::to_string(u) + ", " + std::to_string(v) +
                   ") is not a " + property + ": the move from labels (" +
                   std::to_string(lu[0]) + ", " + std::to_string(lv[0]) + ") to (" + std::to_string(lu[1]) + ", " +
                   std::to_string(lv[1]) + ") is not submodular; use fusion moves for such energies");
}

/// The rounding margin of the submodularity check, out of line: almost every term passes A + D <= B + C exactly.
GMOPT_DETAIL_COLD inline void require_submodular_within_rounding(double A, double B, double C, double D, const char* solver,
                                                             const char* property, NodeId u, NodeId v,
                                                             const std::array<Label, 2>& lu,
                                                             const std::array<Label, 2>& lv) {
  if (std::isinf(B) || std::isinf(C)) return;  // B + C = +inf: nothing can exceed it
  const double lhs = A + D, rhs = B + C;
  if (lhs <= rhs + 1e-9 * std::max({1.0, std::abs(lhs), std::abs(rhs)})) return;
  reject_move_term(solver, property, u, v, lu, lv);
}

/// Throws unless the move term A + D <= B + C (up to rounding). The labels only go into the message.
inline void require_submodular(double A, double B, double C, double D, const char* solver, const char* property,
                               NodeId u, NodeId v, const std::array<Label, 2>& lu, const std::array<Label, 2>& lv) {
  if (A + D <= B + C) return;
  require_submodular_within_rounding(A, B, C, D, solver, property, u, v, lu, lv);
}

/// Walks the move's terms once, node by node in the order of mn.entries: pair(i, j, A, B, C, D) for each edge
/// from i to a later moving node j (rows: i's choice), then unary(i, c0, c1) with i's unaries plus the terms of its
/// edges to nodes that keep their label (in x). So when unary(i) comes, every term of node i has been seen (its
/// pairs with earlier nodes came at their turn). Every pair is checked for submodularity on the way.
template <class M, class Terms>
void visit_move_terms(const M& m, const Labeling& x, const MoveNodes& mn, const char* solver, const char* property,
                      Terms& terms) {
  for (std::size_t i = 0; i < mn.entries.size(); ++i) {
    const NodeId u = mn.entries[i].node;
    const std::array<Label, 2> lu = mn.entries[i].labels;
    double c0 = mn.entries[i].unary[0];
    double c1 = mn.entries[i].unary[1];
    for (const auto& nb : m.graph().neighbours(u)) {
      const NodeId v = nb.node;
      const std::uint32_t j = mn.index[v];
      if (j == UINT32_MAX) {  // v keeps its label whatever the move does: a unary of u
        c0 += static_cast<double>(pairwise_cost_oriented(m, nb.edge, u, v, lu[0], x[v]));
        c1 += static_cast<double>(pairwise_cost_oriented(m, nb.edge, u, v, lu[1], x[v]));
        continue;
      }
      if (v < u) continue;  // each moving pair once, from its smaller end
      const std::array<Label, 2> lv = mn.entries[j].labels;
      const auto A = static_cast<double>(pairwise_cost(m, nb.edge, u, v, lu[0], lv[0]));
      const auto B = static_cast<double>(pairwise_cost(m, nb.edge, u, v, lu[0], lv[1]));
      const auto C = static_cast<double>(pairwise_cost(m, nb.edge, u, v, lu[1], lv[0]));
      const auto D = static_cast<double>(pairwise_cost(m, nb.edge, u, v, lu[1], lv[1]));
      require_submodular(A, B, C, D, solver, property, u, v, lu, lv);
      terms.pair(static_cast<std::uint32_t>(i), j, A, B, C, D);
    }
    terms.unary(static_cast<std::uint32_t>(i), c0, c1);
  }
}

/// One binary move written straight into a BkMaxflow (reset and reused from move to move), with E(no move) summed
/// on the way. A move with a +inf term is written again with +inf as K = 1 + 2 (the terms' largest finite entries
/// summed): the first walk only notes that it saw one, so finite moves never pay for K.
class MoveFlow {
 public:
  /// Builds and solves the move of `mn` (terms from visit_move_terms); returns the gain E(no move) - E(best), exact
  /// up to double rounding of the move's terms, with choice(i) the best labelling.
  template <class Walk>
  double solve(const MoveNodes& mn, Walk&& walk) {
    mn_ = &mn;
    begin(0);
    walk(*this);
    if (infinite_) {
      Spread spread;
      walk(spread);
      const double big = 1 + 2 * spread.sum;
      if (!std::isfinite(big)) throw ModelError("move: the model's finite costs sum to more than a double holds");
      begin(big);
      walk(*this);
    }
    const double best = constant_ + flow_.maxflow();
    return now_ - best;
  }
  /// E(no move) of the last move (+inf as K): the scale of its rounding.
  double energy_without_move() const { return now_; }
  bool choice(std::size_t i) const { return !flow_.in_source_set(static_cast<BkMaxflow<double>::NodeIndex>(i)); }

  void unary(std::uint32_t i, double c0, double c1) {
    if (c0 + c1 == infinity<double>() && !capped(c0, c1)) return;
    constant_ += c0;
    now_ += mn_->entries[i].now ? c1 : c0;
    // Every term of node i has been seen (its pairs with earlier nodes came at their turn): its terminal arc is final.
    add_unary_difference(flow_, i, a_[i] + (c1 - c0), constant_);
  }
  void pair(std::uint32_t i, std::uint32_t j, double A, double B, double C, double D) {
    if (A + B + C + D == infinity<double>() && !capped(A, B, C, D)) return;
    const bool xi = mn_->entries[i].now, xj = mn_->entries[j].now;
    now_ += xi ? (xj ? D : C) : (xj ? B : A);
    add_submodular_pair(flow_, a_, constant_, i, j, A, B, C, D);
  }

 private:
  /// The sum of the largest finite |entry| of every term: the K of a move with infinite terms.
  struct Spread {
    double sum = 0;
    static double finite_abs(double c) { return std::isinf(c) ? 0.0 : std::abs(c); }
    void unary(std::uint32_t, double c0, double c1) { sum += std::max(finite_abs(c0), finite_abs(c1)); }
    void pair(std::uint32_t, std::uint32_t, double A, double B, double C, double D) {
      sum += std::max({finite_abs(A), finite_abs(B), finite_abs(C), finite_abs(D)});
    }
  };

  void begin(double big) {
    const std::size_t k = mn_->entries.size();
    flow_.reset(k);
    a_.assign(k, 0.0);
    constant_ = now_ = 0;
    big_ = big;
    infinite_ = false;
  }
  /// A term with +inf (or a finite sum beyond a double): in the first walk it is only noted (false: skip it), in
  /// the second its +inf entries become K.
  template <class... C>
  bool capped(C&... c) {
    infinite_ = true;
    if (big_ == 0) return false;
    ((c = std::isinf(c) ? big_ : c), ...);
    return true;
  }

  const MoveNodes* mn_ = nullptr;
  BkMaxflow<double> flow_;
  std::vector<double> a_;
  double constant_ = 0, now_ = 0, big_ = 0;
  bool infinite_ = false;
};

/// max - min over a table's entries; +inf when an entry is +inf.
template <class T>
double table_range(const TableView<T>& t) {
  double lo = infinity<double>(), hi = -infinity<double>();
  for (std::size_t i = 0; i < static_cast<std::size_t>(t.rows) * t.cols; ++i) {
    lo = std::min(lo, static_cast<double>(t.data[i]));
    hi = std::max(hi, static_cast<double>(t.data[i]));
  }
  const double r = hi - lo;
  return r >= 0 ? r : infinity<double>();  // NaN (every entry +inf) and an empty table: no bound
}

/// max - min of theta_uv over the labels of an edge whose nodes have lu and lv labels.
template <class F>
double function_range(const F& f, Label lu, Label lv) {
  const auto far = static_cast<double>(std::max(lu, lv) - 1);  // the largest label distance
  if constexpr (F::kind == PairwiseKind::potts) {
    return std::abs(static_cast<double>(f.weight));
  } else if constexpr (F::kind == PairwiseKind::truncated_linear) {
    return std::abs(static_cast<double>(f.weight)) * std::min(far, static_cast<double>(f.truncation));
  } else if constexpr (F::kind == PairwiseKind::truncated_quadratic) {
    return std::abs(static_cast<double>(f.weight)) * std::min(far * far, static_cast<double>(f.truncation));
  } else {
    return table_range(f);
  }
}

/// Per node u, R_u = the sum over its edges of max - min of theta_uv: a node whose unary gains more than R_u by
/// keeping its label keeps it in every optimum of every move (E(take) - E(keep) >= theta_u(take) -
/// theta_u(keep) - R_u > 0 whatever its neighbours choose), so the moves leave it out of the max-flow. Known for
/// the parametric kinds and for tables (each scanned once, while the tables hold at most eight entries per unary
/// entry and edge of the model; per-edge tables up to 8 x 8); for other models the vector is empty and every node
/// moves.
template <class M>
std::vector<double> node_pairwise_ranges(const M& m) {
  std::vector<double> r;
  if constexpr (has_pairwise_function<M>::value) {
    std::vector<double> per_edge(m.num_edges());
    if constexpr (has_table_ids<M>::value) {
      std::size_t entries = 0, budget = m.num_edges();
      for (std::size_t u = 0; u < m.num_nodes(); ++u) budget += m.num_labels(static_cast<NodeId>(u));
      std::vector<double> table(m.num_tables(), -1.0);
      for (std::size_t e = 0; e < m.num_edges(); ++e) {
        double& t = table[m.table_id(static_cast<EdgeId>(e))];
        if (t < 0) {
          const auto view = m.pairwise_function(static_cast<EdgeId>(e));
          entries += static_cast<std::size_t>(view.rows) * view.cols;
          if (entries > 8 * budget) return r;  // tables too large to scan for what a move saves
          t = table_range(view);
        }
        per_edge[e] = t;
      }
    } else {
      for (std::size_t e = 0; e < m.num_edges(); ++e) {
        const auto& ed = m.graph().edge(static_cast<EdgeId>(e));
        const auto f = m.pairwise_function(static_cast<EdgeId>(e));
        if constexpr (pairwise_kind_v<M> == PairwiseKind::table) {
          if (static_cast<std::size_t>(f.rows) * f.cols > 64) return r;  // large per-edge tables: not scanned
        }
        per_edge[e] = function_range(f, m.num_labels(ed.u), m.num_labels(ed.v));
      }
    }
    r.assign(m.num_nodes(), 0.0);
    for (std::size_t e = 0; e < m.num_edges(); ++e) {
      const auto& ed = m.graph().edge(static_cast<EdgeId>(e));
      r[ed.u] += per_edge[e];
      r[ed.v] += per_edge[e];
    }
  }
  return r;
}

template <class M>
Labeling start_labeling(const M& m, const MoveParams& p) {
  if (p.initial.empty()) return Labeling(m.num_nodes(), 0);
  validate_labeling(m, p.initial);
  return p.initial;
}

inline std::vector<Label> label_order(const MoveParams& p, Label labels) {
  std::vector<Label> order = p.label_order;
  if (order.empty())
    for (Label l = 0; l < labels; ++l) order.push_back(l);
  for (Label l : order)
    if (l >= labels) throw ModelError("label_order: label " + std::to_string(l) + " is beyond the model's labels");
  return order;
}

/// Chooses a move's nodes: every node for which choices(u, labels, now) is true chooses between labels[0] and
/// labels[1] (now: its current choice), unless its unaries alone make it keep its choice (`ranges`: see
/// node_pairwise_ranges; empty: none is left out); the others keep their label. Expansion and swap differ only in
/// `choices`.
template <class M, class Choices>
void select_move_nodes(const M& m, Choices&& choices, const std::vector<double>& ranges,
                       const std::vector<double>& current_unary, MoveNodes& mn) {
  const bool bounded = !ranges.empty();
  for (const auto& en : mn.entries) mn.index[en.node] = UINT32_MAX;  // the previous move's
  mn.entries.clear();
  for (std::size_t uu = 0; uu < m.num_nodes(); ++uu) {
    const auto u = static_cast<NodeId>(uu);
    std::array<Label, 2> l{};
    bool now = false;
    if (!choices(u, l, now)) continue;
    // The current label's unary from the cache (read in order), the other one from the model.
    const double c_now = current_unary[u], c_other = static_cast<double>(m.unary(u, l[!now]));
    const double c0 = now ? c_other : c_now, c1 = now ? c_now : c_other;
    if (bounded && (now ? c0 - c1 : c1 - c0) > ranges[u]) continue;
    mn.index[u] = static_cast<std::uint32_t>(mn.entries.size());
    // Filled in place: a record built on the stack and copied in is stored in parts and loaded whole, which stalls
    // store forwarding on every node.
    auto& entry = mn.entries.emplace_back();
    entry.node = u;
    entry.labels = l;
    entry.now = now;
    entry.unary[0] = c0;
    entry.unary[1] = c1;
  }
}

/// End of a cycle (expansion, swap) or round (fusion): records the energy and decides whether to go on.
template <class R, class Progress>
bool next_cycle(R& r, std::size_t cycle, double e, bool better, bool timed_out, const Progress& progress, double t) {
  r.iterations = cycle;
  r.history.push_back({cycle, e, t});
  if (timed_out) return false;  // status time_limit already
  if (!better) {
    r.status = SolverStatus::converged;
    return false;
  }
  if (progress && !progress(MoveProgress{cycle, e, t})) {
    r.status = SolverStatus::stopped_by_callback;
    return false;
  }
  return true;
}

/// The result's last step for every move-making solver: the labelling, its energy, the repair of +inf, the time.
template <class M, class R>
void finish_moves(const M& m, R& r, Labeling x, value_type_t<M> e) {
  r.labeling = std::move(x);
  r.energy = e;
  repair_infinite_result(m, r);
}

/// The state both move solvers keep from move to move: the labelling at the last cycle's end (x, energy e) and the
/// one the current cycle works on (y), the move's buffers and the max-flow graph.
template <class M>
class MoveRunner {
 public:
  using T = value_type_t<M>;
  MoveRunner(const M& m, const MoveParams& p) : m_(m), p_(p), start_(std::chrono::steady_clock::now()) {
    x_ = start_labeling(m, p);
    e_ = energy(m, x_);
    ranges_ = node_pairwise_ranges(m);
    r_.setup_time_s = elapsed();
    r_.history.push_back({0, static_cast<double>(e_), r_.setup_time_s});
    mn_.index.assign(m.num_nodes(), UINT32_MAX);
    failed_at_.assign(memo_size(m), 0);
    r_.status = SolverStatus::iteration_limit;
    y_ = x_;
    note_current_unaries();
  }
  double elapsed() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }
  bool timed_out() const { return elapsed() > p_.time_limit_s; }

  /// One move on y (beta = kInvalidLabel: expansion on alpha; else the swap of alpha and beta); true if it lowered
  /// the energy and was applied.
  bool try_move(Label alpha, Label beta) {
    // A move that failed on this very labelling fails again (the same binary problem): not solved twice. The
    // adaptive schedule's last passes and every full cycle after the last gain consist of such moves.
    const std::size_t key = move_key(alpha, beta);
    if (key < failed_at_.size() && failed_at_[key] == version_) return false;
    if (build_and_apply(alpha, beta)) {
      ++version_;
      return true;
    }
    if (key < failed_at_.size()) failed_at_[key] = version_;
    return false;
  }

  /// Ends a cycle: y becomes x unless rounding made it worse (the energy never rises). Returns whether to go on;
  /// `stop_without_gain`: a cycle that lowered nothing ends the run (converged).
  bool end_cycle(std::size_t cycle, bool timed_out, bool stop_without_gain) {
    const T ey = energy(m_, y_);
    const bool better = ey < e_;
    if (!(ey > e_)) {
      x_ = y_;
      e_ = ey;
      r_.moves += applied_;
    } else {
      y_ = x_;
      note_current_unaries();
      ++version_;
    }
    applied_ = 0;
    return next_cycle(r_, cycle, static_cast<double>(e_), better || !stop_without_gain, timed_out, p_.progress, elapsed());
  }

  void set_status(SolverStatus s) { r_.status = s; }

  MoveResult<T> finish() {
    finish_moves(m_, r_, std::move(x_), e_);
    r_.time_s = elapsed();
    return std::move(r_);
  }

 private:
  /// Expansion moves are keyed by alpha, swaps by the pair (remembered for up to 1024 labels: 8 MB).
  static constexpr std::size_t kMaxSwapMemoLabels = 1024;
  std::size_t move_key(Label alpha, Label beta) const {
    const std::size_t labels = m_.max_labels();
    if (beta == kInvalidLabel) return alpha;
    return labels <= kMaxSwapMemoLabels ? labels + std::size_t{alpha} * labels + beta : SIZE_MAX;
  }
  static std::size_t memo_size(const M& m) {
    const std::size_t labels = m.max_labels();
    return labels + (labels <= kMaxSwapMemoLabels ? labels * labels : 0);
  }

  void note_current_unaries() {
    current_unary_.resize(y_.size());
    for (std::size_t u = 0; u < y_.size(); ++u) current_unary_[u] = static_cast<double>(m_.unary(static_cast<NodeId>(u), y_[u]));
  }

  bool build_and_apply(Label alpha, Label beta) {
    const Labeling& y = y_;
    const M& m = m_;
    const char* solver = "alpha_expansion";
    const char* property = "metric";
    if (beta == kInvalidLabel) {  // expansion: keep the label (0) or take alpha (1)
      select_move_nodes(m, [&](NodeId u, std::array<Label, 2>& l, bool&) {
        l = {y[u], alpha};
        return y[u] != alpha && alpha < m.num_labels(u);
      }, ranges_, current_unary_, mn_);
    } else {  // swap: the nodes labelled alpha or beta choose between them
      solver = "alpha_beta_swap";
      property = "semimetric";
      select_move_nodes(m, [&](NodeId u, std::array<Label, 2>& l, bool& now) {
        l = {alpha, beta};
        now = y[u] == beta;
        return (y[u] == alpha || y[u] == beta) && beta < m.num_labels(u) && alpha < m.num_labels(u);
      }, ranges_, current_unary_, mn_);
    }
    const auto walk = [&](auto& terms) { visit_move_terms(m, y, mn_, solver, property, terms); };
    if (mn_.entries.empty()) return false;
    const double gain = move_.solve(mn_, walk);
    if (!(gain > 1e-12 * std::max(1.0, std::abs(move_.energy_without_move())))) return false;
    for (std::size_t i = 0; i < mn_.entries.size(); ++i) {
      const MoveNodes::Entry& en = mn_.entries[i];
      const bool c = move_.choice(i);
      y_[en.node] = en.labels[c];
      current_unary_[en.node] = en.unary[c];
    }
    ++applied_;
    return true;
  }

  const M& m_;
  const MoveParams& p_;
  std::chrono::steady_clock::time_point start_;
  MoveResult<T> r_;
  Labeling x_, y_;
  T e_{};
  MoveFlow move_;
  MoveNodes mn_;
  std::vector<double> ranges_;         // node_pairwise_ranges
  std::vector<double> current_unary_;  // theta_u(y_u) for every node, as gco keeps it
  std::size_t applied_ = 0;
  std::uint64_t version_ = 1;             // bumped whenever y changes
  std::vector<std::uint64_t> failed_at_;  // per move key: the version it last failed at (0: never)
};

/// Cycles that visit every move of `moves` ((alpha, beta) pairs, beta = kInvalidLabel for expansion), until a
/// cycle lowers nothing.
template <class M>
MoveResult<value_type_t<M>> run_full_cycles(const M& m, const MoveParams& p, const std::vector<std::pair<Label, Label>>& moves) {
  MoveRunner<M> run(m, p);
  for (std::size_t cycle = 1; cycle <= p.max_cycles; ++cycle) {
    bool timed_out = false;
    for (const auto& [alpha, beta] : moves) {
      run.try_move(alpha, beta);
      if ((timed_out = run.timed_out())) {
        run.set_status(SolverStatus::time_limit);
        break;
      }
    }
    if (!run.end_cycle(cycle, timed_out, true)) break;
  }
  return run.finish();
}

/// Expansion with adaptive cycles: after a pass over a set of labels, the labels whose move lowered the energy form
/// the next, smaller set when they are fewer than half of it (the others are set aside), and the pass repeats on it;
/// a pass without a gain goes back to the enclosing set and retries the labels set aside there. The run ends when a
/// pass over the labels set aside at the outermost level gains nothing: then every label's move has been tried on
/// the final labelling without a gain, the same local optimum as full cycles reach, with fewer max-flows where a
/// few labels still move. Each pass counts as a cycle.
template <class M>
MoveResult<value_type_t<M>> run_adaptive_expansion(const M& m, const MoveParams& p, std::vector<Label> labels) {
  MoveRunner<M> run(m, p);
  // labels[0, sizes.back()) is the current set; within a pass, labels that gained stay at the front and the others
  // are swapped behind the set's shrinking end.
  std::vector<std::size_t> sizes{labels.size()};
  std::size_t next = 0;
  for (std::size_t cycle = 1; !sizes.empty(); ++cycle) {
    if (cycle > p.max_cycles) return run.finish();  // status iteration_limit
    std::size_t end = sizes.back();
    const std::size_t first = next;
    bool timed_out = false;
    while (next < end) {
      if (run.try_move(labels[next], kInvalidLabel)) ++next;
      else std::swap(labels[next], labels[--end]);
      if ((timed_out = run.timed_out())) {
        run.set_status(SolverStatus::time_limit);
        break;
      }
    }
    if (!timed_out) {
      if (next == first) {  // nothing gained: back to the enclosing set, whose set-aside labels follow this one's
        next = sizes.back();
        sizes.pop_back();
      } else {
        if (end < sizes.back() / 2) sizes.push_back(end);  // focus on the labels that gained
        next = 0;
      }
    }
    if (!run.end_cycle(cycle, timed_out, false)) return run.finish();
  }
  run.set_status(SolverStatus::converged);
  return run.finish();
}

}  // namespace detail

/// Alpha-expansion; the model's pairwise terms must be metric (checked on every move).
template <class M>
MoveResult<value_type_t<M>> alpha_expansion(const M& m, const MoveParams& params = {}) {
  std::vector<Label> order = detail::label_order(params, m.max_labels());
  if (params.adaptive_cycles) return detail::run_adaptive_expansion(m, params, std::move(order));
  std::vector<std::pair<Label, Label>> moves;
  for (Label a : order) moves.emplace_back(a, kInvalidLabel);
  return detail::run_full_cycles(m, params, moves);
}

/// Alpha-beta swap; the model's pairwise terms must be semimetric (checked on every move).
template <class M>
MoveResult<value_type_t<M>> alpha_beta_swap(const M& m, const MoveParams& params = {}) {
  const std::vector<Label> order = detail::label_order(params, m.max_labels());
  std::vector<std::pair<Label, Label>> moves;
  for (std::size_t i = 0; i < order.size(); ++i)
    for (std::size_t j = i + 1; j < order.size(); ++j) moves.emplace_back(order[i], order[j]);
  return detail::run_full_cycles(m, params, moves);
}

}  // namespace gmopt
