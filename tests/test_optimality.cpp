// Induced submodels, the normal form, Proposition 1 and its corollary, candidate sets, and the subproblem driver on
// pose-like fully connected models, all checked by exhaustive search.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <random>
#include <set>
#include <vector>

#include "gmopt/graph/complete_graph.hpp"
#include "gmopt/model/convert.hpp"
#include "gmopt/model/energy.hpp"
#include "gmopt/model/functor_model.hpp"
#include "gmopt/model/induced_submodel.hpp"
#include "gmopt/optimality/candidate_sets.hpp"
#include "gmopt/optimality/normal_form.hpp"
#include "gmopt/optimality/subproblem_qpbo.hpp"
#include "gmopt/solvers/exhaustive.hpp"
#include "gmopt/solvers/qpbo.hpp"
#include "support/persistency.hpp"
#include "support/random_models.hpp"

using namespace gmopt;

namespace {

using test::partially_optimal;

Labeling random_labeling(const TableModel<double>& m, std::mt19937& rng) {
  Labeling x(m.num_nodes());
  for (std::size_t u = 0; u < x.size(); ++u)
    x[u] = std::uniform_int_distribution<Label>(0, m.num_labels(static_cast<NodeId>(u)) - 1)(rng);
  return x;
}

/// A random binary model in normal form: theta(1,1) random (sometimes +inf), zero elsewhere.
TableModel<double> random_normal_form(std::size_t n, std::mt19937& rng, bool complete) {
  TableModelBuilder<double> b(std::vector<Label>(n, 2));
  std::uniform_real_distribution<double> c(-2, 2), unit(0, 1);
  for (NodeId u = 0; u < n; ++u) b.add_unary(u, {c(rng), c(rng)});
  for (NodeId u = 0; u < n; ++u)
    for (NodeId v = u + 1; v < n; ++v)
      if (complete || unit(rng) < 0.4) b.add_pairwise(u, v, {0, 0, 0, unit(rng) < 0.2 ? infinity<double>() : c(rng)});
  return std::move(b).build();
}

}  // namespace

TEST(InducedSubmodel, CostsGraphAndMapsMatchTheParent) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 40; ++trial) {
    test::RandomModelSpec spec;
    spec.shape = static_cast<test::Shape>(trial % 6);
    spec.nodes = 6 + static_cast<std::size_t>(trial % 5);
    const auto m = test::random_model(spec, rng);
    std::vector<NodeId> subset;
    for (NodeId u = 0; u < m.num_nodes(); ++u)
      if (std::bernoulli_distribution(0.6)(rng)) subset.push_back(u);
    std::shuffle(subset.begin(), subset.end(), rng);
    const InducedSubmodel<TableModel<double>> sub(m, subset);
    ASSERT_EQ(sub.num_nodes(), subset.size());
    std::size_t inside = 0;
    for (const Edge& e : m.graph().edges())
      if (sub.sub_node(e.u) != kInvalidNode && sub.sub_node(e.v) != kInvalidNode) ++inside;
    EXPECT_EQ(sub.num_edges(), inside);
    for (NodeId u = 0; u < sub.num_nodes(); ++u) {
      EXPECT_EQ(sub.sub_node(sub.full_node(u)), u);
      if (u > 0) {
        EXPECT_LT(sub.full_node(u - 1), sub.full_node(u));
      }
    }
    // Energy of a submodel labelling = energy of the parent terms among the subset (compact copy agrees too).
    const auto copy = to_table_model(sub);
    for (int i = 0; i < 10; ++i) {
      Labeling x(sub.num_nodes());
      for (NodeId u = 0; u < x.size(); ++u)
        x[u] = std::uniform_int_distribution<Label>(0, sub.num_labels(u) - 1)(rng);
      long double e = m.constant();
      for (NodeId u = 0; u < x.size(); ++u) e += m.unary(sub.full_node(u), x[u]);
      for (const Edge& ed : m.graph().edges()) {
        const NodeId a = sub.sub_node(ed.u), c = sub.sub_node(ed.v);
        if (a != kInvalidNode && c != kInvalidNode) e += m.pairwise(m.graph().find_edge(ed.u, ed.v), x[a], x[c]);
      }
      const double expected = static_cast<double>(e);
      const double got = energy(sub, x), copied = energy(copy, x);
      if (std::isinf(expected)) {
        EXPECT_TRUE(std::isinf(got) && std::isinf(copied));
      } else {
        EXPECT_NEAR(got, expected, 1e-9);
        EXPECT_NEAR(copied, expected, 1e-9);
      }
      const Labeling full = sub.lift(x);
      for (NodeId v = 0; v < m.num_nodes(); ++v)
        EXPECT_EQ(full[v], sub.sub_node(v) == kInvalidNode ? 0u : x[sub.sub_node(v)]);
    }
  }
  const auto m = test::random_model(test::RandomModelSpec{}, rng);
  EXPECT_THROW(InducedSubmodel<TableModel<double>>(m, {0, 0}), ModelError);
  EXPECT_THROW(InducedSubmodel<TableModel<double>>(m, {100}), ModelError);
}

