#pragma once
// Fusion moves (V. Lempitsky, C. Rother, S. Roth, A. Blake, "Fusion moves for Markov random field optimization",
// PAMI 2010): any energy of the model concept, metric or not.
//
// A fusion of the current labelling x with a proposal y is the binary problem "node u keeps x_u (0) or takes y_u
// (1)", solved by QPBO (qpbo.hpp; QpboParams chooses QPBO-I or QPBO-P to label what plain QPBO leaves open). The
// labelled nodes take QPBO's label, the others keep x_u; by the autarky of the roof dual the fused labelling is never
// worse than x, and the solver keeps it only if its exact energy is not higher. Proposals, in rounds:
//   - alpha-constant labellings for every label (expansion proposals: on metric energies this is alpha-expansion),
//   - `random_proposals` uniformly random labellings per round,
//   - the labelling of a TRW-S run of `trws_iterations` iterations, once, first (TRW-S's own best),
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
  std::size_t trws_iterations = 0;          ///< > 0: fuse with TRW-S's labelling after this many iterations first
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

/// Fuses x with y in place; returns whether the energy e fell.
template <class M>
bool fuse(const M& m, Labeling& x, value_type_t<M>& e, const Labeling& y, const QpboParams& qp) {
  if (y == x) return false;
  const auto q = qpbo(FusionView<M>(m, x, y), qp);
  Labeling z = x;
  for (std::size_t u = 0; u < z.size(); ++u)
    if (q.labeling[u] == 1) z[u] = y[u];
  const auto ez = energy(m, z);
  if (!(ez < e)) return false;
  x = std::move(z);
  e = ez;
  return true;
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
    const auto t = trws(m, tp);
    r.moves += detail::fuse(m, x, e, t.labeling, p.qpbo);
  }
  std::mt19937 rng(p.seed);
  Labeling y;
  r.status = SolverStatus::iteration_limit;
  for (std::size_t round = 1; round <= p.max_rounds; ++round) {
    bool better = false, timed_out = false;
    auto take = [&](const Labeling& proposal) {
      if (detail::fuse(m, x, e, proposal, p.qpbo)) {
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
        take(y);
      }
    for (std::size_t k = 0; k < p.random_proposals && !timed_out; ++k) {
      y.resize(n);
      for (std::size_t u = 0; u < n; ++u)
        y[u] = std::uniform_int_distribution<Label>(0, m.num_labels(static_cast<NodeId>(u)) - 1)(rng);
      take(y);
    }
    while (p.propose && !timed_out) {
      y = x;
      if (!p.propose(round, x, y)) break;
      validate_labeling(m, y);
      take(y);
    }
    if (!detail::next_cycle(r, round, static_cast<double>(e), better, timed_out, p.progress, elapsed())) break;
  }
  detail::finish_moves(m, r, std::move(x), e);
  r.time_s = elapsed();
  return r;
}

}  // namespace gmopt
