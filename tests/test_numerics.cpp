// Honest numbers: bounds that stay bounds when hard constraints are written as huge finite costs, the
// precision_limited flag, and the feasibility repair, each against the exact optimum.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "gmopt/gmopt.hpp"
#include "support/persistency.hpp"
#include "support/random_models.hpp"

namespace gmopt {
namespace {

/// The chain of issue 21 in energy form: node 0 may not take label 1 (1e20); the optimum is 0.3.
TableModel<double> huge_cost_chain(double hard) {
  TableModelBuilder<double> b({2, 2, 2, 2});
  b.add_unary(0, {0, hard});
  b.add_unary(1, {0, 0.5});
  b.add_unary(2, {0.3, 0});
  b.add_unary(3, {0, 0.25});
  for (NodeId u = 0; u < 3; ++u) b.add_pairwise(u, u + 1, {0, 1, 1, 0});
  return std::move(b).build();
}

TEST(Numerics, TheChainWithAHugeCostKeepsItsBoundsBelowTheOptimumAndSaysSo) {
  const auto m = huge_cost_chain(1e20);
  const double opt = exhaustive_search(m).energy;
  ASSERT_DOUBLE_EQ(opt, 0.3);
  for (const auto& r : {SolverResult<double>(trws(m)), SolverResult<double>(qpbo(m))}) {
    EXPECT_LE(r.lower_bound, opt);
    EXPECT_TRUE(r.precision_limited);
    EXPECT_GT(r.bound_margin, 1e3);  // 16 eps * 1e20 and more
    EXPECT_EQ(r.energy, energy(m, r.labeling));
    if (r.status == SolverStatus::optimal) {
      EXPECT_EQ(r.energy, opt);
    }
  }
  // The same chain with +inf: exact bounds, no flag, both prove the optimum.
  const auto mi = huge_cost_chain(infinity<double>());
  for (const auto& r : {SolverResult<double>(trws(mi)), SolverResult<double>(qpbo(mi))}) {
    EXPECT_FALSE(r.precision_limited);
    EXPECT_LT(r.bound_margin, 1e-12);
    EXPECT_EQ(r.status, SolverStatus::optimal);
    EXPECT_DOUBLE_EQ(r.energy, 0.3);
  }
}

TEST(Numerics, BoundsStayBoundsWithHardConstraintsAsHugeFiniteCosts) {
  std::mt19937 rng(300);
  int limited = 0, binary_runs = 0;
  for (int trial = 0; trial < 300; ++trial) {
    auto spec = test::mixed_trial_spec(trial, 3, 6);
    spec.infinite_fraction = 0.2;
    spec.hard_cost = trial % 2 ? 1e20 : 1e9;
    if (trial % 3 == 0) spec.min_labels = spec.max_labels = 2;
    const auto m = test::random_model(spec, rng);
    const double opt = exhaustive_search(m).energy;
    const auto t = trws(m);
    EXPECT_LE(t.lower_bound, opt) << "trial " << trial;
    const auto tf = trws<float>(m);
    EXPECT_LE(tf.lower_bound, opt) << "trial " << trial;
    limited += t.precision_limited;
    if (m.max_labels() != 2) continue;
    ++binary_runs;
    const auto q = qpbo(m);
    EXPECT_LE(q.lower_bound, opt) << "trial " << trial;
    if (!q.precision_limited && std::isfinite(opt)) {
      EXPECT_TRUE(test::partially_optimal(all_optima(m), q.partial)) << "trial " << trial;
    }
  }
  EXPECT_GT(binary_runs, 80);
  EXPECT_GT(limited, 30);  // 1e20 beside costs of about 1 is beyond a double
}

TEST(Numerics, OrdinaryModelsAreNotPrecisionLimited) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 200; ++trial) {
    auto spec = test::mixed_trial_spec(trial, 3, 7);
    if (trial % 2) spec.min_labels = spec.max_labels = 2;
    const auto m = test::random_model(spec, rng);
    const auto t = trws(m);
    EXPECT_FALSE(t.precision_limited) << "trial " << trial;
    EXPECT_LT(t.bound_margin, 1e-11);
    if (m.max_labels() == 2) {
      EXPECT_FALSE(qpbo(m).precision_limited) << "trial " << trial;
    }
  }
}

TEST(Numerics, CostsWhoseSumOverflowsADoubleAreAClearError) {
  TableModelBuilder<double> b({2, 2});
  b.add_unary(0, {0, 1e308});
  b.add_unary(1, {1e308, 0});
  b.add_pairwise(0, 1, {0, 1e308, 1e308, 0});
  const auto m = std::move(b).build();
  try {
    (void)qpbo(m);
    FAIL() << "no error";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("more than a double holds"), std::string::npos) << e.what();
  }
}

// --- feasibility repair -------------------------------------------------------------------------------------------

