#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "gmopt/detail/exact_sum.hpp"
#include "gmopt/io/uai.hpp"
#include "gmopt/model/energy.hpp"
#include "gmopt/solvers/exhaustive.hpp"
#include "gmopt/solvers/icm.hpp"
#include "support/random_models.hpp"

using namespace gmopt;

namespace {
/// Plain enumeration calling energy() on every labelling: the oracle for the oracle.
std::pair<double, std::size_t> naive_optimum(const TableModel<double>& m) {
  Labeling x(m.num_nodes(), 0);
  double best = infinity<double>();
  std::size_t count = 0;
  for (;;) {
    const double e = energy(m, x);
    if (e < best) best = e;
    ++count;
    std::size_t k = 0;
    while (k < x.size() && ++x[k] == m.num_labels(static_cast<NodeId>(k))) x[k++] = 0;
    if (k == x.size()) break;
  }
  return {best, count};
}
}  // namespace

// Small models written in the UAI format by the test, optimum worked out by hand.
TEST(Exhaustive, HandCheckedOptimaOfUaiFiles) {
  const auto dir = std::filesystem::temp_directory_path();
  {
    // A frustrated triangle of binary variables in the log domain: every edge pays 1 unless its ends differ;
    // node 0 pays 0.25 for label 1. Two labels on three nodes leave at least one equal pair, so the optimum is 1,
    // reached with x0 = 0 and exactly one equal pair: (0,0,1), (0,1,0), (0,1,1).
    const std::string path = (dir / "gmopt_triangle.LG").string();
    write_text_file(path,
                    "MARKOV\n3\n2 2 2\n4\n1 0\n2 0 1\n2 1 2\n2 0 2\n"
                    "2\n0 -0.25\n4\n-1 0 0 -1\n4\n-1 0 0 -1\n4\n-1 0 0 -1\n");
    const auto r = exhaustive_search(read_uai(path));
    EXPECT_EQ(r.status, SolverStatus::optimal);
    EXPECT_DOUBLE_EQ(r.energy, 1.0);
    EXPECT_EQ(r.labeling[0], 0u);
    EXPECT_EQ(all_optima(read_uai(path)).size(), 3u);
  }
  {
    // A 3-label chain with a hard constraint: x1 may not equal x0 (potential 0). Unaries prefer x0 = x1 = 2,
    // so the optimum takes x0 = 2 and the second-best x1 = 1.
    const std::string path = (dir / "gmopt_chain.uai").string();
    write_text_file(path,
                    "MARKOV\n2\n3 3\n3\n1 0\n1 1\n2 0 1\n"
                    "3\n1 1 4\n3\n1 2 4\n9\n0 1 1 1 0 1 1 1 0\n");
    const auto r = exhaustive_search(read_uai(path));
    EXPECT_EQ(r.labeling, (Labeling{2, 1}));
    EXPECT_NEAR(r.energy, -std::log(4.0) - std::log(2.0), 1e-12);
  }
  {
    // All labellings forbidden.
    const std::string path = (dir / "gmopt_infeasible.uai").string();
    write_text_file(path, "MARKOV\n2\n2 2\n1\n2 0 1\n4\n0 0 0 0\n");
    const auto r = exhaustive_search(read_uai(path));
    EXPECT_EQ(r.status, SolverStatus::infeasible);
    EXPECT_TRUE(is_plus_infinity(r.energy));
    EXPECT_TRUE(all_optima(read_uai(path)).empty());
  }
}

