#pragma once
// QPBO: the roof dual of a binary pairwise energy by max-flow (P. L. Hammer, P. Hansen, B. Simeone 1984; E. Boros and
// P. L. Hammer 2002; V. Kolmogorov and C. Rother, "Minimizing non-submodular functions with graph cuts - a review",
// PAMI 2007).
//
// Minimises E(x) = const + sum_u theta_u(x_u) + sum_uv theta_uv(x_u, x_v), x_u in {0, 1}, for any model of the model
// concept whose nodes all have two labels. With A = theta(0,0), B = theta(0,1), C = theta(1,0), D = theta(1,1) and
// lambda = B + C - A - D, a submodular term (lambda >= 0) is written as
//   theta_uv(x_u, x_v) = A + (C - A) x_u + (D - C) x_v + lambda (1 - x_u) x_v,
// a non-submodular one as
//   theta_uv(x_u, x_v) = B + (C - B) x_u + p (1 - x_u)(1 - x_v) + q x_u x_v,   p = A - B, q = D - C
// (when p or q is negative, that part moves into the unaries so both are >= 0). The graph has a node for x_u and one
// for its complement; every term is put in both copies with its full weight, submodular terms between x_u and x_v,
// the others between x_u and the complement of x_v. Half the minimum cut of that graph plus the constant is the
// roof dual, a lower bound on min E (result.lower_bound). (The second form keeps a symmetric coupling, A = D and
// B = C, out of the unaries; putting it all into q x_u x_v instead made the frustrated grids 1.5 times slower.)
//
// The partial labelling (result.partial): u is labelled 0 when x_u is on the source side and its complement on the
// sink side of a minimum cut, 1 in the mirrored case, unlabelled otherwise. With Persistency::strong the cut is the
// one every minimum cut agrees with and every optimal labelling agrees with the labels; with Persistency::weak (the
// default) the cut is the one that labels the most nodes, and some optimal labelling agrees with every labelled node
// at once (the tests check both against exhaustive search). Submodular models come out fully labelled and optimal
// (with Persistency::strong, up to the nodes whose label is a tie).
// result.labeling is the partial labelling with unlabelled nodes set to 0, and result.energy its energy.
//
// Infinity: +inf entries are replaced by K = 1 + 2 * (sum over all terms of their largest finite |entry|) before
// the graph is built. Any labelling that uses a replaced entry then costs more than every finite labelling, so the
// replaced model has the same optima whenever a finite labelling exists and persistency carries over; no capacity
// is infinite and nothing overflows a double. (With no finite labelling at all, every labelling is optimal.)
// A labelling that is still +inf (unlabelled nodes set to 0) goes through the feasibility repair with the labelled
// nodes kept (feasibility.hpp): some optimum agrees with them, so a finite one is found whenever one exists.
//
// Rounding. Capacities, flows and the cut are doubles. Their rounding is of the order of epsilon times the spread S
// (above) plus K where +inf entries were replaced, so the result's bound is the computed one minus bound_margin =
// 16 epsilon (S + K), and precision_limited is set as result.hpp says. With huge finite costs (a hard constraint
// written as 1e20) a cut can then pick the wrong side of a small term: the persistencies are not guaranteed, and the
// status is optimal only where the exact energy meets the bound.
// Rounding never makes a capacity negative (those are clamped at 0); finite costs whose sums overflow a double are
// a ModelError that says so.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "gmopt/core/error.hpp"
#include "gmopt/core/types.hpp"
#include "gmopt/maxflow/binary_terms.hpp"
#include "gmopt/maxflow/bk_maxflow.hpp"
#include "gmopt/model/concept.hpp"
#include "gmopt/model/cost_scale.hpp"
#include "gmopt/model/energy.hpp"
#include "gmopt/model/model_view.hpp"
#include "gmopt/solvers/feasibility.hpp"
#include "gmopt/solvers/result.hpp"

