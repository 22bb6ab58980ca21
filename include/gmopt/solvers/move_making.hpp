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
// energy). A move is applied when it lowers the energy; a cycle visits every label (expansion) or label pair (swap)
// in Params::label_order; the solver stops after a cycle without improvement (status converged), after
// max_cycles, at the time limit or when the progress callback returns false.
//
// Guarantees: the energy never rises (each cycle's labelling is kept only if its exact energy is not above the
// previous one's); with a metric, a local optimum of expansion moves is within 2 max(theta_uv(a,b), a != b) /
// min(theta_uv(a,b), a != b) of the optimum (2 for Potts; the tests check it against exhaustive search).
//
// Infinite costs: inside a move +inf is replaced by K = 1 + 2 (sum over the move's terms of their largest finite
// |entry|), so a move never chooses an infinite term when a finite choice exists and no capacity is infinite. A
// labelling still +inf at the end goes through the feasibility repair (feasibility.hpp). No lower bound.
//
// Cost per move: the terms of the moving nodes are evaluated once into buffers kept for the whole run, then one
// BkMaxflow, reset and reused from move to move, is built on the moving nodes and solved.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "gmopt/core/error.hpp"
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
  Labeling initial;                          ///< empty: each node's best unary label
  std::function<bool(const MoveProgress&)> progress;  ///< after every cycle; return false to stop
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

/// One binary move: nodes 0..k-1 with costs e0, e1 and edges with A, B, C, D (rows: the first node's choice).
/// Solves it exactly by max-flow when every edge is submodular and returns the gain E(current) - E(best), with
/// `choice` set to the best labelling; `current` is the binary labelling of "no move".
class BinaryMove {
 public:
  struct Edge {
    std::uint32_t a, b;
    double t[4];  // theta(0,0), theta(0,1), theta(1,0), theta(1,1)
  };
  std::vector<double> e0, e1;
  std::vector<Edge> edges;
  std::vector<char> current, choice;

  void clear() {
    e0.clear();
    e1.clear();
    edges.clear();
    current.clear();
  }
  std::uint32_t add_node(double c0, double c1, bool now) {
    e0.push_back(c0);
    e1.push_back(c1);
    current.push_back(now);
    return static_cast<std::uint32_t>(e0.size() - 1);
  }

  /// The gain (> 0: the move lowers the energy), exact up to double rounding of the move's terms.
  double solve() {
    const std::size_t k = e0.size();
    choice.assign(k, 0);
    if (k == 0) return 0;
    const auto finite_abs = [](double x) { return std::isinf(x) ? 0.0 : std::abs(x); };
    double spread = 0;
    for (std::size_t i = 0; i < k; ++i) spread += std::max(finite_abs(e0[i]), finite_abs(e1[i]));
    for (const Edge& e : edges)
      spread += std::max({finite_abs(e.t[0]), finite_abs(e.t[1]), finite_abs(e.t[2]), finite_abs(e.t[3])});
    const double big = 1 + 2 * spread;
    if (!std::isfinite(big)) throw ModelError("move: the model's finite costs sum to more than a double holds");
    const auto cap = [big](double x) { return std::isinf(x) ? big : x; };
    double now = 0;  // E(current) with +inf as K
    for (std::size_t i = 0; i < k; ++i) now += cap(current[i] ? e1[i] : e0[i]);
    for (const Edge& e : edges) now += cap(e.t[2 * current[e.a] + current[e.b]]);
    std::vector<double>& a = unary_;
    a.assign(k, 0);
    double constant = 0;
    BkMaxflow<double>& flow = flow_;
    flow.reset(k);
    for (std::size_t i = 0; i < k; ++i) {
      constant += cap(e0[i]);
      a[i] = cap(e1[i]) - cap(e0[i]);
    }
    for (const Edge& e : edges)  // submodular: checked by the callers
      add_submodular_pair(flow, a, constant, e.a, e.b, cap(e.t[0]), cap(e.t[1]), cap(e.t[2]), cap(e.t[3]));
    add_unary_differences(flow, a, constant);
    const double best = constant + flow.maxflow();
    for (std::size_t i = 0; i < k; ++i) choice[i] = !flow.in_source_set(static_cast<BkMaxflow<double>::NodeIndex>(i));
    return now - best;
  }

