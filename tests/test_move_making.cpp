// Alpha-expansion, alpha-beta swap and fusion moves against exhaustive search on random small models.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "gmopt/gmopt.hpp"
#include "support/random_models.hpp"

namespace gmopt {
namespace {

using test::Costs;

/// E(x) minus the constant and every node's smallest unary: >= 0 for non-negative pairwise terms, the form in which
/// expansion's factor-2 guarantee for Potts is stated.
double shifted(const TableModel<double>& m, double e) {
  double base = m.constant();
  for (std::size_t u = 0; u < m.num_nodes(); ++u) {
    double mn = infinity<double>();
    for (Label l = 0; l < m.num_labels(static_cast<NodeId>(u)); ++l) mn = std::min(mn, m.unary(static_cast<NodeId>(u), l));
    base += mn;
  }
  return e - base;
}

/// No single node's change lowers the energy (a local optimum that every expansion or swap optimum is).
void expect_single_node_optimum(const TableModel<double>& m, const Labeling& x, double e, int trial) {
  for (std::size_t u = 0; u < m.num_nodes(); ++u) {
    Labeling y = x;
    for (Label l = 0; l < m.num_labels(static_cast<NodeId>(u)); ++l) {
      y[u] = l;
      EXPECT_GE(energy(m, y), e - 1e-9 * std::max(1.0, std::abs(e))) << "trial " << trial << " node " << u;
    }
  }
}

test::RandomModelSpec spec_of(int trial, Costs costs) {
  test::RandomModelSpec spec;
  spec.shape = static_cast<test::Shape>(trial % 6);
  spec.costs = costs;
  spec.nodes = 3 + static_cast<std::size_t>(trial % 6);
  spec.min_labels = spec.max_labels = 2 + static_cast<Label>(trial % 3);
  if (spec.max_labels == 4 && spec.nodes > 7) spec.nodes = 7;
  return spec;
}

TEST(Expansion, PottsWithinTwiceTheOptimumAndALocalOptimum) {
  std::mt19937 rng(1);
  int optimal = 0;
  for (int trial = 0; trial < 600; ++trial) {
    const auto m = test::random_model(spec_of(trial, Costs::potts), rng);
    const double opt = exhaustive_search(m).energy;
    const auto r = alpha_expansion(m);
    ASSERT_EQ(r.status, SolverStatus::converged) << "trial " << trial;
    EXPECT_EQ(r.energy, energy(m, r.labeling));
    EXPECT_GE(r.energy, opt - 1e-9);
    EXPECT_LE(shifted(m, r.energy), 2 * shifted(m, opt) + 1e-9) << "trial " << trial;
    expect_single_node_optimum(m, r.labeling, r.energy, trial);
    for (std::size_t k = 1; k < r.history.size(); ++k) EXPECT_LE(r.history[k].energy, r.history[k - 1].energy);
    optimal += std::abs(r.energy - opt) <= 1e-9;
  }
  EXPECT_GT(optimal, 450);  // expansion is usually optimal on models this small
}

/// No expansion move improves x: for every label alpha, every subset of the nodes switched to alpha (enumerated,
/// not through max-flow) has an energy at least e.
void expect_expansion_optimum(const TableModel<double>& m, const Labeling& x, double e, int trial) {
  const std::size_t n = m.num_nodes();
  for (Label alpha = 0; alpha < m.max_labels(); ++alpha)
    for (std::size_t subset = 1; subset < (std::size_t{1} << n); ++subset) {
      Labeling y = x;
      for (std::size_t u = 0; u < n; ++u)
        if ((subset >> u & 1) && alpha < m.num_labels(static_cast<NodeId>(u))) y[u] = alpha;
      ASSERT_GE(energy(m, y), e - 1e-9 * std::max(1.0, std::abs(e))) << "trial " << trial << " alpha " << alpha;
    }
}

// Both schedules, adaptive cycles (the default) and full cycles, end where no expansion move lowers the energy,
// from any start, and their energies never rise from pass to pass.
TEST(Expansion, AdaptiveAndFullCyclesBothEndInAnExpansionOptimum) {
  std::mt19937 rng(11);
  int differ = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const auto m = test::random_model(spec_of(trial, trial % 2 ? Costs::potts : Costs::truncated_linear), rng);
    MoveParams p;
    for (std::size_t u = 0; u < m.num_nodes(); ++u)
      p.initial.push_back(static_cast<Label>(rng() % m.num_labels(static_cast<NodeId>(u))));
    double energies[2];
    for (int adaptive = 0; adaptive < 2; ++adaptive) {
      p.adaptive_cycles = adaptive == 1;
      const auto r = alpha_expansion(m, p);
      ASSERT_EQ(r.status, SolverStatus::converged) << "trial " << trial;
      EXPECT_EQ(r.energy, energy(m, r.labeling));
      for (std::size_t k = 1; k < r.history.size(); ++k) EXPECT_LE(r.history[k].energy, r.history[k - 1].energy);
      expect_expansion_optimum(m, r.labeling, r.energy, trial);
      energies[adaptive] = r.energy;
    }
    differ += energies[0] != energies[1];
  }
  EXPECT_LT(differ, 40);  // on models this small the two orders of the same moves reach the same optimum (all 400)
}

TEST(Expansion, TruncatedLinearIsMetricAndTablesThatAreNotAreRefused) {
  std::mt19937 rng(2);
  for (int trial = 0; trial < 300; ++trial) {
    const auto m = test::random_model(spec_of(trial, Costs::truncated_linear), rng);
    const double opt = exhaustive_search(m).energy;
    const auto r = alpha_expansion(m);
    EXPECT_GE(r.energy, opt - 1e-9);
    expect_single_node_optimum(m, r.labeling, r.energy, trial);
  }
  // theta(0,2) > theta(0,1) + theta(1,2): not a metric; the first move that meets it (expanding 1 from (0, 2))
  // says so.
  TableModelBuilder<double> b({3, 3});
  b.add_unary(0, {0, 5, 5});
  b.add_unary(1, {5, 5, 0});
  b.add_pairwise(0, 1, {0, 1, 9, 1, 0, 1, 9, 1, 0});
  const auto m = std::move(b).build();
  MoveParams p;
  p.initial = {0, 2};
  p.label_order = {1, 0, 2};
  try {
    (void)alpha_expansion(m, p);
    FAIL() << "no error";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("not a metric"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("fusion"), std::string::npos) << e.what();
  }
  EXPECT_EQ(fusion_moves(m).energy, exhaustive_search(m).energy);
}

TEST(Swap, SemimetricModelsReachASwapLocalOptimum) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 600; ++trial) {
    const Costs costs = trial % 3 == 0 ? Costs::potts : (trial % 3 == 1 ? Costs::truncated_linear : Costs::mixed);
    auto spec = spec_of(trial, costs);
    if (costs == Costs::mixed) spec.costs = Costs::potts;  // keep it semimetric
    const auto m = test::random_model(spec, rng);
    const double opt = exhaustive_search(m).energy;
    const auto r = alpha_beta_swap(m);
    EXPECT_EQ(r.status, SolverStatus::converged);
    EXPECT_EQ(r.energy, energy(m, r.labeling));
    EXPECT_GE(r.energy, opt - 1e-9);
    expect_single_node_optimum(m, r.labeling, r.energy, trial);
  }
}