TEST(InducedSubmodel, OfACompleteFunctorModelIsComplete) {
  auto unary = [](NodeId u, Label l) { return 0.1 * u * l; };
  auto pairwise = [](NodeId u, NodeId v, Label a, Label b) { return double(u + 2 * v) * (a + b); };
  const auto m = make_functor_model(CompleteGraph(9), std::vector<Label>(9, 2), unary, pairwise);
  const InducedSubmodel<decltype(m)> sub(m, {7, 2, 5});
  static_assert(std::is_same_v<decltype(sub)::graph_type, CompleteGraph>);
  EXPECT_EQ(sub.num_edges(), 3u);
  // Submodel nodes 0, 1, 2 are parent nodes 2, 5, 7.
  EXPECT_EQ(sub.pairwise_between(0, 2, 1, 1), pairwise(2, 7, 1, 1));
  EXPECT_EQ(sub.pairwise(sub.graph().edge_id(1, 2), 1, 0), pairwise(5, 7, 1, 0));
  const PartialLabeling lifted = sub.lift(PartialLabeling{PartialLabel::one, PartialLabel::unlabeled, PartialLabel::zero});
  EXPECT_EQ(lifted[2], PartialLabel::one);
  EXPECT_EQ(lifted[5], PartialLabel::unlabeled);
  EXPECT_EQ(lifted[0], PartialLabel::zero);  // outside the subset: labelled 0
}

TEST(NormalForm, KeepsEveryEnergyAndIsRecognised) {
  std::mt19937 rng(2);
  for (int trial = 0; trial < 60; ++trial) {
    test::RandomModelSpec spec = test::binary_trial_spec(trial, 2, 7);
    const auto m = test::random_model(spec, rng);
    if (m.num_edges() > 0) {
      EXPECT_FALSE(is_normal_form(m)) << "trial " << trial;  // random tables are not normal
    }
    const NormalFormView<TableModel<double>> nf(m);
    EXPECT_TRUE(is_normal_form(nf));
    const auto copy = to_table_model(nf);
    EXPECT_TRUE(is_normal_form(copy));
    for (int i = 0; i < 20; ++i) {
      const Labeling x = random_labeling(m, rng);
      EXPECT_NEAR(energy(nf, x), energy(m, x), 1e-9) << "trial " << trial;
      EXPECT_NEAR(energy(copy, x), energy(m, x), 1e-9);
    }
  }
  TableModelBuilder<double> b({2, 2});
  b.add_pairwise(0, 1, {1, infinity<double>(), 0, 0});
  const auto bad = std::move(b).build();
  EXPECT_THROW(NormalFormView<TableModel<double>>{bad}, ModelError);
  TableModelBuilder<double> c({2, 2});
  c.add_pairwise(0, 1, {1, 2, 3, infinity<double>()});
  const auto ok = std::move(c).build();
  const NormalFormView<TableModel<double>> nf(ok);
  EXPECT_TRUE(is_plus_infinity(nf.pairwise(0, 1, 1)));
  EXPECT_NEAR(energy(nf, {1, 0}), 3, 1e-12);
}

