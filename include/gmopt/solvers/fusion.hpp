#pragma once
// Fusion moves (V. Lempitsky, C. Rother, S. Roth, A. Blake, "Fusion moves for Markov random field optimization",
// PAMI 2010): any energy of the model concept, metric or not.
//
// A fusion of the current labelling x with a proposal y is the binary problem "node u keeps x_u (0) or takes y_u
// (1)", solved by QPBO (qpbo.hpp; QpboParams chooses QPBO-I or QPBO-P to label what plain QPBO leaves open). When
// fewer than half the nodes differ, only those are variables (ReducedFusion: the others keep x_u, and their terms
// with a variable node fold into its unaries), so a proposal that changes few nodes costs little. The labelled
// nodes take QPBO's label, the others keep x_u, or for TRW-S's and a user's proposals the better one's label (y_u
// when y's energy is lower); by the autarky of the roof dual the fused labelling is never worse than that one, and
// the solver keeps it only if its exact energy is lower. Proposals, in rounds:
//   - alpha-constant labellings for every label (expansion proposals: on metric energies this is alpha-expansion),
//   - `random_proposals` uniformly random labellings per round,
//   - first, once: a TRW-S run of `trws_iterations` iterations, every labelling it extracts (one per iteration)
//     fused in as it comes, then its best; fusing the iterates can end below each of them (without `initial`
//     the first iterate, when better, replaces the unary argmin start instead of being fused with it),
//   - a user's proposals: `propose(round, x, y)` fills y (starting as a copy of x) and returns false when it has
//     no more.
// It stops after a round without improvement (converged), after max_rounds, at the time limit or when the progress
// callback returns false. A labelling that is still +inf goes through the feasibility repair. No lower bound.

#include <chrono>
#include <cmath>
#include <cstddef>
#include <functional>
#include <random>
#include <type_traits>
#include <utility>
#include <vector>

#include "gmopt/core/types.hpp"
#include "gmopt/graph/graph.hpp"
#include "gmopt/model/concept.hpp"
#include "gmopt/model/energy.hpp"
#include "gmopt/model/model_view.hpp"
#include "gmopt/solvers/feasibility.hpp"
#include "gmopt/solvers/move_making.hpp"
#include "gmopt/solvers/qpbo.hpp"
#include "gmopt/solvers/result.hpp"
#include "gmopt/solvers/trws.hpp"

namespace gmopt {

struct FusionParams {
  std::size_t max_rounds = 20;
  double time_limit_s = infinity<double>();  ///< checked after every fusion
  bool alpha_proposals = true;              ///< one alpha-constant proposal per label and round
  std::size_t random_proposals = 0;         ///< random labellings per round
  std::size_t trws_iterations = 0;          ///< > 0: first fuse the labellings of this many TRW-S iterations
  unsigned seed = 1;
  QpboParams qpbo;                          ///< how each fusion is solved
  Labeling initial;                         ///< empty: each node's best unary label
  /// A user's proposals: fill y (a copy of the current labelling on entry) and return true, or return false.
  std::function<bool(std::size_t round, const Labeling& x, Labeling& y)> propose;
  std::function<bool(const MoveProgress&)> progress;  ///< after every round; return false to stop
};

/// The binary fusion problem of x and y as a model: label 0 of node u is x_u, label 1 is y_u. A view, not a copy.
template <class M>
class FusionView : public detail::BinaryModelView<M, FusionView<M>> {
 public:
  using value_type = value_type_t<M>;
  static constexpr PairwiseKind pairwise_kind = PairwiseKind::functor;
  FusionView(const M& m, const Labeling& x, const Labeling& y) : detail::BinaryModelView<M, FusionView<M>>(m), x_(&x), y_(&y) {}
  value_type constant() const { return this->m_->constant(); }
  value_type unary(NodeId u, Label l) const { return this->m_->unary(u, pick(u, l)); }
  value_type pairwise_at(EdgeId e, NodeId u, NodeId v, Label a, Label b) const {
    return pairwise_cost(*this->m_, e, u, v, pick(u, a), pick(v, b));
  }

