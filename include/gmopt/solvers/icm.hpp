#pragma once
// Iterated conditional modes (Besag 1986): visit nodes in id order, give each the label that minimises the energy
// with all other labels fixed, until a full sweep changes nothing. A reference solver: no bound, a local optimum.
//
// Start: Params::initial if given, else each node's best unary label. Infinite costs: a move is taken only if it
// strictly lowers the node's local energy, so ICM leaves an infeasible start only when a feasible label exists
// locally. A result that is still +inf goes through the feasibility repair (feasibility.hpp), which finds a finite
// labelling whenever one exists within its search budget, or proves that none does. Ties keep the current label, so
// ICM always terminates.

#include <chrono>
#include <cstddef>
#include <vector>

#include "gmopt/core/types.hpp"
#include "gmopt/model/concept.hpp"
#include "gmopt/model/energy.hpp"
#include "gmopt/solvers/feasibility.hpp"
#include "gmopt/solvers/result.hpp"

namespace gmopt {

struct IcmParams {
  std::size_t max_iterations = 1000;  ///< full sweeps
  double time_limit_s = infinity<double>();  ///< checked after each sweep
  Labeling initial;                   ///< empty: argmin of the unaries
};

template <class M>
SolverResult<value_type_t<M>> icm(const M& m, const IcmParams& params = {}) {
  using T = value_type_t<M>;
  const auto start = std::chrono::steady_clock::now();
  const std::size_t n = m.num_nodes();
  SolverResult<T> r;
  Labeling x;
  if (!params.initial.empty()) {
    validate_labeling(m, params.initial);
    x = params.initial;
  } else {
    x = unary_argmin_labeling(m);
  }
  std::vector<T> local(m.max_labels());
  const auto& g = m.graph();
  r.status = SolverStatus::iteration_limit;
  for (std::size_t it = 0; it < params.max_iterations; ++it) {
    bool changed = false;
    for (std::size_t u = 0; u < n; ++u) {
      const auto uu = static_cast<NodeId>(u);
      const Label L = m.num_labels(uu);
      for (Label l = 0; l < L; ++l) local[l] = m.unary(uu, l);
      for (const auto& nb : g.neighbours(uu)) {
        const NodeId v = nb.node;
        for (Label l = 0; l < L; ++l)
          local[l] += pairwise_cost_oriented(m, nb.edge, uu, v, l, x[v]);
      }
      Label best = x[u];
      for (Label l = 0; l < L; ++l)
        if (local[l] < local[best]) best = l;
      if (best != x[u]) {
        x[u] = best;
        changed = true;
      }
    }
    r.iterations = it + 1;
    if (!changed) {
      r.status = SolverStatus::converged;
      break;
    }
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > params.time_limit_s) {
      r.status = SolverStatus::time_limit;
      break;
    }
  }
  r.energy = energy(m, x);
  r.labeling = std::move(x);
  repair_infinite_result(m, r);
  r.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace gmopt