TEST(Fusion, AnyEnergyNeverRisesAndStaysAboveTheOptimum) {
  std::mt19937 rng(4);
  int optimal = 0, improved = 0;
  for (int trial = 0; trial < 600; ++trial) {
    const auto m = test::random_model(spec_of(trial, Costs::random_table), rng);
    const double opt = exhaustive_search(m).energy;
    FusionParams p;
    p.random_proposals = 2;
    const auto r = fusion_moves(m, p);
    EXPECT_EQ(r.energy, energy(m, r.labeling));
    EXPECT_GE(r.energy, opt - 1e-9);
    ASSERT_FALSE(r.history.empty());
    for (std::size_t k = 1; k < r.history.size(); ++k) EXPECT_LE(r.history[k].energy, r.history[k - 1].energy);
    improved += r.energy < r.history.front().energy;
    optimal += std::abs(r.energy - opt) <= 1e-9;
  }
  EXPECT_GT(improved, 300);
  EXPECT_GT(optimal, 300);
}

TEST(Fusion, TheReducedProblemHasTheFusionsEnergiesUpToAConstant) {
  // Every assignment of the nodes where x and y differ: the model's energy of the fused labelling minus the reduced
  // problem's energy is one constant (the fixed nodes' own terms).
  std::mt19937 rng(9);
  for (int trial = 0; trial < 200; ++trial) {
    const auto m = test::random_model(spec_of(trial, Costs::random_table), rng);
    Labeling x(m.num_nodes()), y(m.num_nodes());
    for (std::size_t u = 0; u < m.num_nodes(); ++u) {
      const Label L = m.num_labels(static_cast<NodeId>(u));
      x[u] = static_cast<Label>(rng() % L);
      y[u] = rng() % 3 == 0 ? x[u] : static_cast<Label>(rng() % L);
    }
    const detail::ReducedFusion<decltype(m)> f(m, x, y);
    ASSERT_LE(f.num_nodes(), 12u);
    double offset = std::nan("");
    for (std::uint32_t bits = 0; bits < (1u << f.num_nodes()); ++bits) {
      Labeling b(f.num_nodes()), z = x;
      for (std::size_t i = 0; i < f.num_nodes(); ++i) {
        b[i] = (bits >> i) & 1u;
        if (b[i]) z[f.nodes()[i]] = y[f.nodes()[i]];
      }
      const double full = energy(m, z), reduced = energy(f, b);
      if (!std::isfinite(full) || !std::isfinite(reduced)) {
        EXPECT_EQ(std::isfinite(full), std::isfinite(reduced)) << "trial " << trial;
        continue;
      }
      if (std::isnan(offset)) offset = full - reduced;
      EXPECT_NEAR(full - reduced, offset, 1e-9 * std::max(1.0, std::abs(full))) << "trial " << trial;
    }
    for (NodeId u : f.nodes()) EXPECT_NE(x[u], y[u]);
  }
}

