#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "gmopt/graph/complete_graph.hpp"
#include "gmopt/graph/components.hpp"
#include "gmopt/graph/graph.hpp"
#include "gmopt/graph/grid.hpp"
#include "gmopt/graph/point_neighbours.hpp"

using namespace gmopt;

namespace {
std::set<std::pair<NodeId, NodeId>> edge_set(const Graph& g) {
  std::set<std::pair<NodeId, NodeId>> s;
  for (const Edge& e : g.edges()) s.insert({e.u, e.v});
  return s;
}
}  // namespace

TEST(Graph, NormalisesOrientationAndKeepsEdgeIds) {
  const Graph g(4, {{2, 1}, {0, 3}, {1, 0}});
  ASSERT_EQ(g.num_edges(), 3u);
  EXPECT_EQ(g.edge(0), (Edge{1, 2}));
  EXPECT_EQ(g.edge(1), (Edge{0, 3}));
  EXPECT_EQ(g.edge(2), (Edge{0, 1}));
  EXPECT_EQ(g.degree(0), 2u);
  EXPECT_EQ(g.degree(1), 2u);
  const auto nb = g.neighbours(0);
  ASSERT_EQ(nb.size(), 2u);
  EXPECT_EQ(nb[0].node, 1u);
  EXPECT_EQ(nb[0].edge, 2u);
  EXPECT_EQ(nb[1].node, 3u);
  EXPECT_EQ(g.find_edge(2, 1), 0u);
  EXPECT_EQ(g.find_edge(2, 3), kInvalidEdge);
}

TEST(Graph, RejectsSelfLoopsDuplicatesAndBadNodes) {
  EXPECT_THROW(Graph(3, {{1, 1}}), ModelError);
  EXPECT_THROW(Graph(3, {{0, 1}, {1, 0}}), ModelError);
  EXPECT_THROW(Graph(3, {{0, 3}}), ModelError);
  try {
    Graph(3, {{0, 1}, {2, 0}, {1, 0}});
    FAIL() << "duplicate accepted";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("edges 0 and 2"), std::string::npos) << e.what();
  }
}

TEST(CompleteGraph, EdgeIdsAreABijectionOnPairs) {
  for (std::size_t n : {0u, 1u, 2u, 3u, 7u, 50u, 301u}) {
    const CompleteGraph g(n);
    ASSERT_EQ(g.num_edges(), n < 2 ? 0 : n * (n - 1) / 2);
    EdgeId expected = 0;
    for (NodeId u = 0; u < n; ++u) {
      std::size_t count = 0;
      for (const Neighbour nb : g.neighbours(u)) {
        EXPECT_NE(nb.node, u);
        EXPECT_EQ(nb.edge, g.edge_id(u, nb.node));
        ++count;
      }
      EXPECT_EQ(count, n - 1);
      for (NodeId v = u + 1; v < n; ++v, ++expected) {
        ASSERT_EQ(g.edge_id(u, v), expected);
        ASSERT_EQ(g.edge_id(v, u), expected);
        ASSERT_EQ(g.edge(expected), (Edge{u, v})) << "n=" << n << " e=" << expected;
      }
    }
  }
}

TEST(Stencil, PaperRingIsThe48NearestMinusThe8Nearest) {
  // Brute force: all offsets in a big window sorted by squared distance, the 48 nearest minus the 8 nearest.
  std::vector<std::pair<int, GridOffset>> all;
  for (int dy = -6; dy <= 6; ++dy)
    for (int dx = -6; dx <= 6; ++dx)
      if (dx != 0 || dy != 0) all.push_back({dx * dx + dy * dy, {dx, dy}});
  std::stable_sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  ASSERT_NE(all[47].first, all[48].first) << "the 48 nearest are not unique";
  ASSERT_NE(all[7].first, all[8].first);
  std::set<std::pair<int, int>> expected;
  for (std::size_t i = 8; i < 48; ++i) {
    GridOffset o = all[i].second;
    if (o.dy < 0 || (o.dy == 0 && o.dx < 0)) o = {-o.dx, -o.dy};
    expected.insert({o.dx, o.dy});
  }
  const Stencil s = Stencil::nearest_ring(8, 48);
  EXPECT_EQ(s.size(), 40u);
  std::set<std::pair<int, int>> got;
  for (GridOffset o : s.forward_offsets()) got.insert({o.dx, o.dy});
  EXPECT_EQ(got, expected);
  EXPECT_EQ(Stencil::nearest_ring(0, 4).size(), Stencil::four_connected().size());
  EXPECT_EQ(Stencil::nearest_ring(0, 8).size(), Stencil::eight_connected().size());
  EXPECT_THROW(Stencil::nearest_ring(0, 5), ModelError);  // splits the shell at distance sqrt(2)
  EXPECT_THROW(Stencil({{0, 0}}), ModelError);
  EXPECT_EQ(Stencil::window(3).size(), 48u);
}

