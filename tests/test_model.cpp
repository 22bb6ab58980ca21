#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "gmopt/graph/complete_graph.hpp"
#include "gmopt/graph/grid.hpp"
#include "gmopt/model/concept.hpp"
#include "gmopt/model/convert.hpp"
#include "gmopt/model/energy.hpp"
#include "gmopt/model/functor_model.hpp"
#include "gmopt/model/parametric_model.hpp"
#include "gmopt/model/table_model.hpp"
#include "support/random_models.hpp"

using namespace gmopt;

static_assert(pairwise_kind_v<TableModel<double>> == PairwiseKind::table);
static_assert(pairwise_kind_v<PottsModel<float>> == PairwiseKind::potts);
static_assert(pairwise_kind_v<TruncatedLinearModel<double>> == PairwiseKind::truncated_linear);
static_assert(pairwise_kind_v<TruncatedQuadraticModel<double>> == PairwiseKind::truncated_quadratic);

TEST(TableModel, RepeatedFactorsAddAndOrientationIsNormalised) {
  TableModelBuilder<double> b({2, 3});
  b.add_constant(1.5);
  b.add_unary(0, {1, 2});
  b.add_unary(0, {10, 20});
  // Given as (1, 0): rows are labels of node 1 (3 rows), columns of node 0.
  b.add_pairwise(1, 0, {0, 1, 2, 3, 4, 5});
  b.add_pairwise(0, 1, {100, 200, 300, 400, 500, 600});
  const TableModel<double> m = std::move(b).build();
  ASSERT_EQ(m.num_edges(), 1u);
  EXPECT_EQ(m.graph().edge(0), (Edge{0, 1}));
  EXPECT_EQ(m.unary(0, 1), 22);
  // theta_01(a, c) = t_10[c][a] + t_01[a][c]
  EXPECT_EQ(m.pairwise(0, 0, 2), 4 + 300);
  EXPECT_EQ(m.pairwise(0, 1, 0), 1 + 400);
  EXPECT_EQ(energy(m, {1, 2}), 1.5 + 22 + 0 + 5 + 600);
  EXPECT_EQ(m.num_tables(), 1u);  // the first, partial table was dropped
}

TEST(TableModel, IdenticalTablesAreShared) {
  const Graph g = grid_graph(20, 10, Stencil::four_connected());
  std::vector<Label> labels(g.num_nodes(), 4);
  TableModelBuilder<double> b(labels);
  std::vector<double> potts(16, 1.0), other(16, 2.0);
  for (std::size_t i = 0; i < 4; ++i) potts[i * 5] = 0;
  for (const Edge& e : g.edges()) b.add_pairwise(e.u, e.v, (e.u % 7 == 0) ? other : potts);
  const TableModel<double> m = std::move(b).build();
  EXPECT_EQ(m.num_edges(), g.num_edges());
  EXPECT_EQ(m.num_tables(), 2u);
  EXPECT_LT(m.memory_bytes(), g.num_edges() * 16 * sizeof(double) / 4);
}