// Proposition 1: for V' containing the inliers of an optimum, the lifted optimum of the induced submodel is optimal;
// the corollary: a partial optimal labelling of the submodel (QPBO's) lifts to a partial optimal one of the model.
TEST(Proposition1, LiftedSubmodelOptimaAndQpboLabellingsAreOptimalForTheWholeModel) {
  std::mt19937 rng(3);
  int checked = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const std::size_t n = 3 + static_cast<std::size_t>(trial % 10);
    const auto m = random_normal_form(n, rng, trial % 2 == 0);
    ASSERT_TRUE(is_normal_form(m));
    const auto optima = all_optima(m);
    if (optima.empty()) continue;
    const double opt = exhaustive_search(m).energy;
    const Labeling& best = optima[std::uniform_int_distribution<std::size_t>(0, optima.size() - 1)(rng)];
    std::vector<NodeId> subset;
    for (NodeId u = 0; u < n; ++u)
      if (best[u] == 1 || std::bernoulli_distribution(0.3)(rng)) subset.push_back(u);
    const InducedSubmodel<TableModel<double>> sub(m, subset);
    const auto sub_opt = exhaustive_search(sub);
    EXPECT_NEAR(energy(m, sub.lift(sub_opt.labeling)), opt, 1e-9) << "trial " << trial;
    const auto q = qpbo(sub);
    EXPECT_TRUE(partially_optimal(optima, sub.lift(q.partial))) << "trial " << trial;
    ++checked;
  }
  EXPECT_GT(checked, 350);
}

TEST(CandidateSets, FollowThePaperAndTheGuaranteedRule) {
  // Nodes on a line at these positions; compatible when at most 2 apart.
  const std::vector<double> x = {0, 1, 2, 2.5, 3, 3.5, 10, 11, 12, 4.5};
  auto near = [&](NodeId u, NodeId v) { return std::abs(x[u] - x[v]) <= 2; };
  const std::vector<std::vector<NodeId>> comps = {{0, 1, 2}, {3, 4}, {5, 9, 3}, {6, 7, 8}};
  // {3, 4} has 2 nodes: dropped. Kept: A = {0,1,2}, B = {5,9,3} (overlapping ids are the caller's business),
  // C = {6,7,8}.
  const auto paper = candidate_sets(comps, near, CandidateRule::paper);
  ASSERT_EQ(paper.size(), 3u);
  EXPECT_EQ(paper[0].nodes, (std::vector<NodeId>{0, 1, 2}));  // B has 9 (at 4.5), too far from 0
  EXPECT_EQ(paper[1].nodes, (std::vector<NodeId>{5, 9, 3}));
  EXPECT_EQ(paper[2].nodes, (std::vector<NodeId>{6, 7, 8}));
  const auto guaranteed = candidate_sets(comps, near, CandidateRule::guaranteed);
  EXPECT_EQ(guaranteed[0].nodes, (std::vector<NodeId>{0, 1, 2, 5, 3}));  // 5 and 3 are near 2; 9 near none
  EXPECT_EQ(guaranteed[0].components, (std::vector<std::size_t>{0, 1}));
  EXPECT_EQ(candidate_sets(comps, near, CandidateRule::paper, 2).size(), 4u);
}

