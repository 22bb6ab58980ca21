#pragma once
// The result every solver returns. It starts out invalid: status not_run, energy +inf, lower bound -inf.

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
  infeasible,        ///< every labelling has energy +inf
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
  }
  return "unknown";
}

template <class T = Energy>
struct SolverResult {
  Labeling labeling;                 ///< best labelling found (empty while not_run)
  T energy = infinity<T>();          ///< energy(model, labeling)
  T lower_bound = -infinity<T>();    ///< a proven lower bound on the optimum; -inf where the solver has none
  bool has_lower_bound = false;      ///< false for solvers that compute no bound (ICM)
  std::size_t iterations = 0;
  SolverStatus status = SolverStatus::not_run;
  double time_s = 0;                 ///< wall time of the solver itself
};

}  // namespace gmopt