TEST(TableModel, RejectsBadInputWithNamedItem) {
  TableModelBuilder<double> b({2, 2});
  EXPECT_THROW(b.add_unary(0, {1}), ModelError);
  EXPECT_THROW(b.add_unary(2, {1, 2}), ModelError);
  EXPECT_THROW(b.add_pairwise(0, 0, {1, 2, 3, 4}), ModelError);
  EXPECT_THROW(b.add_pairwise(0, 1, {1, 2, 3}), ModelError);
  EXPECT_THROW(b.add_unary(0, {std::nan(""), 1}), ModelError);
  EXPECT_THROW(b.add_pairwise(0, 1, {1, -infinity<double>(), 3, 4}), ModelError);
  EXPECT_THROW(b.add_constant(std::nan("")), ModelError);
  EXPECT_THROW(TableModelBuilder<double>({2, 0}), ModelError);
  b.add_pairwise(0, 1, {0, infinity<double>(), 1, 2});  // +inf is a valid cost
  const TableModel<double> m = std::move(b).build();
  EXPECT_TRUE(is_plus_infinity(energy(m, {0, 1})));
  EXPECT_EQ(energy(m, {1, 1}), 2);
  try {
    validate_labeling(m, {0, 2});
    FAIL();
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("label 2 of node 1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(validate_labeling(m, {0}), ModelError);
}

TEST(ParametricModels, FunctionsAndConversionsKeepEveryEnergy) {
  std::mt19937 rng(1);
  const Graph g = grid_graph(4, 3, Stencil::eight_connected());
  const UnaryTable<double> un = test::random_unaries(g.num_nodes(), 5, rng, 3);
  std::uniform_real_distribution<double> c(0, 3);
  std::vector<Potts<double>> pf;
  std::vector<TruncatedLinear<double>> tl;
  std::vector<TruncatedQuadratic<double>> tq;
  for (std::size_t e = 0; e < g.num_edges(); ++e) {
    pf.push_back({c(rng) - 1});
    tl.push_back({c(rng), 2});
    tq.push_back({c(rng), e % 2 ? infinity<double>() : 5.0});
  }
  const PottsModel<double> potts(un, g, pf, 0.5);
  const TruncatedLinearModel<double> lin(un, g, tl);
  const TruncatedQuadraticModel<double> quad(un, g, tq);
  EXPECT_EQ(tl[0](4, 1), tl[0].weight * 2);
  EXPECT_EQ(tq[1](4, 1), tq[1].weight * 9);
  EXPECT_EQ(tq[0](4, 1), tq[0].weight * 5);
  EXPECT_EQ(pf[0](3, 3), 0);
  const auto tp = to_table_model(potts);
  const auto tlin = to_table_model(lin);
  const auto tquad = to_table_model(quad);
  const auto back = as_potts(tp);
  ASSERT_TRUE(back.has_value());
  EXPECT_FALSE(as_potts(tlin).has_value());
  for (int i = 0; i < 200; ++i) {
    Labeling x(g.num_nodes());
    for (Label& l : x) l = std::uniform_int_distribution<Label>(0, 4)(rng);
    EXPECT_NEAR(energy(potts, x), energy(tp, x), 1e-12);
    EXPECT_NEAR(energy(potts, x), energy(*back, x), 1e-12);
    EXPECT_NEAR(energy(lin, x), energy(tlin, x), 1e-12);
    EXPECT_NEAR(energy(quad, x), energy(tquad, x), 1e-12);
  }
  EXPECT_THROW(TruncatedLinearModel<double>(un, g, TruncatedLinear<double>{-1, 2}), ModelError);
  EXPECT_THROW(PottsModel<double>(un, g, Potts<double>{infinity<double>()}), ModelError);
  EXPECT_THROW(PottsModel<double>(un, g, std::vector<Potts<double>>(3)), ModelError);
}

TEST(ParametricModels, AsPottsMovesAConstantDiagonalIntoTheConstant) {
  TableModelBuilder<double> b({3, 3});
  b.add_pairwise(0, 1, {2, 5, 5, 5, 2, 5, 5, 5, 2});
  const auto t = std::move(b).build();
  const auto p = as_potts(t);
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(p->constant(), 2);
  EXPECT_EQ(p->pairwise_function(0).weight, 3);
  for (Label a = 0; a < 3; ++a)
    for (Label c = 0; c < 3; ++c) EXPECT_EQ(energy(*p, {a, c}), energy(t, {a, c}));
}

TEST(ArrayModel, ViewsTheCallersArraysAndGivesTheOwningModelsEnergies) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> cost(-1.0, 1.0);
  const std::size_t w = 5, h = 4, n = w * h;
  const Label L = 3;
  const Graph g = grid_graph(w, h, Stencil::four_connected());
  std::vector<double> unaries(n * L), tables(g.num_edges() * L * L);
  for (double& x : unaries) x = cost(rng);
  for (double& x : tables) x = cost(rng);
  UnaryTable<double> owned(std::vector<Label>(n, L));
  for (std::size_t u = 0; u < n; ++u)
    for (Label l = 0; l < L; ++l) owned.set(static_cast<NodeId>(u), l, unaries[u * L + l]);
  std::vector<TableView<double>> views;
  TableModelBuilder<double> b(std::vector<Label>(n, L));
  for (std::size_t u = 0; u < n; ++u) b.add_unary(static_cast<NodeId>(u), unaries.data() + u * L, L);
  for (std::size_t e = 0; e < g.num_edges(); ++e) {
    views.push_back(TableView<double>{tables.data() + e * L * L, L, L});
    b.add_pairwise(g.edge(static_cast<EdgeId>(e)).u, g.edge(static_cast<EdgeId>(e)).v, tables.data() + e * L * L, L * L);
  }
  const ArrayModel<TableView<double>> viewed(UnaryArray<double>(unaries.data(), n, L), g, views);
  const TableModel<double> table = std::move(b).build();
  const ArrayModel<Potts<double>> potts(UnaryArray<double>(unaries.data(), n, L), g, Potts<double>{0.7});
  const PottsModel<double> owned_potts(owned, g, Potts<double>{0.7});
  EXPECT_EQ(viewed.unaries().row(3), unaries.data() + 3 * L);  // not copied
  EXPECT_EQ(viewed.pairwise_function(2).data, tables.data() + 2 * L * L);
  for (int trial = 0; trial < 50; ++trial) {
    Labeling x(n);
    for (Label& l : x) l = static_cast<Label>(rng() % L);
    EXPECT_EQ(energy(viewed, x), energy(table, x));
    EXPECT_EQ(energy(potts, x), energy(owned_potts, x));
  }
  // A table whose size does not fit its nodes, and a NaN unary, are refused with what is wrong.
  std::vector<TableView<double>> wrong = views;
  wrong[1].cols = 2;
  EXPECT_THROW(ArrayModel<TableView<double>>(UnaryArray<double>(unaries.data(), n, L), g, wrong), ModelError);
  unaries[4] = std::nan("");
  EXPECT_THROW(UnaryArray<double>(unaries.data(), n, L), ModelError);
}

TEST(FunctorModel, CompleteGraphCostsMatchMaterialisedTables) {
  std::mt19937 rng(2);
  const std::size_t n = 7;
  std::vector<double> pos(n);
  for (double& p : pos) p = std::uniform_real_distribution<double>(0, 1)(rng);
  std::size_t calls = 0;
  auto unary = [&](NodeId u, Label l) { return pos[u] * l; };
  auto pairwise = [&](NodeId u, NodeId v, Label a, Label b) {
    ++calls;
    EXPECT_LT(u, v);
    const double d = std::abs(pos[u] - pos[v]);
    return d > 0.8 ? infinity<double>() : std::abs(d - 0.1 * std::abs(double(a) - double(b)));
  };
  auto m = make_functor_model(CompleteGraph(n), std::vector<Label>(n, 3), unary, pairwise);
  static_assert(pairwise_kind_v<decltype(m)> == PairwiseKind::functor);
  EXPECT_EQ(m.num_edges(), n * (n - 1) / 2);
  const auto t = to_table_model(m);
  EXPECT_EQ(t.num_edges(), m.num_edges());
  for (int i = 0; i < 100; ++i) {
    Labeling x(n);
    for (Label& l : x) l = std::uniform_int_distribution<Label>(0, 2)(rng);
    const double a = energy(m, x), b = energy(t, x);
    if (is_plus_infinity(a)) {
      EXPECT_TRUE(is_plus_infinity(b));
    } else {
      EXPECT_NEAR(a, b, 1e-12);
    }
  }
  EXPECT_GT(calls, 0u);
  auto bad = make_functor_model(CompleteGraph(2), {2, 2}, unary,
                                [](NodeId, NodeId, Label, Label) { return std::nan(""); });
  EXPECT_THROW(energy(bad, {0, 0}), ModelError);
  EXPECT_THROW(make_functor_model(CompleteGraph(3), {2, 2}, unary, pairwise), ModelError);
}

TEST(RandomModels, GeneratorShapesAreWhatTheyClaim) {
  std::mt19937 rng(9);
  for (auto shape : {test::Shape::chain, test::Shape::tree, test::Shape::cycle, test::Shape::grid,
                     test::Shape::complete}) {
    test::RandomModelSpec spec;
    spec.shape = shape;
    spec.nodes = 9;
    const auto m = test::random_model(spec, rng);
    const std::size_t expected = shape == test::Shape::chain || shape == test::Shape::tree ? 8
                                 : shape == test::Shape::cycle                               ? 9
                                 : shape == test::Shape::grid                                ? 12
                                                                                                : 36;
    EXPECT_EQ(m.num_edges(), expected) << test::name(shape);
  }
}

namespace {
/// A pairwise functor with a whole-table fill, asymmetric in its labels, so that a transposed fill would show.
struct FillingPairwise {
  const std::vector<double>* pos;
  double operator()(NodeId u, NodeId v, Label a, Label b) const {
    return std::abs((*pos)[u] - (*pos)[v]) * (1 + a) + 0.5 * b;
  }
  void table(NodeId u, NodeId v, double* out) const {  // rows = labels of u, whichever of u, v is smaller
    for (Label a = 0; a < 3; ++a)
      for (Label b = 0; b < 3; ++b) out[a * 3 + b] = u < v ? (*this)(u, v, a, b) : (*this)(v, u, b, a);
  }
};
}  // namespace

TEST(FunctorModel, ToTableModelUsesTheWholeTableFillInEdgeOrder) {
  std::mt19937 rng(4);
  const std::size_t n = 9;
  std::vector<double> pos(n);
  for (double& p : pos) p = std::uniform_real_distribution<double>(0, 1)(rng);
  auto unary = [&](NodeId u, Label l) { return pos[u] - 0.3 * l; };
  const auto m = make_functor_model(grid_graph(3, 3, Stencil::eight_connected()), std::vector<Label>(n, 3), unary,
                                    FillingPairwise{&pos});
  const auto t = to_table_model(m);
  for (int i = 0; i < 200; ++i) {
    Labeling x(n);
    for (Label& l : x) l = std::uniform_int_distribution<Label>(0, 2)(rng);
    EXPECT_NEAR(energy(m, x), energy(t, x), 1e-12);
  }
}
