// Quickstart: build a small table model, evaluate a labelling, solve it exactly and with ICM.
// [quickstart]
#include <gmopt/gmopt.hpp>

#include <iostream>

int main() {
  // A 3x3 grid, 3 labels per node, Potts-like smoothing and unaries that prefer label = column.
  const gmopt::Graph grid = gmopt::grid_graph(3, 3, gmopt::Stencil::four_connected());
  gmopt::TableModelBuilder<double> builder(std::vector<gmopt::Label>(grid.num_nodes(), 3));
  for (gmopt::NodeId u = 0; u < grid.num_nodes(); ++u) {
    std::vector<double> unary(3, 1.0);
    unary[u % 3] = 0.0;
    builder.add_unary(u, unary);
  }
  const std::vector<double> smooth = {0, 0.4, 0.4,  //
                                      0.4, 0, 0.4,  //
                                      0.4, 0.4, 0};
  for (const gmopt::Edge& e : grid.edges()) builder.add_pairwise(e.u, e.v, smooth);  // one shared table
  const gmopt::TableModel<double> model = std::move(builder).build();

  const gmopt::Labeling all_zero(model.num_nodes(), 0);
  std::cout << "E(all zero) = " << gmopt::energy(model, all_zero) << "\n";

  const auto exact = gmopt::exhaustive_search(model);  // 3^9 labellings
  const auto local = gmopt::icm(model);
  std::cout << "optimum " << exact.energy << " (" << gmopt::to_string(exact.status) << "), ICM " << local.energy
            << " after " << local.iterations << " sweeps\n";
  return exact.energy <= local.energy ? 0 : 1;
}
// [quickstart]