 private:
  std::vector<double> unary_;
  BkMaxflow<double> flow_;  // reused from move to move (reset keeps its memory)
};

/// Throws unless the move term A + D <= B + C (up to rounding). The labels only go into the message.
inline void require_submodular(const BinaryMove::Edge& e, const char* solver, const char* property, NodeId u, NodeId v,
                               const std::array<Label, 2>& lu, const std::array<Label, 2>& lv) {
  const double A = e.t[0], B = e.t[1], C = e.t[2], D = e.t[3];
  if (std::isinf(B) || std::isinf(C)) return;  // B + C = +inf: nothing can exceed it
  const double lhs = A + D, rhs = B + C;
  if (lhs <= rhs + 1e-9 * std::max({1.0, std::abs(lhs), std::abs(rhs)})) return;
  throw ModelError(std::string(solver) + ": the pairwise term of edge (" + std::to_string(u) + ", " + std::to_string(v) +
                   ") is not a " + property + ": the move from labels (" +
                   std::to_string(lu[0]) + ", " + std::to_string(lv[0]) + ") to (" + std::to_string(lu[1]) + ", " +
                   std::to_string(lv[1]) + ") is not submodular; use fusion moves for such energies");
}

template <class M>
Labeling start_labeling(const M& m, const MoveParams& p) {
  if (p.initial.empty()) return unary_argmin_labeling(m);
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

/// The move's nodes and their two labels (choice 0 and 1), with the map back from model nodes.
struct MoveNodes {
  std::vector<NodeId> nodes;
  std::vector<std::array<Label, 2>> labels;
  std::vector<std::uint32_t> index;  ///< model node -> move node, UINT32_MAX for nodes that keep their label
};

/// One move: every node for which choices(u, labels, now) is true chooses between labels[0] and labels[1] (now:
/// its current choice), the others keep their label in x. Expansion and swap differ only in `choices`.
template <class M, class Choices>
void build_move(const M& m, const Labeling& x, Choices&& choices, const char* solver, const char* property,
                BinaryMove& move, MoveNodes& mn) {
  move.clear();
  for (NodeId u : mn.nodes) mn.index[u] = UINT32_MAX;  // the previous move's
  mn.nodes.clear();
  mn.labels.clear();
  const auto cost = [&](EdgeId e, NodeId u, NodeId v, Label lu, Label lv) {
    return static_cast<double>(pairwise_cost_oriented(m, e, u, v, lu, lv));
  };
  for (std::size_t uu = 0; uu < m.num_nodes(); ++uu) {
    const auto u = static_cast<NodeId>(uu);
    std::array<Label, 2> l{};
    bool now = false;
    if (!choices(u, l, now)) continue;
    mn.index[u] = move.add_node(static_cast<double>(m.unary(u, l[0])), static_cast<double>(m.unary(u, l[1])), now);
    mn.nodes.push_back(u);
    mn.labels.push_back(l);
  }
  for (std::size_t i = 0; i < mn.nodes.size(); ++i) {
    const NodeId u = mn.nodes[i];
    const std::array<Label, 2>& lu = mn.labels[i];
    for (const auto& nb : m.graph().neighbours(u)) {
      const NodeId v = nb.node;
      const std::uint32_t j = mn.index[v];
      if (j == UINT32_MAX) {  // v keeps its label whatever the move does: a unary of u
        move.e0[i] += cost(nb.edge, u, v, lu[0], x[v]);
        move.e1[i] += cost(nb.edge, u, v, lu[1], x[v]);
        continue;
      }
      if (v < u) continue;  // each moving pair once
      const std::array<Label, 2>& lv = mn.labels[j];
      BinaryMove::Edge e{static_cast<std::uint32_t>(i), j,
                         {cost(nb.edge, u, v, lu[0], lv[0]), cost(nb.edge, u, v, lu[0], lv[1]),
                          cost(nb.edge, u, v, lu[1], lv[0]), cost(nb.edge, u, v, lu[1], lv[1])}};
      require_submodular(e, solver, property, u, v, lu, lv);
      move.edges.push_back(e);
    }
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

/// The cycle loop shared by expansion and swap. `moves` lists one cycle's moves as (alpha, beta) pairs, beta =
/// kInvalidLabel for expansion.
template <class M>
MoveResult<value_type_t<M>> run_moves(const M& m, const MoveParams& p, const std::vector<std::pair<Label, Label>>& moves) {
  using T = value_type_t<M>;
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  MoveResult<T> r;
  Labeling x = start_labeling(m, p);
  T e = energy(m, x);
  r.setup_time_s = elapsed();
  r.history.push_back({0, static_cast<double>(e), r.setup_time_s});
  BinaryMove move;
  MoveNodes mn;
  mn.index.assign(m.num_nodes(), UINT32_MAX);
  r.status = SolverStatus::iteration_limit;
  for (std::size_t cycle = 1; cycle <= p.max_cycles; ++cycle) {
    Labeling y = x;
    std::size_t applied = 0;
    bool timed_out = false;
    for (const auto& pair : moves) {
      // Named copies, not a structured binding: clang before 16 does not let a lambda capture a binding.
      const Label alpha = pair.first;
      const Label beta = pair.second;
      if (beta == kInvalidLabel) {  // expansion: keep the label (0) or take alpha (1)
        build_move(m, y, [&](NodeId u, std::array<Label, 2>& l, bool&) {
          l = {y[u], alpha};
          return y[u] != alpha && alpha < m.num_labels(u);
        }, "alpha_expansion", "metric", move, mn);
      } else {  // swap: the nodes labelled alpha or beta choose between them
        build_move(m, y, [&](NodeId u, std::array<Label, 2>& l, bool& now) {
          l = {alpha, beta};
          now = y[u] == beta;
          return (y[u] == alpha || y[u] == beta) && beta < m.num_labels(u) && alpha < m.num_labels(u);
        }, "alpha_beta_swap", "semimetric", move, mn);
      }
      if (move.solve() > 1e-12 * std::max(1.0, std::abs(static_cast<double>(e)))) {
        for (std::size_t i = 0; i < mn.nodes.size(); ++i) y[mn.nodes[i]] = mn.labels[i][move.choice[i]];
        ++applied;
      }
      if (elapsed() > p.time_limit_s) {
        r.status = SolverStatus::time_limit;
        timed_out = true;
        break;
      }
    }
    const T ey = energy(m, y);
    const bool better = ey < e;
    if (!(ey > e)) {  // never rises: a cycle that rounding made worse is dropped
      x = std::move(y);
      e = ey;
      r.moves += applied;
    }
    if (!next_cycle(r, cycle, static_cast<double>(e), better, timed_out, p.progress, elapsed())) break;
  }
  finish_moves(m, r, std::move(x), e);
  r.time_s = elapsed();
  return r;
}

}  // namespace detail

/// Alpha-expansion; the model's pairwise terms must be metric (checked on every move).
template <class M>
MoveResult<value_type_t<M>> alpha_expansion(const M& m, const MoveParams& params = {}) {
  std::vector<std::pair<Label, Label>> moves;
  for (Label a : detail::label_order(params, m.max_labels())) moves.emplace_back(a, kInvalidLabel);
  return detail::run_moves(m, params, moves);
}

/// Alpha-beta swap; the model's pairwise terms must be semimetric (checked on every move).
template <class M>
MoveResult<value_type_t<M>> alpha_beta_swap(const M& m, const MoveParams& params = {}) {
  const std::vector<Label> order = detail::label_order(params, m.max_labels());
  std::vector<std::pair<Label, Label>> moves;
  for (std::size_t i = 0; i < order.size(); ++i)
    for (std::size_t j = i + 1; j < order.size(); ++j) moves.emplace_back(order[i], order[j]);
  return detail::run_moves(m, params, moves);
}

}  // namespace gmopt
