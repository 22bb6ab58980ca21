#pragma once
// The result every solver returns. It starts out invalid: status not_run, energy +inf, lower bound -inf.
//
// Rounding. The energy is exact (energy() sums exactly and rounds once). A solver's bound is computed in floating
// point, and when the finite costs span more than the value type resolves (hard constraints written as 1e20 beside
// costs of 1) its rounding can exceed the small costs. So every bound is reported as the computed value minus a
// margin for its rounding, bound_margin (about 16 * epsilon * the magnitude of the numbers it is summed from; see
// each solver's header), which keeps it a bound. Optimality is claimed only where the exact energy meets that bound
// (within the solver's tolerance), or, for QPBO, where every node is persistent. precision_limited says that the
// margin exceeds kPrecisionLimit (1e-3) times the model's small costs (model/cost_scale.hpp: the 10th percentile of
// the nonzero finite |entries|): rounding may then decide between labellings that differ by such a cost, so the
// bound is weak and QPBO's persistencies are not guaranteed. Hard constraints written as 1e20 set it; +inf does not.
// With float messages TRW-S sets it on large models: their bound is only good to about 1e-7 of its magnitude.

#include <cstddef>
#include <string>

#include "gmopt/core/types.hpp"

namespace gmopt {

enum class SolverStatus {
  not_run,           ///< the solver has not produced a result
  optimal,           ///< energy is proven optimal (exhaustive search; a bound that meets the energy)
  converged,         ///< the solver's own convergence test holds (a local optimum, a stalled bound)
  iteration_limit,   ///< stopped after the requested number of iterations
  time_limit,        ///< stopped by the time limit
  stopped_by_callback,
  infeasible,        ///< proven: every labelling has energy +inf
  no_finite_labeling,  ///< energy +inf: no finite labelling was found, and none is proven not to exist
};

inline const char* to_string(SolverStatus s) {
  switch (s) {
    case SolverStatus::not_run: return "not_run";
    case SolverStatus::optimal: return "optimal";
    case SolverStatus::converged: return "converged";
    case SolverStatus::iteration_limit: return "iteration_limit";
    case SolverStatus::time_limit: return "time_limit";
    case SolverStatus::stopped_by_callback: return "stopped_by_callback";
    case SolverStatus::infeasible: return "infeasible";
    case SolverStatus::no_finite_labeling: return "no_finite_labeling";
  }
  return "unknown";
}

template <class T = Energy>
struct SolverResult {
  Labeling labeling;                 ///< best labelling found (empty while not_run)
  T energy = infinity<T>();          ///< energy(model, labeling)
  T lower_bound = -infinity<T>();    ///< a proven lower bound on the optimum; -inf where the solver has none
  bool has_lower_bound = false;      ///< false for solvers that compute no bound (ICM)
  double bound_margin = 0;           ///< subtracted from the computed bound for its rounding (see above)
  bool precision_limited = false;    ///< the rounding margin exceeds 1e-3 of the small costs (see above)
  bool repaired = false;             ///< the solver's labelling was +inf and the feasibility repair made it finite
  std::size_t iterations = 0;
  SolverStatus status = SolverStatus::not_run;
  double time_s = 0;                 ///< wall time of the solver itself
};

}  // namespace gmopt
