// TRW-S on a user's own costs: a small denoising model with truncated-linear smoothing, solved with float and
// double messages, with a progress callback.
// [trws_custom_model]
#include <gmopt/gmopt.hpp>

#include <cmath>
#include <iostream>

int main() {
  // A 1D signal of 40 samples with 8 grey levels, observed with noise; labels are the levels.
  const std::size_t n = 40;
  const gmopt::Label levels = 8;
  gmopt::UnaryTable<double> unary(std::vector<gmopt::Label>(n, levels));
  for (gmopt::NodeId u = 0; u < n; ++u) {
    const double observed = u < n / 2 ? 2.0 + (u % 3 == 0) : 6.0 - (u % 4 == 0);
    for (gmopt::Label l = 0; l < levels; ++l) unary.set(u, l, std::abs(observed - l));
  }
  std::vector<gmopt::Edge> edges;
  for (gmopt::NodeId u = 0; u + 1 < n; ++u) edges.push_back({u, u + 1});
  // theta(a, b) = 1.5 min(|a - b|, 2): O(L) messages, recognised at compile time.
  const gmopt::TruncatedLinearModel<double> model(std::move(unary), gmopt::Graph(n, edges),
                                                  gmopt::TruncatedLinear<double>{1.5, 2.0});

  gmopt::TrwsParams params;
  params.max_iterations = 50;
  params.progress = [](const gmopt::TrwsProgress& p) {
    if (p.iteration % 10 == 0) std::cout << "iteration " << p.iteration << ": bound " << p.lower_bound << "\n";
    return true;  // false would stop the solver
  };
  const auto result = gmopt::trws(model, params);          // double messages
  const auto quick = gmopt::trws<float>(model, params);    // float messages: half the memory
  std::cout << "energy " << result.energy << ", bound " << result.lower_bound << " ("
            << gmopt::to_string(result.status) << "), float messages: energy " << quick.energy << "\n";
  // A chain is a tree: the bound meets the energy, the labelling is optimal.
  return result.status == gmopt::SolverStatus::optimal ? 0 : 1;
}
// [trws_custom_model]