TEST(Exhaustive, AgreesWithNaiveEnumerationOnRandomModels) {
  std::mt19937 rng(42);
  int cases = 0;
  for (int shape = 0; shape < 6; ++shape) {
    for (int trial = 0; trial < 25; ++trial, ++cases) {
      test::RandomModelSpec spec;
      spec.shape = static_cast<test::Shape>(shape);
      spec.costs = static_cast<test::Costs>(trial % 5);
      spec.nodes = 1 + static_cast<std::size_t>(trial % 7);
      spec.max_labels = 3;
      spec.min_labels = 1;
      spec.infinite_fraction = trial % 3 == 0 ? 0.3 : 0.0;
      const auto m = test::random_model(spec, rng);
      const auto r = exhaustive_search(m);
      const auto [best, count] = naive_optimum(m);
      EXPECT_EQ(r.iterations, count);
      if (is_plus_infinity(best)) {
        EXPECT_EQ(r.status, SolverStatus::infeasible);
      } else {
        EXPECT_NEAR(r.energy, best, 1e-9) << test::name(spec.shape) << " trial " << trial;
        EXPECT_EQ(r.energy, energy(m, r.labeling));
      }
    }
  }
  EXPECT_EQ(cases, 150);
}

TEST(ExactSum, AddsAndRemovesAnyFiniteValuesWithoutLosingTheSmallOnes) {
  {
    detail::ExactSum<double> s;
    s.add(1e20);
    s.add(0.3);
    s.add(1e20, -1);
    EXPECT_EQ(s.value(), 0.3);  // a long double sum gives 0
    s.add(-0.5);
    EXPECT_EQ(s.value(), 0.3 - 0.5);
  }
  {
    // Values of every magnitude, subnormal to near the largest double, each added and later removed in another
    // order, around a few small dyadic values whose exact sum is known: the sum ends at that value exactly, and
    // meanwhile compares exactly with a copy taken before a tiny value was added.
    std::mt19937 rng(7);
    std::uniform_int_distribution<int> exponent(-1074, 1000);
    std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
    for (int trial = 0; trial < 200; ++trial) {
      detail::ExactSum<double> s;
      std::vector<double> big(40);
      for (double& v : big) v = std::ldexp(mantissa(rng), exponent(rng));
      for (double v : big) s.add(v);
      s.add(0.25);
      s.add(-1.0 / 1024);
      const detail::ExactSum<double> before = s;
      s.add(std::ldexp(1.0, -1074));  // the smallest subnormal
      EXPECT_EQ(s.compare(before), 1);
      EXPECT_EQ(before.compare(s), -1);
      s.add(std::ldexp(1.0, -1074), -1);
      EXPECT_EQ(s.compare(before), 0);
      std::shuffle(big.begin(), big.end(), rng);
      for (double v : big) s.add(v, -1);
      EXPECT_EQ(s.value(), 0.25 - 1.0 / 1024) << "trial " << trial;
    }
  }
  {
    detail::ExactSum<double> s;
    s.add(infinity<double>());
    s.add(2.0);
    EXPECT_TRUE(is_plus_infinity(s.value()));
    s.add(infinity<double>(), -1);
    EXPECT_EQ(s.value(), 2.0);
    detail::ExactSum<float> f;
    f.add(1e30f);
    f.add(1.5f);
    f.add(1e30f, -1);
    EXPECT_EQ(f.value(), 1.5f);
  }
}