TEST(Fusion, FusingTrwsIteratesEndsNoHigherThanTrws) {
  std::mt19937 rng(10);
  for (int trial = 0; trial < 100; ++trial) {
    const auto m = test::random_model(spec_of(trial, Costs::random_table), rng);
    FusionParams p;
    p.trws_iterations = 10;
    p.alpha_proposals = false;
    TrwsParams tp;
    tp.max_iterations = 10;
    tp.extract_every = 1;
    EXPECT_LE(fusion_moves(m, p).energy, trws(m, tp).energy) << "trial " << trial;
  }
}

TEST(Fusion, UsersProposalsAndTrwsProposal) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 100; ++trial) {
    const auto m = test::random_model(spec_of(trial, Costs::random_table), rng);
    const auto exact = exhaustive_search(m);
    // Proposing the optimum: the fusion of x with x* keeps x* wherever QPBO decides, so the energy can only fall.
    FusionParams p;
    p.alpha_proposals = false;
    int calls = 0;
    p.propose = [&](std::size_t, const Labeling&, Labeling& y) {
      if (calls++ > 0) return false;
      y = exact.labeling;
      return true;
    };
    const auto r = fusion_moves(m, p);
    EXPECT_GE(calls, 1);
    EXPECT_LE(r.energy, r.history.front().energy);
    FusionParams t;
    t.trws_iterations = 20;
    const auto rt = fusion_moves(m, t);
    EXPECT_LE(rt.energy, trws(m).energy + 1e-9) << "trial " << trial;
  }
}

TEST(Moves, InfiniteCostsEndFiniteWhenAFiniteLabellingExists) {
  std::mt19937 rng(6);
  int feasible = 0;
  for (int trial = 0; trial < 300; ++trial) {
    auto spec = spec_of(trial, Costs::potts);
    spec.infinite_fraction = 0.25;
    const auto m = test::random_model(spec, rng);
    const double opt = exhaustive_search(m).energy;
    const auto e = alpha_expansion(m), s = alpha_beta_swap(m), f = fusion_moves(m);
    for (const auto* r : {&e, &s, &f}) {
      EXPECT_GE(r->energy, opt - 1e-9);
      EXPECT_EQ(std::isfinite(r->energy), std::isfinite(opt)) << "trial " << trial;
      if (!std::isfinite(opt)) {
        EXPECT_EQ(r->status, SolverStatus::infeasible);
      }
    }
    feasible += std::isfinite(opt);
  }
  EXPECT_GT(feasible, 100);
}

/// R_u (detail::node_pairwise_ranges) bounds what u's neighbours can add to a change of u's label: for every
/// labelling x and labels a, b of u, E(x, u = a) - E(x, u = b) >= theta_u(a) - theta_u(b) - R_u. The moves leave a
/// node out when its unaries alone beat R_u, so a range too small would lose moves that gain.
template <class M>
void expect_ranges_bound_label_changes(const M& m, std::mt19937& rng, const char* what) {
  const std::vector<double> r = detail::node_pairwise_ranges(m);
  ASSERT_EQ(r.size(), m.num_nodes()) << what;
  double tightest = infinity<double>();
  for (int sample = 0; sample < 300; ++sample) {
    Labeling x(m.num_nodes());
    for (std::size_t u = 0; u < x.size(); ++u) x[u] = static_cast<Label>(rng() % m.num_labels(static_cast<NodeId>(u)));
    const auto u = static_cast<NodeId>(rng() % m.num_nodes());
    Labeling y = x;
    y[u] = static_cast<Label>(rng() % m.num_labels(u));
    const double change = energy(m, y) - energy(m, x), unaries = m.unary(u, y[u]) - m.unary(u, x[u]);
    EXPECT_GE(change, unaries - r[u] - 1e-9) << what << " node " << u;
    tightest = std::min(tightest, change - (unaries - r[u]));
  }
  EXPECT_LT(tightest, 0.5 * *std::max_element(r.begin(), r.end())) << what << ": the bound is far from tight";
}