namespace gmopt {

/// Which nodes the roof dual labels. Both come from the same max-flow of the doubled network.
///   strong: the nodes that every minimum cut separates from their complement, the same way (x_u reachable from the
///           source, or reaching the sink, in the residual graph). Every optimal labelling agrees with them.
///   weak:   those, plus the most the residual graph's strongly connected components allow (Kolmogorov's
///           ComputeWeakPersistencies): some optimal labelling agrees with all of them at once. The default.
enum class Persistency { strong, weak };

/// QPBO-I (Rother, Kolmogorov, Lempitsky, Szummer, "Optimizing binary MRFs via extended roof duality", CVPR 2007):
/// after the roof dual, improve the labelling in rounds. Each round clamps a random half of the nodes QPBO left
/// unlabelled to their current labels, solves QPBO on the clamped model and overwrites the current labelling with
/// the nodes it labels. By the autarky property of the roof dual (E(y with the QPBO labels) <= E(y) for any y that
/// obeys the clamps) the energy never increases; the partial labelling of the first solve is kept as the result's
/// persistent part.
///
/// QPBO-P (probing; Boros, Hammer and Tavares 2006, as in Rother et al. 2007): for each node u still unlabelled, solve
/// the roof dual with u clamped to 0 and to 1. A node labelled alike in both runs takes that label in some optimum
/// (whichever value u has there, the run with that value is persistent for it); if the bound with u = a exceeds the
/// energy of a labelling already known, no optimum has u = a. Each such conclusion is fixed as a clamp, which keeps
/// at least one optimum, and the sweeps repeat while they find something, within probe_time_limit_s. Two QPBO solves
/// per node and sweep: on large frustrated models the time limit is what ends it.
struct QpboParams {
  Persistency persistency = Persistency::weak;  ///< which labels the roof dual gives (see Persistency)
  bool probe = false;                ///< QPBO-P
  double probe_time_limit_s = 10.0;  ///< wall time for all probing sweeps
  std::size_t improve_rounds = 0;  ///< QPBO-I rounds; 0: plain QPBO
  unsigned seed = 1;               ///< for the random clamps
  double time_limit_s = infinity<double>();  ///< checked between improve rounds
};

template <class T = Energy>
struct QpboResult : SolverResult<T> {
  PartialLabeling partial;  ///< {zero, one, unlabeled} per node
  std::size_t labeled = 0;  ///< nodes with a label
  /// Of time_s, the max-flows and the labels from the cut, without building the graph from the model (the part
  /// Kolmogorov's Solve() + ComputeWeakPersistencies() covers).
  double solve_time_s = 0;
};

/// The model with some nodes clamped to a label (the other label costs +inf). Not copied: a view.
template <class M>
class ClampedView : public detail::ModelView<M, ClampedView<M>> {
 public:
  using value_type = value_type_t<M>;
  static constexpr PairwiseKind pairwise_kind = pairwise_kind_v<M>;
  /// clamp[u] is the label node u is clamped to, or kInvalidLabel for a free node.
  ClampedView(const M& m, const std::vector<Label>& clamp) : detail::ModelView<M, ClampedView<M>>(m), clamp_(&clamp) {}
  Label num_labels(NodeId u) const { return this->m_->num_labels(u); }
  Label max_labels() const { return this->m_->max_labels(); }
  value_type constant() const { return this->m_->constant(); }
  value_type unary(NodeId u, Label l) const {
    const Label c = (*clamp_)[u];
    return c != kInvalidLabel && c != l ? infinity<value_type>() : this->m_->unary(u, l);
  }
  /// The model's own pairwise costs, unchanged (hides ModelView's: no edge lookup needed).
  value_type pairwise(EdgeId e, Label a, Label b) const { return this->m_->pairwise(e, a, b); }
  value_type pairwise_at(EdgeId e, NodeId u, NodeId v, Label a, Label b) const {
    return pairwise_cost(*this->m_, e, u, v, a, b);
  }