// Hard constraints written as huge finite costs, as users often write them: the optimum where one avoids them all
// must be the one with +inf in their place. Reference and naive enumeration both rest on exact sums.
TEST(Exhaustive, HardConstraintsAsHugeFiniteCostsGiveTheOptimumOfInfiniteOnes) {
  // The chain of issue 21 in energy form: node 0 may not take label 1 (1e20); the optimum is 0.3 at x = (0, 1, 0, 1).
  {
    TableModelBuilder<double> b({2, 2, 2, 2});
    b.add_unary(0, {0, 1e20});
    b.add_unary(1, {0, 0.5});
    b.add_unary(2, {-0.3, 0});
    b.add_unary(3, {0, 0.25});
    for (NodeId u = 0; u < 3; ++u) b.add_pairwise(u, u + 1, {0, 1, 1, 0});
    const auto m = std::move(b).build();
    const auto r = exhaustive_search(m);
    EXPECT_EQ(r.status, SolverStatus::optimal);
    EXPECT_DOUBLE_EQ(r.energy, naive_optimum(m).first);
    EXPECT_EQ(r.labeling[0], 0u);
  }
  std::mt19937 rng(2021);
  int wrong = 0, feasible = 0;
  for (int trial = 0; trial < 300; ++trial) {
    auto spec = test::mixed_trial_spec(trial, 2, 6);
    spec.infinite_fraction = 0.25;
    const std::mt19937 state = rng;
    const auto with_inf = test::random_model(spec, rng);
    const auto inf_opt = exhaustive_search(with_inf);
    if (inf_opt.status != SolverStatus::optimal) continue;
    ++feasible;
    for (const double huge : {1e20, 1e9}) {
      auto same = state;  // the same model, the hard constraints written as `huge`
      spec.hard_cost = huge;
      const auto with_huge = test::random_model(spec, same);
      spec.hard_cost = infinity<double>();
      const auto r = exhaustive_search(with_huge);
      // Its optimum avoids every huge cost (one is larger than any sum of the others), so it is feasible with +inf.
      const double e = energy(with_inf, r.labeling);
      if (e != inf_opt.energy) ++wrong;
      EXPECT_EQ(e, inf_opt.energy) << "trial " << trial << ", hard constraints as " << huge;
      EXPECT_EQ(r.energy, naive_optimum(with_huge).first) << "trial " << trial;
    }
  }
  EXPECT_GT(feasible, 150);
  EXPECT_EQ(wrong, 0);
}

TEST(Exhaustive, RefusesLargeStateSpacesBeforeWork) {
  test::RandomModelSpec spec;
  spec.nodes = 40;
  spec.min_labels = spec.max_labels = 2;
  std::mt19937 rng(1);
  const auto m = test::random_model(spec, rng);
  EXPECT_THROW(exhaustive_search(m), ModelError);
  ExhaustiveParams p;
  p.max_states = 1000;
  spec.nodes = 10;
  EXPECT_THROW(exhaustive_search(test::random_model(spec, rng), p), ModelError);
}

TEST(Icm, ReachesALocalOptimumWithExactEnergy) {
  std::mt19937 rng(8);
  for (int trial = 0; trial < 100; ++trial) {
    const auto m = test::random_model(test::mixed_trial_spec(trial, 3, 9, 4), rng);
    const auto r = icm(m);
    const double opt = exhaustive_search(m).energy;
    // The feasibility repair proves a model without a finite labelling infeasible.
    ASSERT_EQ(r.status, is_plus_infinity(opt) ? SolverStatus::infeasible : SolverStatus::converged);
    EXPECT_FALSE(r.has_lower_bound);
    EXPECT_EQ(r.energy, energy(m, r.labeling));
    EXPECT_GE(r.energy, opt - 1e-9);
    // No single-node move lowers the energy.
    if (!is_plus_infinity(r.energy)) {
      for (std::size_t u = 0; u < m.num_nodes(); ++u) {
        Labeling y = r.labeling;
        for (Label l = 0; l < m.num_labels(static_cast<NodeId>(u)); ++l) {
          y[u] = l;
          EXPECT_GE(energy(m, y), r.energy - 1e-9) << "trial " << trial << " node " << u;
        }
      }
    }
  }
  // A given start is validated and used.
  test::RandomModelSpec spec;
  const auto m = test::random_model(spec, rng);
  IcmParams p;
  p.initial = Labeling(m.num_nodes() + 1, 0);
  EXPECT_THROW(icm(m, p), ModelError);
  p.initial = Labeling(m.num_nodes(), 0);
  p.max_iterations = 0;
  const auto r = icm(m, p);
  EXPECT_EQ(r.labeling, p.initial);
  EXPECT_EQ(r.status, SolverStatus::iteration_limit);
}
