// A fully connected model whose pairwise costs are computed from node data on the fly: nothing per edge is stored.
// [functor_model]
#include <gmopt/gmopt.hpp>

#include <cmath>
#include <iostream>
#include <vector>

int main() {
  // Five points on a line; each node picks an offset label 0..2. Pairs want their offsets to agree with the
  // distance between the points; pairs farther apart than 3 may not both take label 2 (a hard constraint).
  const std::vector<double> x = {0.0, 1.0, 2.5, 4.0, 4.2};
  auto unary = [&](gmopt::NodeId u, gmopt::Label l) { return 0.1 * l * x[u]; };
  auto pairwise = [&](gmopt::NodeId u, gmopt::NodeId v, gmopt::Label a, gmopt::Label b) {
    const double d = x[v] - x[u];
    if (d > 3 && a == 2 && b == 2) return gmopt::infinity<double>();
    return std::abs(d - (double(b) - double(a)));
  };
  auto model = gmopt::make_functor_model(gmopt::CompleteGraph(x.size()), std::vector<gmopt::Label>(x.size(), 3),
                                         unary, pairwise);
  const auto best = gmopt::exhaustive_search(model);
  std::cout << "edges " << model.num_edges() << ", optimum " << best.energy << ", labels";
  for (gmopt::Label l : best.labeling) std::cout << " " << l;
  std::cout << "\n";
  return gmopt::energy(model, best.labeling) == best.energy ? 0 : 1;
}
// [functor_model]
