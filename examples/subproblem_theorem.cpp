// The subproblem theorem at work: a fully connected binary model in normal form, where QPBO on the whole model
// labels nothing, and QPBO on candidate submodels labels the object, with a partial-optimality guarantee.
// [subproblem_theorem]
#include <gmopt/gmopt.hpp>

#include <cmath>
#include <iostream>
#include <vector>

int main() {
  // Fourteen points on a line, in three rigid groups whose "object coordinates" are consistent within the group:
  // the object (nodes 0..5) and two smaller look-alikes (6..9, 10..13). The groups lie farther apart than D, so
  // at most one of them can be the inliers.
  const std::vector<double> scene = {0, 0.3, 0.6, 0.9, 1.2, 1.5, 5, 5.3, 5.6, 5.9, 10, 10.3, 10.6, 10.9};
  const std::vector<double> coord = {0, 0.3, 0.6, 0.9, 1.2, 1.5, 0.1, 0.4, 0.7, 1.0, 0.5, 0.8, 1.1, 1.4};
  const double D = 2.0;  // the object's diameter: inliers farther apart than D cannot both be inliers
  auto unary = [](gmopt::NodeId, gmopt::Label l) { return l == 1 ? -0.5 : 0.0; };  // each inlier earns 0.5
  auto pairwise = [&](gmopt::NodeId u, gmopt::NodeId v, gmopt::Label a, gmopt::Label b) {
    if (a == 0 || b == 0) return 0.0;  // normal form: only theta(1, 1) is non-zero
    const double d = std::abs(scene[u] - scene[v]);
    return d > D ? gmopt::infinity<double>() : 2.0 * std::abs(std::abs(coord[u] - coord[v]) - d);
  };
  const auto model = gmopt::make_functor_model(gmopt::CompleteGraph(scene.size()),
                                               std::vector<gmopt::Label>(scene.size(), 2), unary, pairwise);
  if (!gmopt::is_normal_form(model)) return 1;

  const auto whole = gmopt::qpbo(model);
  std::cout << "QPBO on the whole model labels " << whole.labeled << " of " << model.num_nodes() << " nodes\n";

  // First-stage components (here: given), compatibility = within the diameter.
  const std::vector<std::vector<gmopt::NodeId>> components = {{0, 1, 2}, {3, 4, 5}, {6, 7, 8, 9}, {10, 11, 12, 13}};
  auto compatible = [&](gmopt::NodeId u, gmopt::NodeId v) { return std::abs(scene[u] - scene[v]) <= D; };
  const auto sets = gmopt::candidate_sets(components, compatible, gmopt::CandidateRule::guaranteed);
  const auto results = gmopt::solve_candidate_submodels(model, sets);
  for (const auto& r : results) {
    std::cout << "candidate " << r.candidate << ": " << r.submodel_nodes << " nodes, QPBO labels " << r.labeled
              << " (" << r.labeled_ones << " inliers)\n";
  }
  // Proposition 1 + corollary: the candidate that contains the optimum's inliers (the first: the object's six
  // nodes) gives a partially optimal labelling for the whole model. The others label their look-alike, with no
  // guarantee: stage three's pose scoring is what tells them apart.
  return whole.labeled == 0 && results.front().labeled_ones == 6 ? 0 : 1;
}
// [subproblem_theorem]