TEST(Moves, NodeRangesBoundWhatTheNeighboursOfANodeCanChange) {
  std::mt19937 rng(31);
  const Graph g = grid_graph(3, 3, Stencil::eight_connected());
  const UnaryTable<double> un = test::random_unaries(g.num_nodes(), 4, rng, 3);
  std::uniform_real_distribution<double> c(0, 3);
  std::vector<Potts<double>> potts;
  std::vector<TruncatedLinear<double>> linear;
  std::vector<TruncatedQuadratic<double>> quadratic;
  for (std::size_t e = 0; e < g.num_edges(); ++e) {
    potts.push_back({c(rng) - 1.5});  // negative weights too: the range is |w|
    linear.push_back({c(rng), e % 2 ? 1.5 : infinity<double>()});
    quadratic.push_back({c(rng), e % 2 ? 4.0 : infinity<double>()});
  }
  expect_ranges_bound_label_changes(PottsModel<double>(un, g, potts), rng, "Potts");
  expect_ranges_bound_label_changes(TruncatedLinearModel<double>(un, g, linear), rng, "truncated linear");
  expect_ranges_bound_label_changes(TruncatedQuadraticModel<double>(un, g, quadratic), rng, "truncated quadratic");
  for (int trial = 0; trial < 20; ++trial) {
    const auto m = test::random_model(spec_of(trial, trial % 2 ? Costs::random_table : Costs::potts), rng);
    if (m.num_edges() > 0) expect_ranges_bound_label_changes(m, rng, "table model");
  }
}

// The start (every node at label 0) has +inf energy: the moves themselves must leave it, not the feasibility
// repair, so a move's gain is judged against its own terms and not against the current energy.
TEST(Moves, AnInfiniteStartIsLeftByTheMovesThemselves) {
  const Graph g = grid_graph(3, 1, Stencil::four_connected());
  UnaryTable<double> un(std::vector<Label>(3, 2));
  un.set(0, 0, infinity<double>());
  un.set(0, 1, 0);
  for (NodeId u = 1; u < 3; ++u) {
    un.set(u, 0, 1);
    un.set(u, 1, 0);
  }
  const PottsModel<double> m(un, g, Potts<double>{2});
  for (bool adaptive : {true, false}) {
    MoveParams p;
    p.adaptive_cycles = adaptive;
    for (const auto& r : {alpha_expansion(m, p), alpha_beta_swap(m, p)}) {
      EXPECT_EQ(r.labeling, Labeling(3, 1));
      EXPECT_EQ(r.energy, 0);
      EXPECT_FALSE(r.repaired);
      EXPECT_EQ(r.status, SolverStatus::converged);
    }
  }
}

TEST(Moves, ParamsAreHonoured) {
  std::mt19937 rng(7);
  test::RandomModelSpec spec;
  spec.costs = Costs::potts;
  spec.nodes = 9;
  spec.min_labels = spec.max_labels = 3;
  const auto m = test::random_model(spec, rng);
  MoveParams p;
  p.max_cycles = 0;
  p.initial = Labeling(9, 2);
  for (bool adaptive : {true, false}) {
    p.adaptive_cycles = adaptive;
    const auto r = alpha_expansion(m, p);
    EXPECT_EQ(r.labeling, p.initial);
    EXPECT_EQ(r.status, SolverStatus::iteration_limit);
    EXPECT_EQ(r.iterations, 0u);
  }
  p.adaptive_cycles = true;
  p.initial = Labeling(8, 0);
  EXPECT_THROW(alpha_expansion(m, p), ModelError);
  p.initial.clear();
  p.label_order = {5};
  EXPECT_THROW(alpha_expansion(m, p), ModelError);
  p.label_order = {2, 0, 1};
  p.max_cycles = 100;
  int calls = 0;
  p.progress = [&](const MoveProgress&) { return ++calls < 1; };
  const auto q = alpha_beta_swap(m, p);
  EXPECT_EQ(calls, 1);
  EXPECT_TRUE(q.status == SolverStatus::stopped_by_callback || q.status == SolverStatus::converged);
}

}  // namespace
}  // namespace gmopt