 private:
  Label pick(NodeId u, Label l) const { return l ? (*y_)[u] : (*x_)[u]; }
  const Labeling* x_;
  const Labeling* y_;
};

namespace detail {

/// The fusion problem of x and y on the nodes where they differ: variable i is node nodes()[i] (ascending, so an
/// edge keeps u < v), label 0 its x, label 1 its y; the other nodes stay at x and their terms with a variable node
/// are folded into its unaries. Same minimisers as FusionView restricted to the variables, and the same energies up
/// to a constant.
template <class M>
class ReducedFusion {
 public:
  using value_type = value_type_t<M>;
  using graph_type = Graph;
  static constexpr PairwiseKind pairwise_kind = PairwiseKind::functor;

  ReducedFusion(const M& m, const Labeling& x, const Labeling& y) : m_(&m), x_(&x), y_(&y) {
    const std::size_t n = m.num_nodes();
    std::vector<NodeId> index(n, kInvalidNode);
    for (std::size_t u = 0; u < n; ++u)
      if (x[u] != y[u]) {
        index[u] = static_cast<NodeId>(nodes_.size());
        nodes_.push_back(static_cast<NodeId>(u));
      }
    unary_.resize(2 * nodes_.size());
    std::vector<Edge> edges;
    for (std::size_t i = 0; i < nodes_.size(); ++i) {
      const NodeId u = nodes_[i];
      double c0 = static_cast<double>(m.unary(u, x[u])), c1 = static_cast<double>(m.unary(u, y[u]));
      for (const auto& nb : m.graph().neighbours(u)) {
        const NodeId w = nb.node;
        if (index[w] == kInvalidNode) {
          c0 += static_cast<double>(pairwise_cost_oriented(m, nb.edge, u, w, x[u], x[w]));
          c1 += static_cast<double>(pairwise_cost_oriented(m, nb.edge, u, w, y[u], x[w]));
        } else if (w > u) {
          edges.push_back(Edge{static_cast<NodeId>(i), index[w]});
          parent_edge_.push_back(nb.edge);
        }
      }
      unary_[2 * i] = static_cast<value_type>(c0);
      unary_[2 * i + 1] = static_cast<value_type>(c1);
    }
    graph_ = Graph(nodes_.size(), std::move(edges));
  }

  std::size_t num_nodes() const noexcept { return nodes_.size(); }
  std::size_t num_edges() const noexcept { return graph_.num_edges(); }
  Label num_labels(NodeId) const noexcept { return 2; }
  Label max_labels() const noexcept { return 2; }
  const Graph& graph() const noexcept { return graph_; }
  value_type constant() const noexcept { return 0; }
  value_type unary(NodeId i, Label l) const { return unary_[2 * static_cast<std::size_t>(i) + l]; }
  value_type pairwise_at(EdgeId e, NodeId i, NodeId j, Label a, Label b) const {
    const NodeId u = nodes_[i], v = nodes_[j];
    return pairwise_cost(*m_, parent_edge_[e], u, v, a ? (*y_)[u] : (*x_)[u], b ? (*y_)[v] : (*x_)[v]);
  }
  value_type pairwise(EdgeId e, Label a, Label b) const {
    const Edge& ed = graph_.edge(e);
    return pairwise_at(e, ed.u, ed.v, a, b);
  }
  const std::vector<NodeId>& nodes() const noexcept { return nodes_; }

