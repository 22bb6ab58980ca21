// Boykov-Kolmogorov max-flow against Edmonds-Karp on random graphs, and QPBO against exhaustive search: the roof
// dual is a lower bound, submodular models are solved, and the labelled nodes agree with some optimum all at once.

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "gmopt/maxflow/bk_maxflow.hpp"
#include "gmopt/model/energy.hpp"
#include "gmopt/solvers/exhaustive.hpp"
#include "gmopt/solvers/qpbo.hpp"
#include "support/edmonds_karp.hpp"
#include "support/persistency.hpp"
#include "support/random_models.hpp"

using namespace gmopt;

namespace {

template <class Cap>
void check_random_flows(unsigned seed, int trials, bool reuse = false) {
  std::mt19937 rng(seed);
  BkMaxflow<Cap> reused;  // with reuse: one graph, reset for every trial
  for (int trial = 0; trial < trials; ++trial) {
    const std::size_t n = 1 + rng() % 30;
    const double density = std::uniform_real_distribution<double>(0.05, 0.6)(rng);
    BkMaxflow<Cap> fresh(reuse ? 0 : n);
    if (reuse) reused.reset(n);
    BkMaxflow<Cap>& bk = reuse ? reused : fresh;
    test::DenseFlow<Cap> ek(n);
    auto cap = [&]() -> Cap {
      if constexpr (std::is_integral_v<Cap>) {
        return static_cast<Cap>(rng() % 20);
      } else {
        return static_cast<Cap>(std::uniform_int_distribution<int>(0, 40)(rng)) / Cap(4);  // exact in binary
      }
    };
    for (std::size_t u = 0; u < n; ++u) {
      const Cap s = std::bernoulli_distribution(0.4)(rng) ? cap() : Cap(0);
      const Cap t = std::bernoulli_distribution(0.4)(rng) ? cap() : Cap(0);
      bk.add_terminal_weights(static_cast<std::uint32_t>(u), s, t);
      ek.at(n, u) += s;
      ek.at(u, n + 1) += t;
      for (std::size_t v = 0; v < n; ++v) {
        if (u == v || !std::bernoulli_distribution(density)(rng)) continue;
        const Cap c = cap(), r = std::bernoulli_distribution(0.5)(rng) ? cap() : Cap(0);
        bk.add_edge(static_cast<std::uint32_t>(u), static_cast<std::uint32_t>(v), c, r);
        ek.at(u, v) += c;
        ek.at(v, u) += r;
      }
    }
    const Cap f = bk.maxflow();
    const Cap expected = ek.maxflow();
    ASSERT_EQ(f, expected) << "trial " << trial << " n " << n;
    // The BK source set is what the source reaches in the residual graph (the smallest minimum cut), the sink set
    // what reaches the sink; both are the same for every maximum flow, so EK's residual graph decides them.
    const auto from_source = ek.reachable(n, false), to_sink = ek.reachable(n + 1, true);
    for (std::size_t u = 0; u < n; ++u) {
      EXPECT_EQ(bk.in_source_set(static_cast<std::uint32_t>(u)), from_source[u]) << "trial " << trial << " node " << u;
      EXPECT_EQ(bk.in_sink_set(static_cast<std::uint32_t>(u)), to_sink[u]) << "trial " << trial << " node " << u;
    }
  }
}

}  // namespace

TEST(BkMaxflow, EqualsEdmondsKarpOnRandomIntegerGraphs) { check_random_flows<long>(1, 1500); }
TEST(BkMaxflow, EqualsEdmondsKarpOnRandomFloatingPointGraphs) { check_random_flows<double>(2, 1500); }
TEST(BkMaxflow, AResetGraphEqualsEdmondsKarpAsAFreshOne) {
  check_random_flows<long>(3, 800, true);
  check_random_flows<double>(4, 800, true);
}