TEST(GridGraph, MatchesBruteForceForEveryStencil) {
  for (const Stencil& s : {Stencil::four_connected(), Stencil::eight_connected(), Stencil::nearest_ring(8, 48)}) {
    const std::size_t w = 11, h = 9;
    std::mt19937 rng(3);
    std::vector<std::uint8_t> mask(w * h);
    for (auto& m : mask) m = std::bernoulli_distribution(0.8)(rng) ? 1 : 0;
    for (bool masked : {false, true}) {
      const Graph g = grid_graph(w, h, s, masked ? &mask : nullptr);
      std::set<std::pair<int, int>> offs;
      for (GridOffset o : s.forward_offsets()) {
        offs.insert({o.dx, o.dy});
        offs.insert({-o.dx, -o.dy});
      }
      std::set<std::pair<NodeId, NodeId>> expected;
      for (std::size_t a = 0; a < w * h; ++a)
        for (std::size_t b = a + 1; b < w * h; ++b) {
          const int dx = static_cast<int>(b % w) - static_cast<int>(a % w);
          const int dy = static_cast<int>(b / w) - static_cast<int>(a / w);
          if (masked && (mask[a] == 0 || mask[b] == 0)) continue;
          if (offs.count({dx, dy})) expected.insert({static_cast<NodeId>(a), static_cast<NodeId>(b)});
        }
      EXPECT_EQ(edge_set(g), expected);
      EXPECT_EQ(g.num_nodes(), w * h);
    }
  }
  std::vector<std::uint8_t> wrong(5);
  EXPECT_THROW(grid_graph(3, 3, Stencil::four_connected(), &wrong), ModelError);
}

TEST(CompactGridGraph, IsTheMaskedGridGraphRenumbered) {
  std::mt19937 rng(11);
  for (const Stencil& s : {Stencil::eight_connected(), Stencil::nearest_ring(8, 48)}) {
    for (double density : {0.05, 0.5, 1.0}) {
      const std::size_t w = 23, h = 17;
      std::vector<std::uint8_t> mask(w * h);
      for (auto& m : mask) m = std::bernoulli_distribution(density)(rng) ? 1 : 0;
      const CompactGrid c = compact_grid_graph(w, h, s, mask);
      const Graph full = grid_graph(w, h, s, &mask);
      std::size_t active = 0;
      for (std::size_t cell = 0; cell < w * h; ++cell) {
        if (mask[cell] == 0) {
          EXPECT_EQ(c.node[cell], kInvalidNode);
          continue;
        }
        ASSERT_NE(c.node[cell], kInvalidNode);
        EXPECT_EQ(c.cell[c.node[cell]], cell);
        EXPECT_EQ(c.node[cell], active++);  // raster order
      }
      EXPECT_EQ(c.graph.num_nodes(), active);
      std::set<std::pair<NodeId, NodeId>> renamed;
      for (const Edge& e : c.graph.edges()) {
        const auto a = static_cast<NodeId>(c.cell[e.u]), b = static_cast<NodeId>(c.cell[e.v]);
        renamed.insert({std::min(a, b), std::max(a, b)});
      }
      EXPECT_EQ(renamed, edge_set(full));
    }
  }
  EXPECT_THROW(compact_grid_graph(3, 3, Stencil::four_connected(), std::vector<std::uint8_t>(4)), ModelError);
}