 private:
  const std::vector<Label>* clamp_;
};

template <class M>
QpboResult<value_type_t<M>> qpbo_roof_dual(const M& m, Persistency persistency = Persistency::weak);

/// Status from the labels, the exact energy, the bound with its margin and precision_limited (set by each roof dual
/// from the terms it evaluated).
template <class M, class T>
void finish_qpbo_status(const M& m, QpboResult<T>& r) {
  const double e = static_cast<double>(r.energy);
  const double tol = 1e-9 * std::max(1.0, std::isfinite(e) ? std::abs(e) : 0.0);
  const bool meets = std::isfinite(e) && e - static_cast<double>(r.lower_bound) <= tol;
  const bool all_labeled = r.labeled == m.num_nodes();
  r.status = meets || (all_labeled && !r.precision_limited && std::isfinite(e)) ? SolverStatus::optimal
                                                                                 : SolverStatus::converged;
  if (!std::isfinite(e) && all_labeled && !r.precision_limited) {
    r.status = SolverStatus::infeasible;  // the K-replaced model's optimum is +inf
    r.lower_bound = infinity<T>();
  }
}

/// The repair of a +inf labelling, keeping the persistent nodes unless rounding makes them unsure.
template <class M, class T>
void repair_qpbo_labeling(const M& m, QpboResult<T>& r) {
  std::vector<char> fixed(m.num_nodes(), 0);
  for (std::size_t u = 0; u < fixed.size(); ++u) fixed[u] = r.partial[u] != PartialLabel::unlabeled;
  repair_infinite_result(m, r, r.precision_limited ? std::vector<char>{} : fixed);
}

template <class M>
QpboResult<value_type_t<M>> qpbo(const M& m, const QpboParams& params = {}) {
  const auto start = std::chrono::steady_clock::now();
  QpboResult<value_type_t<M>> r = qpbo_roof_dual(m, params.persistency);
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  std::vector<Label> clamp(m.num_nodes(), kInvalidLabel);
  if (params.probe && r.labeled < m.num_nodes()) {
    for (std::size_t u = 0; u < clamp.size(); ++u)
      if (r.partial[u] != PartialLabel::unlabeled) clamp[u] = static_cast<Label>(r.partial[u]);
    double upper = static_cast<double>(r.energy);
    const auto tol = [](double x) { return 1e-9 * std::max(1.0, std::abs(x)); };
    bool changed = true;
    while (changed && elapsed() < params.probe_time_limit_s) {
      changed = false;
      for (std::size_t u = 0; u < clamp.size() && elapsed() < params.probe_time_limit_s; ++u) {
        if (clamp[u] != kInvalidLabel) continue;
        clamp[u] = 0;
        const auto q0 = qpbo_roof_dual(ClampedView<M>(m, clamp), params.persistency);
        clamp[u] = 1;
        const auto q1 = qpbo_roof_dual(ClampedView<M>(m, clamp), params.persistency);
        clamp[u] = kInvalidLabel;
        upper = std::min({upper, static_cast<double>(q0.energy), static_cast<double>(q1.energy)});
        r.precision_limited = r.precision_limited || q0.precision_limited || q1.precision_limited;
        const double lb0 = static_cast<double>(q0.lower_bound), lb1 = static_cast<double>(q1.lower_bound);
        if (lb0 > upper + tol(upper)) {
          clamp[u] = 1;
          changed = true;
        } else if (lb1 > upper + tol(upper)) {
          clamp[u] = 0;
          changed = true;
        }
        if (clamp[u] != kInvalidLabel) continue;
        for (std::size_t v = 0; v < clamp.size(); ++v) {
          if (clamp[v] != kInvalidLabel || v == u) continue;
          if (q0.partial[v] != PartialLabel::unlabeled && q0.partial[v] == q1.partial[v]) {
            clamp[v] = static_cast<Label>(q0.partial[v]);
            changed = true;
          }
        }
      }
      // The roof dual of the model with everything fixed so far may label more.
      const auto q = qpbo_roof_dual(ClampedView<M>(m, clamp), params.persistency);
      for (std::size_t v = 0; v < clamp.size(); ++v)
        if (clamp[v] == kInvalidLabel && q.partial[v] != PartialLabel::unlabeled) {
          clamp[v] = static_cast<Label>(q.partial[v]);
          changed = true;
        }
    }
    r.labeled = 0;
    for (std::size_t u = 0; u < clamp.size(); ++u) {
      r.partial[u] = clamp[u] == kInvalidLabel ? PartialLabel::unlabeled : static_cast<PartialLabel>(clamp[u]);
      r.labeling[u] = clamp[u] == kInvalidLabel ? 0 : clamp[u];
      r.labeled += clamp[u] != kInvalidLabel;
    }
    r.energy = energy(m, r.labeling);
    finish_qpbo_status(m, r);
    r.time_s = elapsed();
    std::fill(clamp.begin(), clamp.end(), kInvalidLabel);
  }
  if (params.improve_rounds == 0 || r.labeled == m.num_nodes()) {
    repair_qpbo_labeling(m, r);
    r.time_s = elapsed();
    return r;
  }
  std::mt19937 rng(params.seed);
  Labeling y = r.labeling;
  auto e = energy(m, y);
  for (std::size_t round = 0; round < params.improve_rounds; ++round) {
    if (elapsed() > params.time_limit_s) break;
    for (std::size_t u = 0; u < clamp.size(); ++u)
      clamp[u] = r.partial[u] == PartialLabel::unlabeled && std::bernoulli_distribution(0.5)(rng) ? y[u] : kInvalidLabel;
    const auto q = qpbo_roof_dual(ClampedView<M>(m, clamp), params.persistency);
    r.precision_limited = r.precision_limited || q.precision_limited;
    Labeling z = y;
    for (std::size_t u = 0; u < z.size(); ++u)
      if (q.partial[u] != PartialLabel::unlabeled) z[u] = static_cast<Label>(q.partial[u]);
    const auto ez = energy(m, z);
    if (ez <= e) {  // autarky: always true up to rounding
      y = std::move(z);
      e = ez;
    }
    r.iterations = round + 2;
  }
  r.labeling = std::move(y);
  r.energy = e;
  finish_qpbo_status(m, r);
  repair_qpbo_labeling(m, r);
  r.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

namespace detail {

/// Weak persistencies: labels for the nodes whose two copies x_u and its complement are both free (neither reachable
/// from the source nor reaching the sink) in the residual graph of the doubled network, n primary nodes followed by
/// their n complements. Every closed set of the residual graph that contains the source side and not the sink side is
/// a minimum cut, and the labelling of any minimum cut is weakly persistent (it is a half-integral optimum of the
/// roof-dual LP; Hammer, Hansen and Simeone 1984). The strongly connected components of the free part, taken in
/// Tarjan's order (a component after every component it reaches), give the cut that separates the most pairs: x_u
/// goes to the source side when its component comes before its complement's. That set is closed: if x_u reaches y,
/// then comp(y) <= comp(x_u) < comp(complement of x_u) <= comp(complement of y), because reachability in the
/// residual graph is mirror-symmetric (it is determined by the family of minimum cuts, which is). Nodes in the same
/// component as their complement stay unlabelled.
template <class Flow>
void label_weak_persistencies(const Flow& flow, std::size_t n, PartialLabeling& partial) {
  using Index = std::uint32_t;
  constexpr Index kUnseen = std::numeric_limits<Index>::max();
  const std::size_t total = 2 * n;
  std::vector<char> free(total);
  for (Index x = 0; x < total; ++x) free[x] = !flow.in_source_set(x) && !flow.in_sink_set(x);
  const auto is_free = [&](Index x) { return free[x] != 0; };
  std::vector<Index> order(total, kUnseen), low(total, 0), component(total, kUnseen);
  std::vector<Index> stack;
  std::vector<std::pair<Index, typename Flow::ArcIndex>> calls;  // the DFS path: node, next arc to look at
  Index counter = 0, components = 0;
  const auto visit = [&](Index x) {
    order[x] = low[x] = counter++;
    stack.push_back(x);
    calls.emplace_back(x, flow.first_arc(x));
  };
  for (Index root = 0; root < total; ++root) {
    if (order[root] != kUnseen || !is_free(root)) continue;
    visit(root);
    while (!calls.empty()) {
      const Index x = calls.back().first;
      const auto a = calls.back().second;
      if (a != Flow::kNone) {
        calls.back().second = flow.next_arc(a);
        if (!(flow.residual(a) > 0)) continue;
        const Index y = flow.head(a);
        if (!is_free(y)) continue;
        if (order[y] == kUnseen) {
          visit(y);
        } else if (component[y] == kUnseen) {  // on the stack
          low[x] = std::min(low[x], order[y]);
        }
        continue;
      }
      calls.pop_back();
      if (!calls.empty()) low[calls.back().first] = std::min(low[calls.back().first], low[x]);
      if (low[x] != order[x]) continue;
      Index y;
      do {
        y = stack.back();
        stack.pop_back();
        component[y] = components;
      } while (y != x);
      ++components;
    }
  }
  for (std::size_t u = 0; u < n; ++u) {
    if (partial[u] != PartialLabel::unlabeled || component[u] == kUnseen) continue;
    const Index mine = component[u], mate = component[u + n];
    if (mine < mate) partial[u] = PartialLabel::zero;
    if (mine > mate) partial[u] = PartialLabel::one;
  }
}

}  // namespace detail

/// The roof dual alone (plain QPBO). Two max-flows, as in Kolmogorov's QPBO code: the model's submodular part alone
/// first (one node per variable), then its mirror is appended, the non-submodular terms join as arcs between the
/// copies and the flow continues from the first one's flow and trees. Submodular models never reach the second step.
/// Capacities are the terms' full weights in both copies, so the doubled network's cut is twice the roof dual.
template <class M>
QpboResult<value_type_t<M>> qpbo_roof_dual(const M& m, Persistency persistency) {
  using T = value_type_t<M>;
  const auto start = std::chrono::steady_clock::now();
  const std::size_t n = m.num_nodes();
  for (std::size_t u = 0; u < n; ++u)
    if (m.num_labels(static_cast<NodeId>(u)) != 2)
      throw ModelError("qpbo: node " + std::to_string(u) + " has " + std::to_string(m.num_labels(static_cast<NodeId>(u))) +
                       " labels; QPBO needs binary models");
  const auto& g = m.graph();

  // The pairwise terms, evaluated once (functor models compute them), and K: larger than the spread of any finite
  // labelling's energy.
  struct Term {
    NodeId u, v;
    double t[4];  // theta(0,0), theta(0,1), theta(1,0), theta(1,1)
  };
  std::vector<Term> terms;
  terms.reserve(g.num_edges());
  std::vector<std::array<double, 2>> unaries(n);  // read once: functor models compute them too
  double spread = std::abs(static_cast<double>(m.constant()));
  auto finite_abs = [](double x) { return std::isinf(x) ? 0.0 : std::abs(x); };
  for (std::size_t u = 0; u < n; ++u) {
    unaries[u] = {static_cast<double>(m.unary(static_cast<NodeId>(u), 0)),
                  static_cast<double>(m.unary(static_cast<NodeId>(u), 1))};
    spread += std::max(finite_abs(unaries[u][0]), finite_abs(unaries[u][1]));
  }
  for (std::size_t uu = 0; uu < n; ++uu) {
    const auto u = static_cast<NodeId>(uu);
    for (const auto& nb : g.neighbours(u)) {
      if (nb.node < u) continue;
      Term x{u, nb.node, {}};
      double mx = 0;
      for (Label a = 0; a < 2; ++a)
        for (Label b = 0; b < 2; ++b) {
          x.t[2 * a + b] = static_cast<double>(pairwise_cost(m, nb.edge, u, nb.node, a, b));
          mx = std::max(mx, finite_abs(x.t[2 * a + b]));
        }
      spread += mx;
      terms.push_back(x);
    }
  }
  const double k = 1 + 2 * spread;
  if (!std::isfinite(k))
    throw ModelError("qpbo: the model's finite costs sum to more than a double holds (" + std::to_string(spread) + ")");
  bool replaced = false;  // an entry was +inf: K enters the network

  // Unary differences a_u = theta_u(1) - theta_u(0) after moving the pairwise terms' unary parts in.
  std::vector<double> a(n, 0);
  double constant = static_cast<double>(m.constant());
  for (std::size_t u = 0; u < n; ++u) {
    double t0 = unaries[u][0], t1 = unaries[u][1];
    if (std::isinf(t0) || std::isinf(t1)) replaced = true;
    if (std::isinf(t0)) t0 = k;
    if (std::isinf(t1)) t1 = k;
    constant += t0;
    a[u] = t1 - t0;
  }
  using Flow = BkMaxflow<double>;
  struct Supermodular {  // p [x_u = 0, x_v = 0] + q [x_u = 1, x_v = 1], p, q >= 0
    NodeId u, v;
    double p, q;
  };
  std::vector<Supermodular> supermodular;
  Flow flow(n, 2 * g.num_edges());
  for (const Term& x : terms) {
    const NodeId u = x.u, v = x.v;
    const auto entry = [&](int i) {
      if (!std::isinf(x.t[i])) return x.t[i];
      replaced = true;
      return k;
    };
    const double A = entry(0), B = entry(1), C = entry(2), D = entry(3);
    if (B + C - A - D >= 0) {  // A + (C - A) x_u + (D - C) x_v + lambda [x_u = 0, x_v = 1]
      detail::add_submodular_pair(flow, a, constant, u, v, A, B, C, D);
      continue;
    }
    // Not submodular: B + (C - B) x_u + p [x_u = 0, x_v = 0] + q [x_u = 1, x_v = 1] with p = A - B, q = D - C, which
    // keeps a symmetric coupling (A = D, B = C) out of the unaries. p + q = -lambda > 0, so at most one is negative;
    // shifting t from [00] to [11] uses t ([00] - [11]) = t (1 - x_u - x_v) and makes both >= 0.
    const double p = A - B, q = D - C;
    const double t = p < 0 ? p : (q < 0 ? -q : 0.0);
    constant += B + t;
    a[u] += C - B - t;
    a[v] -= t;
    supermodular.push_back({u, v, std::max(0.0, p - t), std::max(0.0, q + t)});  // >= 0 up to rounding
  }
  detail::add_unary_differences(flow, a, constant);
  const auto solve_start = std::chrono::steady_clock::now();
  double cut = flow.maxflow();

  QpboResult<T> r;
  r.partial.assign(n, PartialLabel::unlabeled);
  r.labeling.assign(n, 0);
  if (supermodular.empty()) {
    // A minimum cut of a submodular model is an optimal labelling; the free nodes (ties) go with the sink, unless
    // only strong persistencies are asked for.
    for (std::size_t uu = 0; uu < n; ++uu) {
      const auto u = static_cast<Flow::NodeIndex>(uu);
      if (flow.in_source_set(u)) r.partial[u] = PartialLabel::zero;
      else if (flow.in_sink_set(u) || persistency == Persistency::weak) r.partial[u] = PartialLabel::one;
    }
  } else {
    // The complement of x_u is node n + u, on the source side when x_u = 1. p [x_u = 0, x_v = 0] is cut by
    // u -> complement(v) (u on the source side, complement(v) on the sink side), q [x_u = 1, x_v = 1] by the reverse
    // arc; the mirrored copy holds the same term as v -> complement(u).
    flow.append_mirror();
    const auto comp = [n](NodeId u) { return static_cast<Flow::NodeIndex>(n + u); };
    for (const Supermodular& s : supermodular) {
      flow.add_edge(s.u, comp(s.v), s.p, s.q);
      flow.add_edge(s.v, comp(s.u), s.p, s.q);
    }
    cut = flow.maxflow() / 2;
    for (std::size_t uu = 0; uu < n; ++uu) {
      const auto u = static_cast<NodeId>(uu);
      if (flow.in_source_set(u)) r.partial[u] = PartialLabel::zero;  // and its complement reaches the sink
      else if (flow.in_source_set(comp(u))) r.partial[u] = PartialLabel::one;
    }
    if (persistency == Persistency::weak) detail::label_weak_persistencies(flow, n, r.partial);
  }
  for (std::size_t u = 0; u < n; ++u) {
    if (r.partial[u] == PartialLabel::unlabeled) continue;
    r.labeling[u] = static_cast<Label>(r.partial[u]);
    ++r.labeled;
  }
  r.solve_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - solve_start).count();
  r.energy = energy(m, r.labeling);
  // Equation: certified bound = computed bound - 16 eps (S + K) (see the header).
  r.bound_margin = rounding_margin(spread + (replaced ? k : 0.0), std::numeric_limits<double>::epsilon());
  std::vector<double> entries;  // the yardstick of precision_limited, from the terms already evaluated
  entries.reserve(2 * n + 4 * terms.size());
  for (const auto& t : unaries) entries.insert(entries.end(), t.begin(), t.end());
  for (const Term& x : terms) entries.insert(entries.end(), x.t, x.t + 4);
  r.precision_limited = r.bound_margin > kPrecisionLimit * detail::small_cost_of(entries);
  r.lower_bound = static_cast<T>(constant + cut - r.bound_margin);
  r.has_lower_bound = true;
  r.iterations = 1;
  finish_qpbo_status(m, r);
  r.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace gmopt
