#pragma once
// Exhaustive search: the reference that every other solver is tested against. Enumerates all labellings in
// mixed-radix order (node 0 fastest) with an incremental energy update, so each step costs O(degree of the changed
// nodes), amortised O(1) nodes per step.
//
// Refuses (ModelError) state spaces above Params::max_states (default 2^26, about a second per million states per
// edge); the bound is checked before any work. +inf costs are fine: an all-infinite model returns status infeasible
// with energy +inf and the first labelling.
//
// Ties: the first optimum in enumeration order is returned. all_optima() lists every optimal labelling, for tests of
// partial optimality ("some optimum agrees with ...").

#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "gmopt/core/error.hpp"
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

/// Enumerates every labelling and calls visit(x, E(x)). E is recomputed for the nodes that changed.
template <class M, class Visit>
void enumerate_labelings(const M& m, std::uint64_t max_states, Visit&& visit) {
  using T = value_type_t<M>;
  count_states(m, max_states);
  const std::size_t n = m.num_nodes();
  Labeling x(n, 0);
  if (n == 0) {
    visit(x, static_cast<T>(m.constant()));
    return;
  }
  // Each node's term is "unary + edges to lower-numbered neighbours". The running total keeps finite terms in a
  // long double sum and counts infinite ones apart, so +inf never meets a subtraction. The odometer changes nodes
  // 0..k; only their terms and those of their higher neighbours are recomputed (amortised O(degree) per step).
  std::vector<long double> term(n, 0);
  auto node_term = [&](std::size_t u) {
    long double t = m.unary(static_cast<NodeId>(u), x[u]);
    for (const auto& nb : m.graph().neighbours(static_cast<NodeId>(u))) {
      if (nb.node >= u) continue;
      t += pairwise_cost(m, nb.edge, nb.node, static_cast<NodeId>(u), x[nb.node], x[u]);
    }
    return t;
  };
  long double finite_sum = 0;
  std::size_t infinite_terms = 0;
  auto put = [&](std::size_t u, long double sign) {
    if (std::isinf(term[u])) {
      infinite_terms = sign > 0 ? infinite_terms + 1 : infinite_terms - 1;
    } else {
      finite_sum += sign * term[u];
    }
  };
  for (std::size_t u = 0; u < n; ++u) {
    term[u] = node_term(u);
    put(u, 1);
  }
  std::vector<std::size_t> stamp(n, 0);
  std::size_t step = 0;
  std::vector<std::size_t> changed;
  for (;;) {
    const long double e =
        infinite_terms > 0 ? static_cast<long double>(infinity<T>()) : static_cast<long double>(m.constant()) + finite_sum;
    visit(x, static_cast<T>(e));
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
      put(u, -1);
      term[u] = node_term(u);
      put(u, 1);
    }
  }
}

}  // namespace detail

/// The optimum of m by enumeration.
template <class M>
SolverResult<value_type_t<M>> exhaustive_search(const M& m, const ExhaustiveParams& params = {}) {
  using T = value_type_t<M>;
  const auto start = std::chrono::steady_clock::now();
  SolverResult<T> r;
  bool first = true;
  detail::enumerate_labelings(m, params.max_states, [&](const Labeling& x, T e) {
    if (std::isnan(e)) throw ModelError("exhaustive search: a cost of the model is NaN");
    if (first || e < r.energy) {
      r.energy = e;
      r.labeling = x;
      first = false;
    }
    ++r.iterations;
  });
  r.energy = energy(m, r.labeling);  // exact, free of the running sum's rounding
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
  const T best = exhaustive_search(m, params).energy;
  std::vector<Labeling> out;
  if (is_plus_infinity(best)) return out;
  detail::enumerate_labelings(m, params.max_states, [&](const Labeling& x, T e) {
    if (e <= best + static_cast<T>(params.tie_tolerance)) out.push_back(x);
  });
  return out;
}

}  // namespace gmopt
