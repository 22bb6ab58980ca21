#pragma once
// A stereo-like grid for the benchmarks: 640 x 480 nodes, 4-connected, 16 disparity labels, unaries preferring labels
// near a smooth disparity ramp plus noise, truncated linear pairwise terms (weight 10, truncation 3). Deterministic.

#include <cmath>
#include <random>
#include <vector>

#include "gmopt/graph/grid.hpp"
#include "gmopt/model/parametric_model.hpp"

namespace gmopt::bench {

inline const TruncatedLinearModel<double>& stereo_like_model() {
  static const auto model = [] {
    const std::size_t w = 640, h = 480;
    Graph g = grid_graph(w, h, Stencil::four_connected());
    UnaryTable<double> un(std::vector<Label>(w * h, 16));
    std::mt19937 rng(2);
    std::uniform_real_distribution<double> c(0, 20);
    for (NodeId u = 0; u < w * h; ++u) {
      const double ramp = 15.0 * static_cast<double>(u % w) / w;
      for (Label l = 0; l < 16; ++l) un.set(u, l, std::abs(l - ramp) * 4 + c(rng));
    }
    return TruncatedLinearModel<double>(std::move(un), std::move(g), TruncatedLinear<double>{10, 3});
  }();
  return model;
}

}  // namespace gmopt::bench
