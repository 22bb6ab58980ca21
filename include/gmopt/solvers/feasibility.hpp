#pragma once
// Feasibility repair: turn a labelling whose energy is +inf into a finite one, or prove that none exists.
//
// Message passing and move-making solvers can end on an infinite labelling although a finite one exists (TRW-S's
// sequential extraction, ICM stuck where no single move is finite, QPBO's unlabelled nodes set to 0). The repair:
//
//  1. Min-conflicts descent. Visit the nodes in id order and give each the label that minimises, lexicographically,
//     (the number of its infinite terms, the sum of its finite terms) with the other labels fixed; ties keep the
//     label. Each move lowers the total (number of infinite terms, sum of the finite ones), so the sweeps end; with
//     no infinite term left this is ICM, which then polishes the finite labelling.
//  2. If infinite terms remain: an exact search. The nodes in conflict form a region R; the others keep their labels.
//     Depth-first search over R, the node with the fewest labels left first (labels with an infinite unary, or an
//     infinite pair with a node outside R, are out from the start), the current label tried first, then the others
//     by unary cost; each assignment removes the labels of R's unassigned neighbours it forbids (forward checking).
//     A complete assignment is finite and goes through step 1 again. When R has no finite assignment, R grows by
//     its neighbours and the search repeats; when R holds every free node, no finite labelling exists.
//
// Nodes marked in `fixed` keep their labels throughout (QPBO's persistent part). The search is bounded by
// FeasibilityParams::max_search_steps assignments; beyond that the answer is unknown.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "gmopt/core/types.hpp"
#include "gmopt/model/concept.hpp"
#include "gmopt/model/energy.hpp"
#include "gmopt/solvers/result.hpp"