TEST(BkMaxflow, LargerGridsAgree) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const std::size_t w = 4 + rng() % 10, h = 4 + rng() % 10, n = w * h;
    BkMaxflow<int> bk(n);
    test::DenseFlow<int> ek(n);
    for (std::size_t u = 0; u < n; ++u) {
      const int s = static_cast<int>(rng() % 10), t = static_cast<int>(rng() % 10);
      bk.add_terminal_weights(static_cast<std::uint32_t>(u), s, t);
      ek.at(n, u) += s;
      ek.at(u, n + 1) += t;
      for (std::size_t v : {u + 1, u + w}) {
        if ((v == u + 1 && (u + 1) % w == 0) || v >= n) continue;
        const int c = static_cast<int>(rng() % 6), r = static_cast<int>(rng() % 6);
        bk.add_edge(static_cast<std::uint32_t>(u), static_cast<std::uint32_t>(v), c, r);
        ek.at(u, v) += c;
        ek.at(v, u) += r;
      }
    }
    EXPECT_EQ(bk.maxflow(), ek.maxflow()) << "trial " << trial;
  }
}

// Incremental use: after a maxflow(), arcs, terminal weights (of old and new nodes) and a mirror copy are added and
// maxflow() continues from the current flow and trees. The flow must equal Edmonds-Karp on the whole network built
// from scratch, and both sides of the cut must be closed in the residual graph, after every step.
template <class Cap>
void check_incremental_flows(unsigned seed, int trials) {
  std::mt19937 rng(seed);
  auto cap = [&]() -> Cap {
    if constexpr (std::is_integral_v<Cap>) {
      return static_cast<Cap>(rng() % 20);
    } else {
      return static_cast<Cap>(std::uniform_int_distribution<int>(0, 40)(rng)) / Cap(4);
    }
  };
  for (int trial = 0; trial < trials; ++trial) {
    const std::size_t n0 = 1 + rng() % 12;
    BkMaxflow<Cap> bk(n0);
    // The network so far: arcs (u, v, c) and terminal weights; the reference is rebuilt from it at each check.
    struct ArcSpec {
      std::size_t u, v;
      Cap c, r;
    };
    std::vector<ArcSpec> arcs;
    std::vector<Cap> source(n0, Cap(0)), sink(n0, Cap(0));
    auto add_arc = [&](std::size_t u, std::size_t v, Cap c, Cap r) {
      bk.add_edge(static_cast<std::uint32_t>(u), static_cast<std::uint32_t>(v), c, r);
      arcs.push_back({u, v, c, r});
    };
    auto add_terminal = [&](std::size_t u, Cap s, Cap t) {
      bk.add_terminal_weights(static_cast<std::uint32_t>(u), s, t);
      source[u] += s;
      sink[u] += t;
    };
    auto random_additions = [&](double density) {
      const std::size_t n = source.size();
      for (std::size_t u = 0; u < n; ++u) {
        if (std::bernoulli_distribution(0.4)(rng))
          add_terminal(u, std::bernoulli_distribution(0.5)(rng) ? cap() : Cap(0), std::bernoulli_distribution(0.5)(rng) ? cap() : Cap(0));
        for (std::size_t v = 0; v < n; ++v)
          if (u != v && std::bernoulli_distribution(density)(rng)) add_arc(u, v, cap(), std::bernoulli_distribution(0.5)(rng) ? cap() : Cap(0));
      }
    };
    auto check = [&](const char* step) {
      const std::size_t n = source.size();
      test::DenseFlow<Cap> ek(n);
      for (std::size_t u = 0; u < n; ++u) {
        ek.at(n, u) += source[u];
        ek.at(u, n + 1) += sink[u];
      }
      for (const ArcSpec& a : arcs) {
        ek.at(a.u, a.v) += a.c;
        ek.at(a.v, a.u) += a.r;
      }
      const Cap f = bk.maxflow();
      ASSERT_EQ(f, ek.maxflow()) << "trial " << trial << " after " << step;
      // ek now holds the residual graph of a maximum flow. The nodes reachable from the source in it, and those that
      // reach the sink, are the same for every maximum flow: they must be BK's source and sink sets.
      const auto from_source = ek.reachable(n, false), to_sink = ek.reachable(n + 1, true);
      for (std::size_t u = 0; u < n; ++u) {
        ASSERT_EQ(bk.in_source_set(static_cast<std::uint32_t>(u)), from_source[u]) << "trial " << trial << " after " << step << " node " << u;
        ASSERT_EQ(bk.in_sink_set(static_cast<std::uint32_t>(u)), to_sink[u]) << "trial " << trial << " after " << step << " node " << u;
      }
    };
    // Every third network is dense (parallel arcs, over 16 arcs per node), so that maxflow() moves the arc lists
    // into blocks, with trees to carry over from the second step on.
    for (int pass = trial % 3 == 0 ? 6 : 1; pass > 0; --pass) random_additions(trial % 3 == 0 ? 1.0 : 0.3);
    check("the first maxflow");
    for (int pass = trial % 3 == 0 ? 2 : 1; pass > 0; --pass) random_additions(trial % 3 == 0 ? 1.0 : 0.1);
    check("adding arcs and terminal weights");
    if (trial % 2 == 0) {  // the mirror: arcs reversed, terminals swapped
      // Half of them mirror changes that have not flowed yet (new arcs, new terminal weights).
      if (trial % 4 == 0) random_additions(0.1);
      const std::size_t n = source.size(), m = arcs.size();
      bk.append_mirror();
      source.resize(2 * n);
      sink.resize(2 * n);
      for (std::size_t u = 0; u < n; ++u) {
        source[n + u] = sink[u];
        sink[n + u] = source[u];
      }
      for (std::size_t a = 0; a < m; ++a) arcs.push_back({arcs[a].v + n, arcs[a].u + n, arcs[a].c, arcs[a].r});
      check("the mirror");
      for (int i = 0; i < 4; ++i) {
        const std::size_t u = rng() % n, v = rng() % n;
        add_arc(u, n + v, cap(), Cap(0));
      }
      check("arcs between the copies");
    }
    bk.add_nodes(2);
    source.resize(source.size() + 2, Cap(0));
    sink.resize(sink.size() + 2, Cap(0));
    random_additions(0.05);
    check("new nodes");
    // Clamp-like changes: large terminal weights on a few nodes, as QPBO-I does.
    for (int i = 0; i < 3; ++i) {
      const std::size_t u = rng() % source.size();
      if (i % 2 == 0) add_terminal(u, Cap(100), Cap(0)); else add_terminal(u, Cap(0), Cap(100));
    }
    check("clamping");
  }
}

