#pragma once
// Binary energy terms as max-flow arcs, shared by QPBO and the move-making solvers. Convention (qpbo.hpp): label 0
// is the source side, so an arc s -> u of capacity c is cut, and c paid, when x_u = 1.

#include <cstddef>
#include <vector>

namespace gmopt::detail {

/// Adds a submodular pairwise term theta(x_u, x_v) with A = theta(0,0), B = theta(0,1), C = theta(1,0),
/// D = theta(1,1), A + D <= B + C, written as A + (C - A) x_u + (D - C) x_v + lambda [x_u = 0, x_v = 1] with
/// lambda = B + C - A - D: A into `constant`, the unary parts into the differences `a`, lambda as the arc u -> v
/// (clamped at 0 against rounding).
template <class Flow>
void add_submodular_pair(Flow& flow, std::vector<double>& a, double& constant, typename Flow::NodeIndex u,
                         typename Flow::NodeIndex v, double A, double B, double C, double D) {
  constant += A;
  a[u] += C - A;
  a[v] += D - C;
  const double lambda = B + C - A - D;
  if (lambda > 0) flow.add_edge(u, v, lambda, 0);
}

/// One unary difference a = theta_u(1) - theta_u(0) as u's terminal arc: pay a when x_u = 1 (from the source), or
/// -a when x_u = 0 (to the sink, with a moved into the constant).
template <class Flow>
void add_unary_difference(Flow& flow, typename Flow::NodeIndex u, double a, double& constant) {
  if (a > 0) {
    flow.add_terminal_weights(u, a, 0);
  } else if (a < 0) {
    constant += a;
    flow.add_terminal_weights(u, 0, -a);
  }
}

/// The unary differences of nodes 0 .. a.size() - 1 as terminal arcs (add_unary_difference).
template <class Flow>
void add_unary_differences(Flow& flow, const std::vector<double>& a, double& constant) {
  for (std::size_t i = 0; i < a.size(); ++i)
    add_unary_difference(flow, static_cast<typename Flow::NodeIndex>(i), a[i], constant);
}

}  // namespace gmopt::detail
