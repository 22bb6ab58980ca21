// The subproblem theorem at work: a fully connected binary model in normal form, where QPBO on the whole model
// labels little, and QPBO on candidate submodels labels more, with a partial-optimality guarantee.
// [subproblem_theorem]
#include <gmopt/gmopt.hpp>

#include <cmath>
#include <iostream>
#include <vector>

int main() {
  // Twelve points on a line. Nodes 0..5 have consistent "object coordinates" (inliers); 6..11 do not.
  const std::vector<double> scene = {0, 0.3, 0.6, 0.9, 1.2, 1.5, 4, 4.3, 4.6, 5.0, 5.3, 5.6};
  const std::vector<double> coord = {0, 0.3, 0.6, 0.9, 1.2, 1.5, 2.0, 0.1, 3.3, 0.7, 2.9, 1.1};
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
  const std::vector<std::vector<gmopt::NodeId>> components = {{0, 1, 2}, {3, 4, 5}, {6, 7, 8}, {9, 10, 11}};
  auto compatible = [&](gmopt::NodeId u, gmopt::NodeId v) { return std::abs(scene[u] - scene[v]) <= D; };
  const auto sets = gmopt::candidate_sets(components, compatible, gmopt::CandidateRule::guaranteed);
  const auto results = gmopt::solve_candidate_submodels(model, sets);
  std::size_t most = 0;
  for (const auto& r : results) {
    std::cout << "candidate " << r.candidate << ": " << r.submodel_nodes << " nodes, QPBO labels " << r.labeled
              << " (" << r.labeled_ones << " inliers)\n";
    most = std::max(most, r.labeled);
  }
  // Proposition 1 + corollary: the candidate that contains the optimum's inliers gives a partially optimal labelling.
  return most >= whole.labeled ? 0 : 1;
}
// [subproblem_theorem]