TEST(BkMaxflow, ContinuesFromItsFlowAfterAdditionsAndMirroring) {
  check_incremental_flows<long>(5, 1500);
  check_incremental_flows<double>(6, 1500);
}

TEST(BkMaxflow, RejectsBadInput) {
  BkMaxflow<double> f(3);
  EXPECT_THROW(f.add_edge(0, 0, 1, 1), ModelError);
  EXPECT_THROW(f.add_edge(0, 3, 1, 1), ModelError);
  EXPECT_THROW(f.add_edge(0, 1, -1, 1), ModelError);
  EXPECT_THROW(f.add_edge(0, 1, infinity<double>(), 1), ModelError);
  EXPECT_THROW(f.add_terminal_weights(0, std::nan(""), 1), ModelError);
}

// ------------------------------------------------------------------------------------------------ QPBO

namespace {

using test::partially_optimal;

}  // namespace

TEST(Qpbo, PartialLabellingsArePersistentOnThousandsOfRandomModels) {
  std::mt19937 rng(11);
  int cases = 0, submodular_cases = 0, labelled_total = 0, nodes_total = 0;
  for (int trial = 0; trial < 3000; ++trial, ++cases) {
    test::RandomModelSpec spec = test::binary_trial_spec(trial, 1, 9);
    spec.costs = trial % 3 == 0 ? test::Costs::submodular_binary : test::Costs::random_table;
    spec.infinite_fraction = trial % 5 == 0 ? 0.15 : 0.0;
    const auto m = test::random_model(spec, rng);
    const auto optima = all_optima(m);
    const double opt = exhaustive_search(m).energy;
    const auto r = qpbo(m);
    ASSERT_EQ(r.partial.size(), m.num_nodes());
    EXPECT_EQ(r.energy, energy(m, r.labeling));
    if (optima.empty()) continue;  // no finite labelling: every labelling is optimal
    EXPECT_LE(r.lower_bound, opt + 1e-9 * (1 + std::abs(opt))) << "trial " << trial;
    EXPECT_TRUE(partially_optimal(optima, r.partial)) << "trial " << trial << " shape " << test::name(spec.shape);
    if (spec.costs == test::Costs::submodular_binary && spec.infinite_fraction == 0) {
      ++submodular_cases;
      EXPECT_EQ(r.labeled, m.num_nodes()) << "trial " << trial;
      EXPECT_NEAR(r.energy, opt, 1e-9 * (1 + std::abs(opt))) << "trial " << trial;
      EXPECT_EQ(r.status, SolverStatus::optimal);
    }
    labelled_total += static_cast<int>(r.labeled);
    nodes_total += static_cast<int>(m.num_nodes());
  }
  EXPECT_EQ(cases, 3000);
  EXPECT_GT(submodular_cases, 700);
  // Not a tautology: QPBO must label a good share of these small random models.
  EXPECT_GT(labelled_total, nodes_total / 3);
}

