#pragma once
// Random small models for the oracle tests: graphs of several shapes, costs of several kinds, some +inf entries.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "gmopt/graph/graph.hpp"
#include "gmopt/model/table_model.hpp"

namespace gmopt::test {

enum class Shape { chain, tree, cycle, grid, complete, random_sparse };
enum class Costs { random_table, potts, truncated_linear, submodular_binary, mixed };

inline const char* name(Shape s) {
  switch (s) {
    case Shape::chain: return "chain";
    case Shape::tree: return "tree";
    case Shape::cycle: return "cycle";
    case Shape::grid: return "grid";
    case Shape::complete: return "complete";
    case Shape::random_sparse: return "random_sparse";
  }
  return "?";
}

/// Edge list of the given shape on n nodes (grid: as square as possible).
inline std::vector<Edge> random_edges(Shape shape, std::size_t n, std::mt19937& rng) {
  std::vector<Edge> e;
  auto add = [&](std::size_t a, std::size_t b) { e.push_back(Edge{static_cast<NodeId>(a), static_cast<NodeId>(b)}); };
  switch (shape) {
    case Shape::chain:
      for (std::size_t i = 1; i < n; ++i) add(i - 1, i);
      break;
    case Shape::tree:
      for (std::size_t i = 1; i < n; ++i) add(std::uniform_int_distribution<std::size_t>(0, i - 1)(rng), i);
      break;
    case Shape::cycle:
      for (std::size_t i = 1; i < n; ++i) add(i - 1, i);
      if (n > 2) add(n - 1, 0);
      break;
    case Shape::grid: {
      std::size_t w = 1;
      while ((w + 1) * (w + 1) <= n) ++w;
      for (std::size_t i = 0; i < n; ++i) {
        if ((i % w) + 1 < w && i + 1 < n) add(i, i + 1);
        if (i + w < n) add(i, i + w);
      }
      break;
    }
    case Shape::complete:
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = i + 1; j < n; ++j) add(i, j);
      break;
    case Shape::random_sparse:
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = i + 1; j < n; ++j)
          if (std::bernoulli_distribution(0.4)(rng)) add(i, j);
      break;
  }
  return e;
}

struct RandomModelSpec {
  Shape shape = Shape::grid;
  Costs costs = Costs::random_table;
  std::size_t nodes = 6;
  Label min_labels = 2;
  Label max_labels = 3;
  double infinite_fraction = 0.0;  ///< share of table entries set to hard_cost
  double hard_cost = std::numeric_limits<double>::infinity();  ///< a hard constraint: +inf, or a huge finite cost
  double integer_scale = 0.0;      ///< > 0: every cost is rounded to an integer after scaling by this (ties galore)
};

/// Unaries uniform in [0, hi) for `nodes` nodes of `labels` labels each, drawn node by node (for the parametric
/// models the tests build on grids).
inline UnaryTable<double> random_unaries(std::size_t nodes, Label labels, std::mt19937& rng, double hi) {
  UnaryTable<double> un(std::vector<Label>(nodes, labels));
  std::uniform_real_distribution<double> c(0, hi);
  for (NodeId u = 0; u < nodes; ++u)
    for (Label l = 0; l < labels; ++l) un.set(u, l, c(rng));
  return un;
}

/// The spec the binary-solver tests cycle through: trial picks the shape (all six in turn) and a size of
/// min_nodes + trial % spread nodes, two labels each.
inline RandomModelSpec binary_trial_spec(int trial, std::size_t min_nodes, int spread) {
  RandomModelSpec spec;
  spec.shape = static_cast<Shape>(trial % 6);
  spec.min_labels = spec.max_labels = 2;
  spec.nodes = min_nodes + static_cast<std::size_t>(trial % spread);
  return spec;
}

/// The spec the multi-label tests cycle through: trial picks the shape (all six in turn), the cost kind (all five),
/// min_nodes + trial % spread nodes with 2 to max_labels labels, and +inf for a fifth of the entries in every fourth
/// trial.
inline RandomModelSpec mixed_trial_spec(int trial, std::size_t min_nodes, int spread, Label max_labels = 3) {
  RandomModelSpec spec;
  spec.max_labels = max_labels;
  spec.shape = static_cast<Shape>(trial % 6);
  spec.costs = static_cast<Costs>(trial % 5);
  spec.nodes = min_nodes + static_cast<std::size_t>(trial % spread);
  spec.infinite_fraction = trial % 4 == 0 ? 0.2 : 0.0;
  return spec;
}

/// A random table model. Submodular_binary forces 2 labels and theta(0,0)+theta(1,1) <= theta(0,1)+theta(1,0).
inline TableModel<double> random_model(const RandomModelSpec& spec, std::mt19937& rng) {
  const bool binary = spec.costs == Costs::submodular_binary;
  std::uniform_int_distribution<Label> label_count(spec.min_labels, spec.max_labels);
  std::vector<Label> labels(spec.nodes);
  for (Label& l : labels) l = binary ? 2 : label_count(rng);
  std::uniform_real_distribution<double> real_cost(-2.0, 2.0);
  const auto round = [&](double x) { return spec.integer_scale > 0 ? std::round(x * spec.integer_scale) : x; };
  const auto cost = [&](std::mt19937& r) { return round(real_cost(r)); };
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto maybe_inf = [&](double x) { return unit(rng) < spec.infinite_fraction ? spec.hard_cost : x; };
  TableModelBuilder<double> b(labels);
  b.add_constant(cost(rng));
  for (std::size_t u = 0; u < spec.nodes; ++u) {
    std::vector<double> t(labels[u]);
    for (double& x : t) x = maybe_inf(cost(rng));
    b.add_unary(static_cast<NodeId>(u), t);
  }
  for (const Edge& ed : random_edges(spec.shape, spec.nodes, rng)) {
    const Label a = labels[ed.u], c = labels[ed.v];
    std::vector<double> t(static_cast<std::size_t>(a) * c);
    Costs kind = spec.costs;
    if (kind == Costs::mixed) kind = static_cast<Costs>(std::uniform_int_distribution<int>(0, 2)(rng));
    const double w = std::abs(cost(rng));
    for (Label i = 0; i < a; ++i) {
      for (Label j = 0; j < c; ++j) {
        double x = 0;
        switch (kind) {
          case Costs::random_table: x = cost(rng); break;
          case Costs::potts: x = i == j ? 0.0 : w; break;
          case Costs::truncated_linear: x = w * std::min<double>(i > j ? i - j : j - i, 2.0); break;
          default: x = cost(rng); break;
        }
        t[static_cast<std::size_t>(i) * c + j] = binary ? x : maybe_inf(x);
      }
    }
    if (binary) {
      // Make it submodular: lower t00 + t11 below t01 + t10 if needed.
      const double excess = t[0] + t[3] - t[1] - t[2];
      if (excess > 0) t[3] -= excess + round(unit(rng));
    }
    b.add_pairwise(ed.u, ed.v, t);
  }
  return std::move(b).build();
}

}  // namespace gmopt::test
