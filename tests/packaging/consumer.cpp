// A user's program: builds a tiny model with gmopt and solves it exhaustively.
#include <gmopt/gmopt.hpp>

#include <iostream>

int main() {
  gmopt::TableModelBuilder<double> b({2, 2, 2});
  b.add_unary(0, {0, 2});
  b.add_pairwise(0, 1, {0, 1, 1, 0});
  b.add_pairwise(1, 2, {0, 1, 1, 0});
  b.add_pairwise(0, 2, {1, 0, 0, 1});  // frustrated: some edge pays 1
  b.add_constant(2);
  const auto r = gmopt::exhaustive_search(std::move(b).build());
  std::cout << "optimum " << r.energy << "\n";
  return r.energy == 3 ? 0 : 1;
}