// With integer costs, ties make minimum cuts and optima plentiful: the case that tells strong from weak persistency.
TEST(Qpbo, StrongLabelsAgreeWithEveryOptimumAndWeakOnesWithSomeOptimum) {
  std::mt19937 rng(12);
  int weak_labels_more = 0, strong_total = 0, weak_total = 0, several_optima = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    test::RandomModelSpec spec = test::binary_trial_spec(trial, 1, 9);
    spec.costs = trial % 4 == 0 ? test::Costs::submodular_binary : test::Costs::random_table;
    spec.integer_scale = 1.5;
    spec.infinite_fraction = trial % 7 == 0 ? 0.1 : 0.0;
    const auto m = test::random_model(spec, rng);
    const auto optima = all_optima(m);
    if (optima.empty()) continue;
    several_optima += optima.size() > 1;
    const auto strong = qpbo_roof_dual(m, Persistency::strong);
    const auto weak = qpbo_roof_dual(m, Persistency::weak);
    EXPECT_EQ(strong.lower_bound, weak.lower_bound);
    for (const Labeling& x : optima) EXPECT_TRUE(test::agrees(x, strong.partial)) << "trial " << trial;
    EXPECT_TRUE(partially_optimal(optima, weak.partial)) << "trial " << trial;
    for (std::size_t u = 0; u < m.num_nodes(); ++u)
      if (strong.partial[u] != PartialLabel::unlabeled) {
        EXPECT_EQ(weak.partial[u], strong.partial[u]) << "trial " << trial;
      }
    if (spec.costs == test::Costs::submodular_binary && spec.infinite_fraction == 0) {
      EXPECT_EQ(weak.labeled, m.num_nodes()) << "trial " << trial;
    }
    weak_labels_more += weak.labeled > strong.labeled;
    strong_total += static_cast<int>(strong.labeled);
    weak_total += static_cast<int>(weak.labeled);
  }
  // Not vacuous: 830 of these models have several optima, and in 830 the components label nodes the reachable sets
  // leave unlabelled (14490 labels against 13130).
  EXPECT_GT(several_optima, 500);
  EXPECT_GT(weak_labels_more, 500);
  EXPECT_GT(weak_total, strong_total);
}

TEST(Qpbo, RejectsNonBinaryModels) {
  TableModelBuilder<double> b({2, 3});
  const auto m = std::move(b).build();
  EXPECT_THROW(qpbo(m), ModelError);
}

TEST(Qpbo, HardConstraintsAreRespected) {
  // x0 = 1 is forbidden by its unary; x0 != x1 is enforced by +inf on the diagonal.
  TableModelBuilder<double> b({2, 2});
  const double I = infinity<double>();
  b.add_unary(0, {0, I});
  b.add_unary(1, {0, -3});
  b.add_pairwise(0, 1, {I, 1, 0, I});
  const auto m = std::move(b).build();
  const auto r = qpbo(m);
  EXPECT_EQ(r.labeled, 2u);
  EXPECT_EQ(r.labeling, (Labeling{0, 1}));
  EXPECT_DOUBLE_EQ(r.energy, -2);
  EXPECT_LE(r.lower_bound, -2 + 1e-12);
}