// The driver on models shaped like the pose CRF's stage two: points on a line-ish cloud in 3D, an object coordinate
// per node (inliers consistent with a rigid placement, outliers random), theta(1,1) = beta | |c_u - c_v| - |x_u - x_v| |
// within the diameter D and +inf beyond, theta(0, .) = theta(., 0) = 0 (gamma = 0: the normal form), unaries
// (1 - p) alpha for inlier and p alpha for outlier.
TEST(SubproblemDriver, SomeLiftedQpboLabellingIsPartiallyOptimalOnPoseLikeModels) {
  std::mt19937 rng(4);
  int models = 0, with_ones = 0;
  for (int trial = 0; trial < 120; ++trial) {
    const std::size_t n = 8 + static_cast<std::size_t>(trial % 9);  // up to 16 nodes
    std::vector<std::array<double, 3>> scene(n), coord(n);
    std::vector<double> p(n);
    std::uniform_real_distribution<double> spread(0, 3), jitter(-0.05, 0.05), unit(0, 1);
    for (std::size_t u = 0; u < n; ++u) {
      scene[u] = {spread(rng), spread(rng) * 0.3, spread(rng) * 0.3};
      const bool inlier = unit(rng) < 0.5;
      // Inliers: object coordinate = scene point shifted (a rigid translation), outliers: random.
      coord[u] = inlier ? std::array<double, 3>{scene[u][0] - 1 + jitter(rng), scene[u][1] + jitter(rng), scene[u][2]}
                        : std::array<double, 3>{spread(rng), spread(rng), spread(rng)};
      p[u] = inlier ? 0.6 + 0.4 * unit(rng) : 0.8 * unit(rng);
    }
    auto dist = [](const std::array<double, 3>& a, const std::array<double, 3>& b) {
      return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
    };
    const double D = 1.5, alpha = 0.2, beta = 2.0;
    auto unary = [&](NodeId u, Label l) { return l == 1 ? (1 - p[u]) * alpha : p[u] * alpha; };
    auto pairwise = [&](NodeId u, NodeId v, Label a, Label b) {
      if (a == 0 || b == 0) return 0.0;
      const double d = dist(scene[u], scene[v]);
      return d > D ? infinity<double>() : beta * std::abs(dist(coord[u], coord[v]) - d);
    };
    const auto m = make_functor_model(CompleteGraph(n), std::vector<Label>(n, 2), unary, pairwise);
    ASSERT_TRUE(is_normal_form(m));
    // Components as a first stage would give them: spatially coherent groups of 3 to 5 nodes along x.
    std::vector<NodeId> by_x(n);
    std::iota(by_x.begin(), by_x.end(), NodeId{0});
    std::sort(by_x.begin(), by_x.end(), [&](NodeId a, NodeId b) { return scene[a][0] < scene[b][0]; });
    std::vector<std::vector<NodeId>> comps;
    for (std::size_t i = 0; i < n;) {
      const std::size_t size = std::min<std::size_t>(n - i, 3 + rng() % 3);
      comps.emplace_back(by_x.begin() + static_cast<std::ptrdiff_t>(i), by_x.begin() + static_cast<std::ptrdiff_t>(i + size));
      i += size;
    }
    auto compatible = [&](NodeId u, NodeId v) { return dist(scene[u], scene[v]) <= D; };
    // The model is over the kept components' nodes: put a small tail component back into the previous one.
    if (comps.size() > 1 && comps.back().size() < 3) {
      comps[comps.size() - 2].insert(comps[comps.size() - 2].end(), comps.back().begin(), comps.back().end());
      comps.pop_back();
    }
    const auto optima = all_optima(m);
    ASSERT_FALSE(optima.empty());  // all zero is always finite
    const auto sets = candidate_sets(comps, compatible, CandidateRule::guaranteed);
    const auto results = solve_candidate_submodels(m, sets);
    ASSERT_EQ(results.size(), sets.size());
    bool any = false;
    for (const auto& r : results) {
      ASSERT_EQ(r.partial.size(), n);
      if (partially_optimal(optima, r.partial)) any = true;
    }
    EXPECT_TRUE(any) << "trial " << trial;
    // Proposition 1 for any rule: a candidate that contains the inliers of an optimum gives a partial optimum.
    for (const auto& rule : {CandidateRule::paper, CandidateRule::guaranteed}) {
      const auto cs = candidate_sets(comps, compatible, rule);
      const auto rs = solve_candidate_submodels(m, cs);
      for (std::size_t c = 0; c < cs.size(); ++c) {
        const std::set<NodeId> in(cs[c].nodes.begin(), cs[c].nodes.end());
        for (const Labeling& x : optima) {
          bool contains = true;
          for (NodeId u = 0; u < n; ++u)
            if (x[u] == 1 && !in.count(u)) contains = false;
          if (contains) {
            EXPECT_TRUE(partially_optimal(optima, rs[c].partial)) << "trial " << trial << " candidate " << c;
            break;
          }
        }
      }
    }
    ++models;
    if (std::any_of(optima[0].begin(), optima[0].end(), [](Label l) { return l == 1; })) ++with_ones;
  }
  EXPECT_EQ(models, 120);
  EXPECT_GT(with_ones, 50);  // the models are not trivially all-outlier
}

TEST(SubproblemDriver, RejectsModelsNotInNormalForm) {
  std::mt19937 rng(5);
  test::RandomModelSpec spec;
  spec.min_labels = spec.max_labels = 2;
  const auto m = test::random_model(spec, rng);
  EXPECT_THROW(solve_candidate_submodels(m, {}), ModelError);
}