TEST(PointNeighbours, KnnAndRadiusMatchBruteForce) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> c(-1, 1);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<Point3> pts(1 + trial * 9);
    for (auto& p : pts) p = {c(rng), c(rng), c(rng)};
    if (pts.size() > 4) pts[3] = pts[1];  // a duplicate point: distance ties
    const std::size_t k = 1 + static_cast<std::size_t>(trial % 6);
    const double r = 0.2 + 0.05 * trial;
    auto d2 = [&](std::size_t a, std::size_t b) {
      double s = 0;
      for (int i = 0; i < 3; ++i) s += (pts[a][i] - pts[b][i]) * (pts[a][i] - pts[b][i]);
      return s;
    };
    std::set<std::pair<NodeId, NodeId>> knn, rad;
    for (std::size_t u = 0; u < pts.size(); ++u) {
      std::vector<std::size_t> others;
      for (std::size_t v = 0; v < pts.size(); ++v)
        if (v != u) others.push_back(v);
      std::sort(others.begin(), others.end(), [&](std::size_t a, std::size_t b) {
        return d2(u, a) != d2(u, b) ? d2(u, a) < d2(u, b) : a < b;
      });
      for (std::size_t i = 0; i < std::min(k, others.size()); ++i)
        knn.insert({static_cast<NodeId>(std::min(u, others[i])), static_cast<NodeId>(std::max(u, others[i]))});
      for (std::size_t v = u + 1; v < pts.size(); ++v)
        if (d2(u, v) <= r * r) rad.insert({static_cast<NodeId>(u), static_cast<NodeId>(v)});
    }
    EXPECT_EQ(edge_set(knn_graph(pts, k)), knn) << "trial " << trial;
    EXPECT_EQ(edge_set(radius_graph(pts, r)), rad) << "trial " << trial;
  }
  EXPECT_THROW(knn_graph({{0, 0, std::nan("")}}, 1), ModelError);
}

TEST(Components, MatchUnionFindOnRandomSubsets) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 50; ++trial) {
    const std::size_t n = 1 + static_cast<std::size_t>(trial) * 3;
    std::vector<Edge> edges;
    for (std::size_t a = 0; a < n; ++a)
      for (std::size_t b = a + 1; b < n; ++b)
        if (std::bernoulli_distribution(2.0 / static_cast<double>(n))(rng))
          edges.push_back({static_cast<NodeId>(a), static_cast<NodeId>(b)});
    const Graph g(n, edges);
    std::vector<std::uint8_t> in(n);
    for (auto& x : in) x = std::bernoulli_distribution(0.7)(rng) ? 1 : 0;
    std::vector<std::size_t> parent(n);
    std::iota(parent.begin(), parent.end(), std::size_t{0});
    auto find = [&](std::size_t x) {
      while (parent[x] != x) x = parent[x] = parent[parent[x]];
      return x;
    };
    for (const Edge& e : edges)
      if (in[e.u] && in[e.v]) parent[find(e.u)] = find(e.v);
    const Components comp = connected_components(g, in);
    std::size_t total = 0;
    for (std::size_t c = 0; c < comp.size(); ++c) {
      total += comp.members[c].size();
      for (NodeId u : comp.members[c]) {
        EXPECT_EQ(comp.component[u], c);
        EXPECT_EQ(find(u), find(comp.members[c][0]));
      }
      if (c > 0) {
        EXPECT_LT(comp.members[c - 1][0], comp.members[c][0]);
      }
    }
    for (std::size_t u = 0; u < n; ++u) {
      if (!in[u]) {
        EXPECT_EQ(comp.component[u], kInvalidNode);
      }
      for (std::size_t v = 0; v < n; ++v)
        if (in[u] && in[v]) {
          EXPECT_EQ(find(u) == find(v), comp.component[u] == comp.component[v]);
        }
    }
    EXPECT_EQ(total, static_cast<std::size_t>(std::count(in.begin(), in.end(), 1)));
  }
  const CompleteGraph k(6);
  const Components all = connected_components(k, {1, 0, 1, 1, 0, 1});
  ASSERT_EQ(all.size(), 1u);
  EXPECT_EQ(all.members[0], (std::vector<NodeId>{0, 2, 3, 5}));
}