// Autarky, the property QPBO-I rests on: overwriting any labelling with QPBO's labels never raises the energy.
TEST(Qpbo, OverwritingAnyLabellingWithTheRoofDualLabelsNeverRaisesTheEnergy) {
  std::mt19937 rng(21);
  for (int trial = 0; trial < 500; ++trial) {
    test::RandomModelSpec spec = test::binary_trial_spec(trial, 2, 10);
    const auto m = test::random_model(spec, rng);
    const auto r = qpbo(m);
    for (int i = 0; i < 10; ++i) {
      Labeling y(m.num_nodes());
      for (Label& l : y) l = rng() % 2;
      Labeling z = y;
      for (std::size_t u = 0; u < z.size(); ++u)
        if (r.partial[u] != PartialLabel::unlabeled) z[u] = static_cast<Label>(r.partial[u]);
      EXPECT_LE(energy(m, z), energy(m, y) + 1e-9) << "trial " << trial;
    }
  }
}

TEST(Qpbo, ImproveNeverRaisesTheEnergyAndKeepsThePersistentPart) {
  std::mt19937 rng(22);
  int improved = 0;
  for (int trial = 0; trial < 300; ++trial) {
    test::RandomModelSpec spec = test::binary_trial_spec(trial, 4, 9);
    const auto m = test::random_model(spec, rng);
    const auto plain = qpbo(m);
    QpboParams p;
    p.improve_rounds = 10;
    p.seed = static_cast<unsigned>(trial);
    const auto better = qpbo(m, p);
    EXPECT_LE(better.energy, plain.energy + 1e-12) << "trial " << trial;
    EXPECT_EQ(better.energy, energy(m, better.labeling));
    EXPECT_EQ(better.partial, plain.partial);
    EXPECT_GE(better.energy, exhaustive_search(m).energy - 1e-9);
    if (better.energy < plain.energy - 1e-9) ++improved;
  }
  EXPECT_GT(improved, 20);  // the rounds do find lower energies on non-submodular models
}

TEST(Qpbo, ProbingLabelsMoreAndStaysPersistent) {
  std::mt19937 rng(23);
  int more = 0;
  for (int trial = 0; trial < 400; ++trial) {
    test::RandomModelSpec spec = test::binary_trial_spec(trial, 3, 8);
    spec.infinite_fraction = trial % 4 == 0 ? 0.15 : 0.0;
    const auto m = test::random_model(spec, rng);
    const auto optima = all_optima(m);
    const auto plain = qpbo(m);
    QpboParams p;
    p.probe = true;
    const auto probed = qpbo(m, p);
    EXPECT_GE(probed.labeled, plain.labeled) << "trial " << trial;
    for (std::size_t u = 0; u < m.num_nodes(); ++u)
      if (plain.partial[u] != PartialLabel::unlabeled) {
        EXPECT_EQ(probed.partial[u], plain.partial[u]);
      }
    EXPECT_EQ(probed.energy, energy(m, probed.labeling));
    if (!optima.empty()) {
      EXPECT_TRUE(partially_optimal(optima, probed.partial)) << "trial " << trial;
    }
    if (probed.labeled > plain.labeled) ++more;
  }
  EXPECT_GT(more, 10);  // probing does find what the roof dual alone misses (22 of these 400)
}

TEST(Qpbo, ProbingStopsAtItsTimeLimit) {
  std::mt19937 rng(24);
  test::RandomModelSpec spec;
  spec.shape = test::Shape::grid;
  spec.min_labels = spec.max_labels = 2;
  spec.nodes = 2500;
  const auto m = test::random_model(spec, rng);
  QpboParams p;
  p.probe = true;
  p.probe_time_limit_s = 0.2;
  // 2500 nodes need thousands of roof duals to probe: only the time limit ends this call (without it ctest's
  // timeout would). No assertion on wall time itself.
  const auto r = qpbo(m, p);
  EXPECT_EQ(r.energy, energy(m, r.labeling));
  const auto plain = qpbo(m);
  EXPECT_GE(r.labeled, plain.labeled);
}