TEST(Feasibility, RepairFindsAFiniteLabellingExactlyWhenOneExists) {
  std::mt19937 rng(21);
  int finite = 0, infeasible = 0;
  for (int trial = 0; trial < 600; ++trial) {
    auto spec = test::mixed_trial_spec(trial, 3, 7, 4);
    spec.infinite_fraction = 0.3 + 0.1 * (trial % 4);
    const auto m = test::random_model(spec, rng);
    const double opt = exhaustive_search(m).energy;
    Labeling x(m.num_nodes());
    for (std::size_t u = 0; u < x.size(); ++u)
      x[u] = std::uniform_int_distribution<Label>(0, m.num_labels(static_cast<NodeId>(u)) - 1)(rng);
    const Feasibility f = repair_feasibility(m, x);
    ASSERT_NE(f, Feasibility::unknown) << "trial " << trial;
    EXPECT_EQ(f == Feasibility::finite, std::isfinite(opt)) << "trial " << trial;
    if (f == Feasibility::finite) {
      EXPECT_TRUE(std::isfinite(energy(m, x))) << "trial " << trial;
      ++finite;
    } else {
      ++infeasible;
    }
  }
  EXPECT_GT(finite, 120);
  EXPECT_GT(infeasible, 120);
}

TEST(Feasibility, FixedNodesKeepTheirLabels) {
  // A chain 0 - 1 - 2 where x_1 = x_0 and x_2 = x_1 are required: fixing node 0 to 1 forces all to 1.
  TableModelBuilder<double> b({2, 2, 2});
  const double inf = infinity<double>();
  b.add_unary(2, {0, 5});
  b.add_pairwise(0, 1, {0, inf, inf, 0});
  b.add_pairwise(1, 2, {0, inf, inf, 0});
  const auto m = std::move(b).build();
  Labeling x{1, 0, 0};
  EXPECT_EQ(repair_feasibility(m, x, {1, 0, 0}), Feasibility::finite);
  EXPECT_EQ(x, (Labeling{1, 1, 1}));
  // Fixing nodes 0 and 2 apart leaves nothing finite.
  Labeling y{1, 0, 0};
  EXPECT_EQ(repair_feasibility(m, y, {1, 0, 1}), Feasibility::infeasible);
  // Without fixed nodes the repair also polishes: all zeros avoids node 2's cost.
  Labeling z{1, 0, 0};
  EXPECT_EQ(repair_feasibility(m, z), Feasibility::finite);
  EXPECT_EQ(energy(m, z), 0.0);
}

TEST(Feasibility, SolversNeverEndOnInfinityWhenAFiniteLabellingExists) {
  std::mt19937 rng(400);
  int feasible = 0, repaired = 0;
  for (int trial = 0; trial < 400; ++trial) {
    auto spec = test::mixed_trial_spec(trial, 3, 7);
    spec.infinite_fraction = 0.25;
    if (trial % 2) spec.min_labels = spec.max_labels = 2;
    const auto m = test::random_model(spec, rng);
    const double opt = exhaustive_search(m).energy;
    if (!std::isfinite(opt)) {
      EXPECT_EQ(icm(m).status, SolverStatus::infeasible) << "trial " << trial;
      continue;
    }
    ++feasible;
    const auto t = trws(m);
    const auto i = icm(m);
    EXPECT_TRUE(std::isfinite(t.energy)) << "trial " << trial;
    EXPECT_TRUE(std::isfinite(i.energy)) << "trial " << trial;
    repaired += t.repaired + i.repaired;
    if (m.max_labels() == 2) {
      const auto q = qpbo(m);
      EXPECT_TRUE(std::isfinite(q.energy)) << "trial " << trial;
      EXPECT_TRUE(test::partially_optimal(all_optima(m), q.partial)) << "trial " << trial;  // the repair keeps them
      repaired += q.repaired;
    }
  }
  EXPECT_GT(feasible, 150);
  EXPECT_GT(repaired, 5);  // the solvers alone end on +inf in these
}

TEST(Feasibility, TheSearchBudgetEndsInUnknownNotInAWrongProof) {
  // A 4-cycle of "different labels" with 2 labels per node is feasible (alternate); a 5-cycle is not. With no
  // search steps the repair cannot decide either, and says so.
  for (std::size_t n : {4u, 5u}) {
    TableModelBuilder<double> b(std::vector<Label>(n, 2));
    const double inf = infinity<double>();
    for (std::size_t u = 0; u < n; ++u)
      b.add_pairwise(static_cast<NodeId>(std::min(u, (u + 1) % n)), static_cast<NodeId>(std::max(u, (u + 1) % n)),
                     {inf, 0, 0, inf});
    const auto m = std::move(b).build();
    Labeling x(n, 0);
    FeasibilityParams p;
    p.max_sweeps = 0;
    p.max_search_steps = 0;
    EXPECT_EQ(repair_feasibility(m, x, {}, p), Feasibility::unknown);
    p.max_search_steps = 1000;
    Labeling y(n, 0);
    EXPECT_EQ(repair_feasibility(m, y, {}, p), n == 4 ? Feasibility::finite : Feasibility::infeasible);
    const auto r = icm(m);
    EXPECT_EQ(r.status, n == 4 ? SolverStatus::converged : SolverStatus::infeasible);
  }
}

}  // namespace
}  // namespace gmopt
