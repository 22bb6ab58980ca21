#pragma once
// Exhaustive search: the reference that every other solver is tested against. Enumerates all labellings in
// mixed-radix order (node 0 fastest) with an incremental energy update, so each step costs O(degree of the changed
// nodes), amortised O(1) nodes per step. The running energy is exact (detail::ExactSum: the changed nodes' costs
// leave the sum exactly as they entered it) and labellings are compared exactly, so the optimum is right for any
// finite costs the value type holds: a hard constraint written as 1e20 does not swallow a cost of 0.25.
//
// Refuses (ModelError) state spaces above Params::max_states (default 2^26, about a second per million states per
// edge); the bound is checked before any work. +inf costs are fine: an all-infinite model returns status infeasible
// with energy +inf and the first labelling.
//
// Ties: the first optimum in enumeration order is returned. all_optima() lists every labelling within a tolerance of
// the optimum, for tests of partial optimality ("some optimum agrees with ...").

#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "gmopt/core/error.hpp"
#include "gmopt/detail/exact_sum.hpp"
#include "gmopt/model/concept.hpp"
#include "gmopt/model/energy.hpp"
#include "gmopt/solvers/result.hpp"

namespace gmopt {

struct ExhaustiveParams {
  std::uint64_t max_states = std::uint64_t{1} << 26;
  /// Energies within this absolute tolerance of the optimum count as optimal in all_optima().
  double tie_tolerance = 1e-9;
};

namespace detail {

template <class M>
std::uint64_t count_states(const M& m, std::uint64_t limit) {
  std::uint64_t states = 1;
  for (std::size_t u = 0; u < m.num_nodes(); ++u) {
    const std::uint64_t l = m.num_labels(static_cast<NodeId>(u));
    if (states > limit / l) {
      throw ModelError("exhaustive search: the state space exceeds the limit of " + std::to_string(limit) +
                       " labellings");
    }
    states *= l;
  }
  return states;
}

/// Enumerates every labelling and calls visit(x, sum), sum the exact E(x) (ExactSum: value() rounds it). Only the
/// costs of the nodes that changed are taken out of the sum and put back.
template <class M, class Visit>
void enumerate_labelings(const M& m, std::uint64_t max_states, Visit&& visit) {
  using T = value_type_t<M>;
  count_states(m, max_states);
  const std::size_t n = m.num_nodes();
  Labeling x(n, 0);
  ExactSum<T> sum;
  auto checked = [](T v) {
    if (std::isnan(v)) throw ModelError("exhaustive search: a cost of the model is NaN");
    return v;
  };
  sum.add(checked(static_cast<T>(m.constant())));
  if (n == 0) {
    visit(x, sum);
    return;
  }
  // Node u owns its unary and its edges to lower-numbered neighbours; their current costs are kept in
  // cost[first[u] .. first[u + 1]), so that the same values leave the sum as entered it. The odometer changes nodes
  // 0..k; only their costs and those of their higher neighbours are recomputed (amortised O(degree) per step).
  std::vector<std::size_t> first(n + 1, 0);
  for (std::size_t u = 0; u < n; ++u) {
    std::size_t owned = 1;
    for (const auto& nb : m.graph().neighbours(static_cast<NodeId>(u)))
      if (nb.node < u) ++owned;
    first[u + 1] = first[u] + owned;
  }
  std::vector<T> cost(first[n]);
  auto enter = [&](std::size_t u) {
    std::size_t c = first[u];
    cost[c] = checked(m.unary(static_cast<NodeId>(u), x[u]));
    sum.add(cost[c++]);
    for (const auto& nb : m.graph().neighbours(static_cast<NodeId>(u))) {
      if (nb.node >= u) continue;
      cost[c] = checked(static_cast<T>(pairwise_cost(m, nb.edge, nb.node, static_cast<NodeId>(u), x[nb.node], x[u])));
      sum.add(cost[c++]);
    }
  };
  auto leave = [&](std::size_t u) {
    for (std::size_t c = first[u]; c < first[u + 1]; ++c) sum.add(cost[c], -1);
  };
  for (std::size_t u = 0; u < n; ++u) enter(u);
  std::vector<std::size_t> stamp(n, 0);
  std::size_t step = 0;
  std::vector<std::size_t> changed;
  for (;;) {
    visit(x, sum);
    std::size_t k = 0;
    ++step;
    changed.clear();
    auto mark = [&](std::size_t u) {
      if (stamp[u] != step) {
        stamp[u] = step;
        changed.push_back(u);
      }
    };
    while (k < n) {
      mark(k);
      for (const auto& nb : m.graph().neighbours(static_cast<NodeId>(k)))
        if (nb.node > k) mark(nb.node);
      if (++x[k] < m.num_labels(static_cast<NodeId>(k))) break;
      x[k] = 0;
      ++k;
    }
    if (k == n) return;
    for (std::size_t u : changed) {
      leave(u);  // the stored costs of the old labels
      enter(u);
    }
  }
}

/// Whether a is below b, exactly (+inf above every finite sum).
template <class T>
bool exactly_below(const ExactSum<T>& a, const ExactSum<T>& b) {
  if (a.has_plus_infinity()) return false;
  if (b.has_plus_infinity()) return true;
  return a.compare(b) < 0;
}

}  // namespace detail

/// The optimum of m by enumeration.
template <class M>
SolverResult<value_type_t<M>> exhaustive_search(const M& m, const ExhaustiveParams& params = {}) {
  using T = value_type_t<M>;
  const auto start = std::chrono::steady_clock::now();
  SolverResult<T> r;
  bool first = true;
  detail::ExactSum<T> best;
  detail::enumerate_labelings(m, params.max_states, [&](const Labeling& x, const detail::ExactSum<T>& e) {
    if (first || detail::exactly_below(e, best)) {
      best = e;
      r.labeling = x;
      first = false;
    }
    ++r.iterations;
  });
  r.energy = energy(m, r.labeling);  // the optimum's exact energy, rounded once
  r.lower_bound = r.energy;
  r.has_lower_bound = true;
  r.status = is_plus_infinity(r.energy) ? SolverStatus::infeasible : SolverStatus::optimal;
  r.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

/// Every labelling whose energy is within params.tie_tolerance of the optimum (empty if the model is infeasible).
template <class M>
std::vector<Labeling> all_optima(const M& m, const ExhaustiveParams& params = {}) {
  using T = value_type_t<M>;
  const SolverResult<T> opt = exhaustive_search(m, params);
  std::vector<Labeling> out;
  if (is_plus_infinity(opt.energy)) return out;
  detail::ExactSum<T> best;
  bool found = false;
  // The optimum's exact sum, then every labelling within the tolerance of it.
  detail::enumerate_labelings(m, params.max_states, [&](const Labeling& x, const detail::ExactSum<T>& e) {
    if (!found && x == opt.labeling) {
      best = e;
      found = true;
    }
  });
  detail::enumerate_labelings(m, params.max_states, [&](const Labeling& x, const detail::ExactSum<T>& e) {
    if (!e.has_plus_infinity() && e.minus(best) <= static_cast<T>(params.tie_tolerance)) out.push_back(x);
  });
  return out;
}

}  // namespace gmopt