namespace gmopt {

struct FeasibilityParams {
  std::size_t max_sweeps = 100;                ///< of the min-conflicts descent, each time it runs
  std::size_t max_search_steps = 1'000'000;    ///< label assignments of the exact search, in all
};

enum class Feasibility {
  finite,      ///< the labelling is now finite
  infeasible,  ///< proven: no finite labelling agrees with the fixed nodes
  unknown,     ///< the search budget ran out
};

namespace detail {

/// Costs of node u's terms with label l and the neighbours' labels from x: (number infinite, sum of the finite).
template <class M>
std::pair<std::size_t, double> local_terms(const M& m, NodeId u, Label l, const Labeling& x) {
  std::size_t inf = 0;
  double sum = 0;
  auto add = [&](double c) {
    if (std::isinf(c)) ++inf;
    else sum += c;
  };
  add(static_cast<double>(m.unary(u, l)));
  for (const auto& nb : m.graph().neighbours(u)) {
    const NodeId v = nb.node;
    add(static_cast<double>(pairwise_cost_oriented(m, nb.edge, u, v, l, x[v])));
  }
  return {inf, sum};
}

/// Step 1: returns the number of nodes still in an infinite term.
template <class M>
std::size_t min_conflicts(const M& m, Labeling& x, const std::vector<char>& fixed, std::size_t max_sweeps) {
  const std::size_t n = m.num_nodes();
  for (std::size_t sweep = 0; sweep < max_sweeps; ++sweep) {
    bool changed = false;
    for (std::size_t uu = 0; uu < n; ++uu) {
      if (fixed[uu]) continue;
      const auto u = static_cast<NodeId>(uu);
      auto best = local_terms(m, u, x[u], x);
      Label best_label = x[u];
      for (Label l = 0; l < m.num_labels(u); ++l) {
        if (l == x[u]) continue;
        const auto c = local_terms(m, u, l, x);
        if (c.first < best.first || (c.first == best.first && c.second < best.second)) {
          best = c;
          best_label = l;
        }
      }
      if (best_label != x[u]) {
        x[u] = best_label;
        changed = true;
      }
    }
    if (!changed) break;
  }
  std::size_t in_conflict = 0;
  for (std::size_t u = 0; u < n; ++u) in_conflict += local_terms(m, static_cast<NodeId>(u), x[u], x).first > 0;
  return in_conflict;
}

/// Step 2 on one region: depth-first search with forward checking. Returns finite (x updated), infeasible (no
/// finite assignment of the region with the rest fixed) or unknown (out of steps).
template <class M>
Feasibility search_region(const M& m, Labeling& x, const std::vector<NodeId>& region, std::size_t& steps) {
  const std::size_t r = region.size();
  const Label lmax = m.max_labels();
  std::vector<std::uint32_t> index(m.num_nodes(), UINT32_MAX);  // node -> position in region
  for (std::size_t i = 0; i < r; ++i) index[region[i]] = static_cast<std::uint32_t>(i);
  std::vector<char> alive(r * lmax, 0);
  std::vector<Label> count(r, 0);
  for (std::size_t i = 0; i < r; ++i) {
    const NodeId u = region[i];
    for (Label l = 0; l < m.num_labels(u); ++l) {
      bool ok = !std::isinf(static_cast<double>(m.unary(u, l)));
      for (const auto& nb : m.graph().neighbours(u)) {
        if (!ok) break;
        if (index[nb.node] == UINT32_MAX) ok = !std::isinf(static_cast<double>(pairwise_cost_oriented(m, nb.edge, u, nb.node, l, x[nb.node])));
      }
      alive[i * lmax + l] = ok;
      count[i] += ok;
    }
    if (count[i] == 0) return Feasibility::infeasible;
  }
  struct Removal {
    std::uint32_t node;
    Label label;
  };
  std::vector<Removal> trail;
  struct Frame {
    std::uint32_t node;
    std::vector<Label> labels;  // to try, in order
    std::size_t next = 0;
    std::size_t trail_size = 0;
  };
  std::vector<Frame> stack;
  std::vector<char> assigned(r, 0);
  auto choose = [&]() -> std::uint32_t {
    std::uint32_t best = UINT32_MAX;
    for (std::uint32_t i = 0; i < r; ++i)
      if (!assigned[i] && (best == UINT32_MAX || count[i] < count[best])) best = i;
    return best;
  };
  auto open = [&](std::uint32_t i) {
    Frame f{i, {}, 0, trail.size()};
    const NodeId u = region[i];
    for (Label l = 0; l < m.num_labels(u); ++l)
      if (alive[i * lmax + l] && l != x[u]) f.labels.push_back(l);
    std::stable_sort(f.labels.begin(), f.labels.end(), [&](Label a, Label b) { return m.unary(u, a) < m.unary(u, b); });
    if (alive[i * lmax + x[u]]) f.labels.insert(f.labels.begin(), x[u]);
    assigned[i] = 1;
    stack.push_back(std::move(f));
  };
  auto undo_to = [&](std::size_t size) {
    while (trail.size() > size) {
      const Removal& rm = trail.back();
      alive[rm.node * lmax + rm.label] = 1;
      ++count[rm.node];
      trail.pop_back();
    }
  };
  if (r == 0) return Feasibility::finite;
  open(choose());
  while (!stack.empty()) {
    Frame& f = stack.back();
    undo_to(f.trail_size);
    if (f.next == f.labels.size()) {
      assigned[f.node] = 0;
      stack.pop_back();
      continue;
    }
    if (steps == 0) return Feasibility::unknown;
    --steps;
    const NodeId u = region[f.node];
    const Label l = f.labels[f.next++];
    x[u] = l;
    bool wiped = false;
    for (const auto& nb : m.graph().neighbours(u)) {
      const std::uint32_t j = index[nb.node];
      if (j == UINT32_MAX || assigned[j]) continue;
      for (Label k = 0; k < m.num_labels(nb.node); ++k) {
        if (!alive[j * lmax + k] || !std::isinf(static_cast<double>(pairwise_cost_oriented(m, nb.edge, u, nb.node, l, k)))) continue;
        alive[j * lmax + k] = 0;
        --count[j];
        trail.push_back({j, k});
      }
      if (count[j] == 0) {
        wiped = true;
        break;
      }
    }
    if (wiped) continue;
    const std::uint32_t next = choose();
    if (next == UINT32_MAX) return Feasibility::finite;
    open(next);
  }
  return Feasibility::infeasible;
}

}  // namespace detail

/// Makes x finite if it can (see the header comment). fixed: empty, or one flag per node (nonzero: keep its label).
template <class M>
Feasibility repair_feasibility(const M& m, Labeling& x, const std::vector<char>& fixed_nodes = {},
                               const FeasibilityParams& params = {}) {
  const std::size_t n = m.num_nodes();
  const std::vector<char> fixed = fixed_nodes.empty() ? std::vector<char>(n, 0) : fixed_nodes;
  if (detail::min_conflicts(m, x, fixed, params.max_sweeps) == 0) return Feasibility::finite;
  // The region: free nodes in an infinite term, grown by their neighbours while it has no finite assignment.
  std::vector<char> in_region(n, 0);
  std::vector<NodeId> region;
  for (std::size_t u = 0; u < n; ++u)
    if (!fixed[u] && detail::local_terms(m, static_cast<NodeId>(u), x[u], x).first > 0) {
      in_region[u] = 1;
      region.push_back(static_cast<NodeId>(u));
    }
  std::size_t steps = params.max_search_steps;
  for (;;) {
    Labeling y = x;
    const Feasibility f = detail::search_region(m, y, region, steps);
    if (f == Feasibility::finite) {
      x = std::move(y);
      // The region's assignment is finite with everything around it; the descent polishes the whole labelling.
      return detail::min_conflicts(m, x, fixed, params.max_sweeps) == 0 ? Feasibility::finite : Feasibility::unknown;
    }
    if (f == Feasibility::unknown) return f;
    const std::size_t before = region.size();
    for (std::size_t i = 0; i < before; ++i)
      for (const auto& nb : m.graph().neighbours(region[i]))
        if (!in_region[nb.node] && !fixed[nb.node]) {
          in_region[nb.node] = 1;
          region.push_back(nb.node);
        }
    if (region.size() == before) {
      // No free node outside the region touches it: the region's constraints are all there are; it is infeasible
      // whatever the rest does, unless free nodes elsewhere were never in the region (they are not connected to it).
      return Feasibility::infeasible;
    }
  }
}

/// A solver's last step: a result whose energy is +inf without a proof of infeasibility gets the repair. Found:
/// the finite labelling replaces it (repaired = true, the status stays); proven infeasible (with no fixed nodes):
/// status infeasible; otherwise status no_finite_labeling.
template <class M, class R>
void repair_infinite_result(const M& m, R& r, const std::vector<char>& fixed = {}, const FeasibilityParams& params = {}) {
  if (!is_plus_infinity(r.energy) || r.status == SolverStatus::infeasible || r.labeling.size() != m.num_nodes()) return;
  Labeling y = r.labeling;
  Feasibility f = repair_feasibility(m, y, fixed, params);
  if (f == Feasibility::infeasible && !fixed.empty()) {
    y = r.labeling;
    f = repair_feasibility(m, y, {}, params);
  }
  if (f == Feasibility::finite) {
    r.labeling = std::move(y);
    r.energy = energy(m, r.labeling);
    r.repaired = true;
  } else {
    r.status = f == Feasibility::infeasible ? SolverStatus::infeasible : SolverStatus::no_finite_labeling;
    if (f == Feasibility::infeasible) r.lower_bound = infinity<decltype(r.energy)>();
  }
}

}  // namespace gmopt