 private:
  const M* m_;
  const Labeling* x_;
  const Labeling* y_;
  std::vector<NodeId> nodes_;
  std::vector<EdgeId> parent_edge_;
  std::vector<value_type> unary_;
  Graph graph_;
};

/// Fuses x with y in place; returns whether the energy e fell. With `compare`, the better of the two is the base
/// whose labels the nodes QPBO leaves open keep, so the result is never worse than either (autarky of the roof
/// dual); without, x is (an alpha or random proposal seldom beats the current labelling, and its exact energy
/// would cost as much as a small fusion).
template <class M>
bool fuse(const M& m, Labeling& x, value_type_t<M>& e, const Labeling& y, const QpboParams& qp, bool compare) {
  std::size_t differ = 0;
  for (std::size_t u = 0; u < x.size(); ++u) differ += x[u] != y[u];
  if (differ == 0) return false;
  const auto ey = compare ? energy(m, y) : infinity<value_type_t<M>>();
  const bool y_better = ey < e;
  const Labeling& base = y_better ? y : x;
  const Labeling& other = y_better ? x : y;
  Labeling z = base;
  if (2 * differ < x.size()) {  // few variables: the reduced problem
    const ReducedFusion<M> f(m, base, other);
    const auto q = qpbo(f, qp);
    for (std::size_t i = 0; i < f.num_nodes(); ++i)
      if (q.labeling[i] == 1) z[f.nodes()[i]] = other[f.nodes()[i]];
  } else {  // most nodes differ (an alpha proposal): building a graph of them would cost more than it saves
    const auto q = qpbo(FusionView<M>(m, base, other), qp);
    for (std::size_t u = 0; u < z.size(); ++u)
      if (q.labeling[u] == 1) z[u] = other[u];
  }
  const auto ez = energy(m, z);
  const auto best = y_better ? ey : e;
  if (ez < best) {
    x = std::move(z);
    e = ez;
  } else if (y_better) {
    x = y;
    e = ey;
  }
  return y_better || ez < best;
}

}  // namespace detail

template <class M>
MoveResult<value_type_t<M>> fusion_moves(const M& m, const FusionParams& p = {}) {
  using T = value_type_t<M>;
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  MoveResult<T> r;
  Labeling x = p.initial.empty() ? unary_argmin_labeling(m) : p.initial;
  validate_labeling(m, x);
  T e = energy(m, x);
  r.setup_time_s = elapsed();
  r.history.push_back({0, static_cast<double>(e), r.setup_time_s});
  const std::size_t n = m.num_nodes();
  if (p.trws_iterations > 0) {
    TrwsParams tp;
    tp.max_iterations = p.trws_iterations;
    tp.keep_history = false;
    tp.extract_every = 1;
    tp.time_limit_s = p.time_limit_s;
    // Without `initial`, TRW-S's first labelling replaces the unary argmin when it is better: the two differ on
    // most nodes, so fusing them would cost a fusion of the whole model for little; later iterates differ from
    // the current labelling on few nodes and are fused.
    bool seeded = !p.initial.empty();
    auto take_iterate = [&](const Labeling& y) {
      if (seeded) {
        r.moves += detail::fuse(m, x, e, y, p.qpbo, true);
        return;
      }
      seeded = true;
      const T ey = energy(m, y);
      if (ey < e) {
        x = y;
        e = ey;
        ++r.moves;
      }
    };
    tp.progress = [&](const TrwsProgress& s) {
      if (s.labeling) take_iterate(*s.labeling);
      return elapsed() <= p.time_limit_s;
    };
    // Messages of the model's own value type: a functor model's fused message kernel (min_convolve) is used only
    // then (the pose-like model's costs are float, and double messages there ran five times slower).
    const auto t = trws<T>(m, tp);
    take_iterate(t.labeling);
  }
  std::mt19937 rng(p.seed);
  Labeling y;
  r.status = SolverStatus::iteration_limit;
  for (std::size_t round = 1; round <= p.max_rounds; ++round) {
    bool better = false, timed_out = false;
    auto take = [&](const Labeling& proposal, bool compare) {
      if (detail::fuse(m, x, e, proposal, p.qpbo, compare)) {
        better = true;
        ++r.moves;
      }
      if (elapsed() > p.time_limit_s) {
        r.status = SolverStatus::time_limit;
        timed_out = true;
      }
    };
    if (p.alpha_proposals)
      for (Label alpha = 0; alpha < m.max_labels() && !timed_out; ++alpha) {
        y = x;
        for (std::size_t u = 0; u < n; ++u)
          if (alpha < m.num_labels(static_cast<NodeId>(u))) y[u] = alpha;
        take(y, false);
      }
    for (std::size_t k = 0; k < p.random_proposals && !timed_out; ++k) {
      y.resize(n);
      for (std::size_t u = 0; u < n; ++u)
        y[u] = std::uniform_int_distribution<Label>(0, m.num_labels(static_cast<NodeId>(u)) - 1)(rng);
      take(y, false);
    }
    while (p.propose && !timed_out) {
      y = x;
      if (!p.propose(round, x, y)) break;
      validate_labeling(m, y);
      take(y, true);
    }
    if (!detail::next_cycle(r, round, static_cast<double>(e), better, timed_out, p.progress, elapsed())) break;
  }
  detail::finish_moves(m, r, std::move(x), e);
  r.time_s = elapsed();
  return r;
}

}  // namespace gmopt
