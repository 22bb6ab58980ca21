// TRW-S against exhaustive search on many random small models, its O(L) kernels against the general one, infinite
// costs, stopping rules, float messages, functor models, and the reference figures of Kolmogorov's TRW-S v1.3 on
// the shared instances (the bound is a property of the algorithm, so it must agree at equal iteration counts).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "gmopt/detail/min_convolution.hpp"
#include "gmopt/graph/complete_graph.hpp"
#include "gmopt/graph/grid.hpp"
#include "gmopt/io/uai.hpp"
#include "gmopt/model/convert.hpp"
#include "gmopt/model/energy.hpp"
#include "gmopt/model/functor_model.hpp"
#include "gmopt/model/parametric_model.hpp"
#include "gmopt/solvers/exhaustive.hpp"
#include "gmopt/solvers/trws.hpp"
#include "support/random_models.hpp"
#include "../bench/pose_like_model.hpp"  // the benchmark's pose-shaped functor: its min_convolve is checked here

using namespace gmopt;

namespace {

TrwsParams many_iterations(std::size_t n = 300) {
  TrwsParams p;
  p.max_iterations = n;
  p.bound_tolerance = 1e-12;
  return p;
}

double tol(double x) { return 1e-7 * std::max(1.0, std::abs(x)); }

/// A random parametric model with the same graph generator as the table models.
template <class F>
ParametricModel<F, double> random_parametric(test::Shape shape, std::size_t n, Label labels, std::mt19937& rng,
                                             double inf_unary_fraction, F (*make)(std::mt19937&)) {
  std::vector<Label> counts(n, labels);
  UnaryTable<double> un(counts);
  std::uniform_real_distribution<double> c(0, 3), unit(0, 1);
  for (NodeId u = 0; u < n; ++u)
    for (Label l = 0; l < labels; ++l) un.set(u, l, unit(rng) < inf_unary_fraction && l > 0 ? infinity<double>() : c(rng));
  Graph g(n, test::random_edges(shape, n, rng));
  std::vector<F> fns;
  for (std::size_t e = 0; e < g.num_edges(); ++e) fns.push_back(make(rng));
  return ParametricModel<F, double>(std::move(un), std::move(g), std::move(fns));
}

Potts<double> random_potts(std::mt19937& rng) { return {std::uniform_real_distribution<double>(-0.5, 2)(rng)}; }
TruncatedLinear<double> random_tl(std::mt19937& rng) {
  std::uniform_real_distribution<double> c(0, 2);
  return {c(rng), std::bernoulli_distribution(0.3)(rng) ? infinity<double>() : std::floor(c(rng) * 2)};
}
TruncatedQuadratic<double> random_tq(std::mt19937& rng) {
  std::uniform_real_distribution<double> c(0, 2);
  return {c(rng), std::bernoulli_distribution(0.3)(rng) ? infinity<double>() : c(rng) * 4};
}

template <class M>
void expect_conforms(const M& m, const TrwsResult<value_type_t<M>>& r, double optimum, const std::string& what) {
  EXPECT_EQ(r.energy, energy(m, r.labeling)) << what;
  if (is_plus_infinity(optimum)) {
    EXPECT_EQ(r.status, SolverStatus::infeasible) << what;
    return;
  }
  EXPECT_TRUE(std::isfinite(static_cast<double>(r.energy))) << what;
  EXPECT_TRUE(std::isfinite(static_cast<double>(r.lower_bound))) << what;
  EXPECT_LE(static_cast<double>(r.lower_bound), optimum + tol(optimum)) << what;
  EXPECT_GE(static_cast<double>(r.energy), optimum - tol(optimum)) << what;
  for (const auto& h : r.history) EXPECT_LE(h.lower_bound, optimum + tol(optimum)) << what << " iteration " << h.iteration;
}

}  // namespace

// ------------------------------------------------------------------------------------------------ kernels

TEST(TrwsKernels, ParametricKernelsEqualTheGeneralKernel) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> c(-3, 3), w(0, 2);
  for (int trial = 0; trial < 3000; ++trial) {
    const Label la = 1 + static_cast<Label>(rng() % 12), lb = 1 + static_cast<Label>(rng() % 12);
    std::vector<double> h(la);
    for (double& x : h) x = std::bernoulli_distribution(0.2)(rng) ? detail::kInf<double> : c(rng);
    std::vector<double> table(static_cast<std::size_t>(la) * lb), expected(lb), got(lb), scratch(3 * 12 + 2);
    std::vector<Label> is(14);
    std::vector<double> zs(15);
    const int kind = trial % 3;
    const double weight = kind == 0 ? c(rng) : w(rng);
    const double trunc = std::bernoulli_distribution(0.25)(rng) ? infinity<double>() : std::floor(w(rng) * 4) + (kind == 2 ? 0.5 : 0);
    for (Label a = 0; a < la; ++a)
      for (Label b = 0; b < lb; ++b) {
        double x = 0;
        if (kind == 0) x = Potts<double>{weight}(a, b);
        if (kind == 1) x = TruncatedLinear<double>{weight, trunc}(a, b);
        if (kind == 2) x = TruncatedQuadratic<double>{weight, trunc}(a, b);
        table[static_cast<std::size_t>(a) * lb + b] = x;
      }
    detail::min_convolve_table(h.data(), la, lb, table.data(), expected.data());
    if (kind == 0) detail::min_convolve_potts(h.data(), la, lb, weight, got.data());
    if (kind == 1) detail::min_convolve_truncated_linear(h.data(), la, lb, weight, trunc, got.data(), scratch.data());
    if (kind == 2) detail::min_convolve_truncated_quadratic(h.data(), la, lb, weight, trunc, got.data(), is.data(), zs.data());
    for (Label b = 0; b < lb; ++b) {
      if (std::isinf(expected[b])) {
        EXPECT_EQ(got[b], expected[b]) << "kind " << kind << " trial " << trial << " b " << b;
      } else {
        EXPECT_NEAR(got[b], expected[b], 1e-12 * (1 + std::abs(expected[b]))) << "kind " << kind << " trial " << trial;
      }
    }
  }
}

namespace {
/// The compile-time kernels the passes use when every node has L labels, against the general kernel.
template <Label L>
void check_fixed_kernels(std::mt19937& rng) {
  std::uniform_real_distribution<double> c(-3, 3), w(0, 2);
  for (int trial = 0; trial < 400; ++trial) {
    // h inside +inf pads of L entries on both sides, as the solver keeps it.
    std::vector<double> padded(3 * L, detail::kInf<double>);
    double* h = padded.data() + L;
    const bool all_inf = trial % 50 == 7;
    for (Label a = 0; a < L; ++a) h[a] = all_inf || std::bernoulli_distribution(0.2)(rng) ? detail::kInf<double> : c(rng);
    const double weight = w(rng);
    const double trunc = trial % 4 == 0 ? infinity<double>() : trial % 4 == 1 ? std::floor(w(rng) * 4) : w(rng) * 10;
    std::vector<double> table(static_cast<std::size_t>(L) * L), expected(L), got(L, -1.0);
    for (Label a = 0; a < L; ++a)
      for (Label b = 0; b < L; ++b) table[static_cast<std::size_t>(a) * L + b] = TruncatedLinear<double>{weight, trunc}(a, b);
    detail::min_convolve_table(h, L, L, table.data(), expected.data());
    const double mn = detail::min_convolve_truncated_linear_fixed<L>(h, weight, trunc, got.data());
    const double expected_min = *std::min_element(expected.begin(), expected.end());
    EXPECT_EQ(mn, expected_min) << "L " << L << " trial " << trial;
    EXPECT_EQ(detail::min_value_fixed<L>(h), detail::min_value(h, L)) << "L " << L << " trial " << trial;
    if (std::isinf(expected_min)) continue;  // nothing written: the caller reports infeasibility
    for (Label b = 0; b < L; ++b) {
      if (std::isinf(expected[b])) {
        EXPECT_EQ(got[b], expected[b]) << "L " << L << " trial " << trial << " b " << b;
      } else {
        EXPECT_NEAR(got[b], expected[b] - expected_min, 1e-12 * (1 + std::abs(expected[b]))) << "L " << L << " trial " << trial;
      }
    }
  }
}
}  // namespace

TEST(TrwsKernels, RowBoundsSkipOnlyRowsThatCannotWin) {
  // Tables with constant rows (lo = hi: the row that attains the bound must still be read), +inf entries and
  // +inf rows, and h with +inf entries: the bounded kernel gives exactly the plain kernel's output.
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> c(-3, 3);
  int skipped_somewhere = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const Label la = 1 + static_cast<Label>(rng() % 9), lb = 1 + static_cast<Label>(rng() % 9);
    std::vector<double> h(la), table(static_cast<std::size_t>(la) * lb), lo(la), hi(la), expected(lb), got(lb);
    for (double& x : h) x = std::bernoulli_distribution(0.15)(rng) ? detail::kInf<double> : c(rng);
    for (Label a = 0; a < la; ++a) {
      const int row_kind = static_cast<int>(rng() % 4);  // 0: constant, 1: has +inf entries, else random
      const double base = c(rng);
      for (Label b = 0; b < lb; ++b) {
        double& t = table[static_cast<std::size_t>(a) * lb + b];
        t = row_kind == 0 ? base : (row_kind == 1 && std::bernoulli_distribution(0.4)(rng)) ? detail::kInf<double> : c(rng) * (trial % 3 + 1);
      }
    }
    for (Label a = 0; a < la; ++a) {
      lo[a] = *std::min_element(table.begin() + a * lb, table.begin() + (a + 1) * lb);
      hi[a] = *std::max_element(table.begin() + a * lb, table.begin() + (a + 1) * lb);
    }
    detail::min_convolve_table(h.data(), la, lb, table.data(), expected.data());
    detail::min_convolve_table_bounded(h.data(), la, lb, table.data(), lo.data(), hi.data(), got.data());
    for (Label b = 0; b < lb; ++b) ASSERT_EQ(got[b], expected[b]) << "trial " << trial << " b " << b;
    double bound = detail::kInf<double>;
    for (Label a = 0; a < la; ++a) bound = std::min(bound, h[a] + hi[a]);
    for (Label a = 0; a < la; ++a) skipped_somewhere += std::isfinite(h[a]) && h[a] + lo[a] > bound ? 1 : 0;
  }
  EXPECT_GT(skipped_somewhere, 1000);  // the skip is exercised, not only the plain path
}

TEST(TrwsKernels, ReceiverMajorKernelEqualsTheSenderMajorOne) {
  // The same costs read down the other orientation, with +inf entries in h and in the table, for sender label
  // counts on both sides of the eight-lane block and receivers from one label up.
  std::mt19937 rng(37);
  std::uniform_real_distribution<double> c(-3, 3);
  for (int trial = 0; trial < 2000; ++trial) {
    const Label la = 1 + static_cast<Label>(rng() % 40), lb = 1 + static_cast<Label>(rng() % 12);
    std::vector<double> h(la), table(static_cast<std::size_t>(la) * lb), transposed(table.size()), expected(lb), got(lb);
    for (double& x : h) x = std::bernoulli_distribution(0.15)(rng) ? detail::kInf<double> : c(rng);
    for (Label a = 0; a < la; ++a)
      for (Label b = 0; b < lb; ++b) {
        const double t = std::bernoulli_distribution(0.2)(rng) ? detail::kInf<double> : c(rng);
        table[static_cast<std::size_t>(a) * lb + b] = t;
        transposed[static_cast<std::size_t>(b) * la + a] = t;
      }
    detail::min_convolve_table(h.data(), la, lb, table.data(), expected.data());
    detail::min_convolve_table_receiver_major(h.data(), la, lb, transposed.data(), got.data());
    for (Label b = 0; b < lb; ++b) ASSERT_EQ(got[b], expected[b]) << "trial " << trial << " la " << la << " b " << b;
  }
}

TEST(TrwsKernels, FixedLengthKernelsEqualTheGeneralKernel) {
  std::mt19937 rng(23);
  check_fixed_kernels<1>(rng);
  check_fixed_kernels<2>(rng);
  check_fixed_kernels<3>(rng);
  check_fixed_kernels<4>(rng);
  check_fixed_kernels<8>(rng);
  check_fixed_kernels<13>(rng);
  check_fixed_kernels<16>(rng);
  check_fixed_kernels<17>(rng);
}

TEST(TrwsKernels, MinValueAndArgminHandleEveryLength) {
  std::mt19937 rng(3);
  for (Label n = 1; n < 40; ++n) {
    std::vector<float> x(n);
    for (float& v : x) v = static_cast<float>(rng() % 7);
    const float m = *std::min_element(x.begin(), x.end());
    EXPECT_EQ(detail::min_value(x.data(), n), m);
    EXPECT_EQ(detail::argmin_first(x.data(), n), static_cast<Label>(std::min_element(x.begin(), x.end()) - x.begin()));
  }
  EXPECT_EQ(detail::min_value<double>(nullptr, 0), detail::kInf<double>);
}

// ------------------------------------------------------------------------------------------------ oracle

TEST(Trws, RandomTableModelsAgainstExhaustiveSearch) {
  std::mt19937 rng(2024);
  int cases = 0;
  for (int shape = 0; shape < 6; ++shape) {
    for (int costs = 0; costs < 5; ++costs) {
      for (int trial = 0; trial < 12; ++trial, ++cases) {
        test::RandomModelSpec spec;
        spec.shape = static_cast<test::Shape>(shape);
        spec.costs = static_cast<test::Costs>(costs);
        spec.nodes = 2 + static_cast<std::size_t>(trial % 7);
        spec.min_labels = 1;
        spec.max_labels = 4;
        spec.infinite_fraction = trial % 3 == 0 ? 0.25 : 0.0;
        const auto m = test::random_model(spec, rng);
        const double opt = exhaustive_search(m).energy;
        const std::string what = std::string(test::name(spec.shape)) + " costs " + std::to_string(costs) + " trial " +
                                 std::to_string(trial);
        const auto r = trws(m, many_iterations());
        expect_conforms(m, r, opt, what);
        const bool tree = spec.shape == test::Shape::chain || spec.shape == test::Shape::tree;
        if (tree && std::isfinite(opt)) {
          EXPECT_NEAR(r.lower_bound, opt, tol(opt)) << what;
        }
        if (spec.costs == test::Costs::submodular_binary && std::isfinite(opt)) {
          EXPECT_NEAR(r.energy, opt, tol(opt)) << what;
        }
        // Any visiting order gives a valid bound.
        TrwsParams p = many_iterations(50);
        p.order.resize(m.num_nodes());
        std::iota(p.order.begin(), p.order.end(), NodeId{0});
        std::shuffle(p.order.begin(), p.order.end(), rng);
        expect_conforms(m, trws(m, p), opt, what + " (shuffled order)");
      }
    }
  }
  EXPECT_EQ(cases, 360);
}

// Extracting a labelling less often changes neither the messages nor the bounds (up to the order of a sum: the
// extracting forward pass adds a node's incoming messages in another order), and the last iteration's messages
// always give a labelling.
TEST(Trws, ExtractingLessOftenKeepsTheBoundsAndEndsWithTheLastLabelling) {
  std::mt19937 rng(2025);
  for (int trial = 0; trial < 60; ++trial) {
    const auto m = test::random_model(test::mixed_trial_spec(trial, 3, 6, 4), rng);
    const double opt = exhaustive_search(m).energy;
    TrwsParams p = many_iterations(12);
    p.bound_tolerance = -1;
    p.optimality_tolerance = -1;
    const auto every = trws(m, p);
    for (std::size_t k : {std::size_t{0}, std::size_t{5}}) {
      p.extract_every = k;
      const auto fewer = trws(m, p);
      const std::string what = "trial " + std::to_string(trial) + " extract_every " + std::to_string(k);
      expect_conforms(m, fewer, opt, what);
      ASSERT_EQ(fewer.history.size(), every.history.size()) << what;
      for (std::size_t i = 0; i < every.history.size(); ++i) {
        EXPECT_NEAR(fewer.history[i].lower_bound, every.history[i].lower_bound, tol(every.history[i].lower_bound)) << what;
        const bool extracted = (k > 0 && (i + 1) % k == 0) || i + 1 == every.history.size();
        if (extracted) {
          EXPECT_FALSE(std::isnan(fewer.history[i].energy)) << what << " iteration " << i + 1;
          if (std::isfinite(opt)) {
            EXPECT_GE(fewer.history[i].energy, opt - tol(opt)) << what << " iteration " << i + 1;
          }
        } else {
          EXPECT_TRUE(std::isnan(fewer.history[i].energy)) << what << " iteration " << i + 1;
        }
      }
    }
  }
}

// The extracting forward pass sums a node's messages in its own order, with scratch space of its own: it must not
// touch what the message kernels keep between messages (the +inf pads around h of the compiled truncated linear
// kernel). Negative unaries make any clobbered pad a value low enough to change the messages.
TEST(Trws, ExtractionLeavesTheKernelsScratchAlone) {
  std::mt19937 rng(61);
  for (int trial = 0; trial < 40; ++trial) {
    const Label L = trial % 2 ? 8 : 16;  // passes compiled for the label count
    const std::size_t n = 3 + static_cast<std::size_t>(trial % 3);
    UnaryTable<double> un(std::vector<Label>(n, L));
    std::uniform_real_distribution<double> c(-6, -3);
    for (NodeId u = 0; u < n; ++u)
      for (Label l = 0; l < L; ++l) un.set(u, l, c(rng));
    const TruncatedLinearModel<double> m(std::move(un), Graph(n, test::random_edges(test::Shape::cycle, n, rng)),
                                         TruncatedLinear<double>{0.7, 3});
    TrwsParams p = many_iterations(8);
    p.bound_tolerance = -1;
    p.optimality_tolerance = -1;
    const auto with = trws(m, p);
    p.extract_every = 0;
    const auto without = trws(m, p);
    const auto table = trws(to_table_model(m), p);
    ASSERT_EQ(with.history.size(), without.history.size());
    for (std::size_t i = 0; i < with.history.size(); ++i) {
      EXPECT_NEAR(with.history[i].lower_bound, without.history[i].lower_bound, tol(without.history[i].lower_bound))
          << "trial " << trial << " iteration " << i + 1;
      EXPECT_NEAR(without.history[i].lower_bound, table.history[i].lower_bound, tol(table.history[i].lower_bound))
          << "trial " << trial << " iteration " << i + 1;
    }
  }
}

TEST(Trws, ParametricModelsMatchTheirTablesAndTheOracle) {
  std::mt19937 rng(77);
  int cases = 0;
  for (int shape = 0; shape < 6; ++shape) {
    for (int trial = 0; trial < 10; ++trial, ++cases) {
      const auto sh = static_cast<test::Shape>(shape);
      // Label counts with passes compiled for them (2, 3, 4, 8, 13, 16) and without (5); fewer nodes for many labels.
      constexpr Label kCounts[] = {2, 3, 4, 5, 8, 13, 16};
      const Label L = kCounts[trial % 7];
      const std::size_t n = L > 5 ? 3 + static_cast<std::size_t>(trial % 2) : 3 + static_cast<std::size_t>(trial % 5);
      const double inf_fraction = trial % 2 ? 0.2 : 0.0;
      auto check = [&](const auto& m, const char* kind) {
        const auto t = to_table_model(m);
        const double opt = exhaustive_search(t).energy;
        const auto a = trws(m, many_iterations(60));
        const auto b = trws(t, many_iterations(60));
        const std::string what = std::string(kind) + " " + test::name(sh) + " trial " + std::to_string(trial);
        expect_conforms(m, a, opt, what);
        ASSERT_EQ(a.history.size(), b.history.size()) << what;
        for (std::size_t i = 0; i < a.history.size(); ++i)
          EXPECT_NEAR(a.history[i].lower_bound, b.history[i].lower_bound, 1e-9 * (1 + std::abs(b.history[i].lower_bound)))
              << what << " iteration " << i + 1;
        EXPECT_EQ(a.labeling, b.labeling) << what;
      };
      check(random_parametric(sh, n, L, rng, inf_fraction, random_potts), "potts");
      check(random_parametric(sh, n, L, rng, inf_fraction, random_tl), "truncated linear");
      check(random_parametric(sh, n, L, rng, inf_fraction, random_tq), "truncated quadratic");
    }
  }
  EXPECT_EQ(cases, 60);
}

TEST(Trws, FunctorModelsOnSparseAndCompleteGraphsMatchTables) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 40; ++trial) {
    const std::size_t n = 3 + static_cast<std::size_t>(trial % 6);
    std::vector<double> pos(n);
    for (double& p : pos) p = std::uniform_real_distribution<double>(0, 1)(rng);
    auto unary = [&](NodeId u, Label l) { return 0.3 * l * pos[u]; };
    auto pairwise = [&](NodeId u, NodeId v, Label a, Label b) {
      const double d = std::abs(pos[u] - pos[v]);
      if (d > 0.7 && a > 0 && b > 0) return infinity<double>();
      return std::abs(d - 0.2 * std::abs(double(a) - double(b)));
    };
    std::vector<Label> labels(n, 3);
    auto complete = make_functor_model(CompleteGraph(n), labels, unary, pairwise);
    auto sparse = make_functor_model(Graph(n, test::random_edges(test::Shape::cycle, n, rng)), labels, unary, pairwise);
    for (const auto* which : {"complete", "sparse"}) {
      const bool is_complete = std::string(which) == "complete";
      const auto t = is_complete ? to_table_model(complete) : to_table_model(sparse);
      const double opt = exhaustive_search(t).energy;
      const auto a = is_complete ? trws(complete, many_iterations(40)) : trws(sparse, many_iterations(40));
      const auto b = trws(t, many_iterations(40));
      EXPECT_NEAR(a.lower_bound, b.lower_bound, 1e-9) << which << " trial " << trial;
      EXPECT_LE(a.lower_bound, opt + tol(opt));
      EXPECT_EQ(a.labeling, b.labeling);
      EXPECT_TRUE(std::isfinite(a.energy));  // label 0 everywhere is always feasible
      // With the functor's tables cached at setup: the same run, bound for bound.
      TrwsParams cached = many_iterations(40);
      cached.functor_table_cache_bytes = std::size_t{1} << 20;
      const auto c = is_complete ? trws(complete, cached) : trws(sparse, cached);
      EXPECT_NEAR(c.lower_bound, a.lower_bound, 1e-9) << which << " trial " << trial;
      EXPECT_EQ(c.labeling, a.labeling);
      EXPECT_EQ(c.energy, a.energy);
    }
  }
}

namespace {
/// A functor with a fused message kernel: theta_uv(a, b) = |pos_u - pos_v| |a - b| / 2 + a / 20 for u < v (not
/// symmetric, so a kernel applied in the wrong orientation shows), +inf for a = b > 0 on edges longer than 0.6;
/// min_convolve skips sender labels that cannot win (as a structured kernel would).
struct FusedPairwise {
  const std::vector<double>* pos;
  double operator()(NodeId u, NodeId v, Label a, Label b) const {
    const double d = std::abs((*pos)[u] - (*pos)[v]);
    if (d > 0.6 && a == b && a > 0) return infinity<double>();
    return 0.5 * d * std::abs(double(a) - double(b)) + 0.05 * a;
  }
  void min_convolve(NodeId from, NodeId to, const double* h, double* out) const {
    const Label L = static_cast<Label>(pos->size() % 2 ? 13 : 3);  // every node has L labels (see the test)
    for (Label b = 0; b < L; ++b) {
      double best = infinity<double>();
      for (Label a = 0; a < L; ++a) {
        if (!(h[a] < best)) continue;  // the cost is >= 0
        const double c = from < to ? (*this)(from, to, a, b) : (*this)(to, from, b, a);
        best = std::min(best, h[a] + c);
      }
      out[b] = best;
    }
  }
};
}  // namespace

TEST(Trws, FunctorMinConvolveGivesTheTableRun) {
  std::mt19937 rng(41);
  for (int trial = 0; trial < 40; ++trial) {
    const std::size_t n = trial % 2 ? 3 : 4 + static_cast<std::size_t>(trial % 4);  // odd: 13 labels, 3 nodes
    const Label L = n % 2 ? 13 : 3;
    std::vector<double> pos(n);
    for (double& p : pos) p = std::uniform_real_distribution<double>(0, 1)(rng);
    std::vector<double> un(n * L);
    for (double& c : un) c = std::uniform_real_distribution<double>(-1, 1)(rng);
    auto unary = [&](NodeId u, Label l) { return un[u * L + l]; };
    const auto m = make_functor_model(Graph(n, test::random_edges(test::Shape::complete, n, rng)), std::vector<Label>(n, L),
                                      unary, FusedPairwise{&pos});
    static_assert(decltype(m)::has_min_convolve);
    const auto t = to_table_model(m);
    const double opt = exhaustive_search(t).energy;
    const auto a = trws(m, many_iterations(40));
    const auto b = trws(t, many_iterations(40));
    expect_conforms(m, a, opt, "trial " + std::to_string(trial));
    ASSERT_EQ(a.history.size(), b.history.size()) << trial;
    for (std::size_t i = 0; i < a.history.size(); ++i)
      EXPECT_NEAR(a.history[i].lower_bound, b.history[i].lower_bound, 1e-9 * (1 + std::abs(b.history[i].lower_bound))) << trial;
    EXPECT_EQ(a.labeling, b.labeling) << trial;
  }
}

TEST(Trws, PoseLikeBenchmarkKernelEqualsItsTable) {
  // The benchmark's pose-shaped functor: its fused message kernel against the min over its own table, for random
  // h with +inf entries, on every edge in both directions of a small grid (some edges beyond the diameter).
  auto data = bench::make_pose_like_data(12, 10, 3);
  data.diameter = 0.012f;
  const auto m = bench::make_pose_like_model(data);
  const bench::PosePairwise f{&data};
  std::mt19937 rng(8);
  std::uniform_real_distribution<float> c(-0.2f, 0.4f);
  constexpr Label L = bench::PoseLikeData::kLabels;
  std::vector<float> h(L), table(L * L), expected(L), got(L);
  int beyond = 0;
  for (EdgeId e = 0; e < m.num_edges(); ++e) {
    const auto ed = m.graph().edge(e);
    for (int dir = 0; dir < 2; ++dir) {
      const NodeId from = dir ? ed.v : ed.u, to = dir ? ed.u : ed.v;
      for (float& x : h) x = std::bernoulli_distribution(0.15)(rng) ? infinity<float>() : c(rng);
      f.table(from, to, table.data());
      detail::min_convolve_table(h.data(), L, L, table.data(), expected.data());
      f.min_convolve(from, to, h.data(), got.data());
      for (Label b = 0; b < L; ++b) ASSERT_FLOAT_EQ(got[b], expected[b]) << "edge " << e << " dir " << dir << " b " << b;
      beyond += std::isinf(table[0]) ? 1 : 0;
    }
  }
  EXPECT_GT(beyond, 0);  // the infinite block was exercised
  // And TRW-S with the kernel runs as with the tables cached: the same bounds.
  TrwsParams p = many_iterations(5);
  const auto a = trws<float>(m, p);
  p.functor_table_cache_bytes = std::size_t{1} << 30;
  const auto b = trws<float>(m, p);
  ASSERT_EQ(a.history.size(), b.history.size());
  for (std::size_t i = 0; i < a.history.size(); ++i)
    EXPECT_NEAR(a.history[i].lower_bound, b.history[i].lower_bound, 1e-4 * (1 + std::abs(b.history[i].lower_bound)));
  EXPECT_EQ(a.energy, b.energy);
}

namespace {
/// A table-kind model without table ids (TableModel's view minus table_id): TRW-S finds its shared tables by address.
struct TablesWithoutIds {
  using value_type = double;
  static constexpr PairwiseKind pairwise_kind = PairwiseKind::table;
  const TableModel<double>& m;
  std::size_t num_nodes() const { return m.num_nodes(); }
  std::size_t num_edges() const { return m.num_edges(); }
  Label num_labels(NodeId u) const { return m.num_labels(u); }
  Label max_labels() const { return m.max_labels(); }
  const Graph& graph() const { return m.graph(); }
  double constant() const { return m.constant(); }
  double unary(NodeId u, Label l) const { return m.unary(u, l); }
  double pairwise(EdgeId e, Label a, Label b) const { return m.pairwise(e, a, b); }
  TableView<double> pairwise_function(EdgeId e) const { return m.pairwise_function(e); }
};
static_assert(!detail::has_table_ids<TablesWithoutIds>::value && detail::has_table_ids<TableModel<double>>::value);
}  // namespace

TEST(Trws, LabelCountsAcrossTheKernelChoicesAgainstExhaustiveSearch) {
  // Label counts from 1 to 12 mix every table kernel: the plain one (both ends under 8 labels), the receiver-major
  // reduction (receiver under 8, sender 8 or more), the plain one on long rows (sender under 8) and the bounded one.
  // Double and float messages (the model's own tables, or converted copies), and the same model without table ids.
  std::mt19937 rng(41);
  int kernels_mixed = 0;
  for (int trial = 0; trial < 60; ++trial) {
    test::RandomModelSpec spec = test::mixed_trial_spec(trial, 3, 2, 12);
    spec.min_labels = 1;
    const auto m = test::random_model(spec, rng);
    bool small = false, large = false;
    for (NodeId u = 0; u < m.num_nodes(); ++u) (m.num_labels(u) < 8 ? small : large) = true;
    kernels_mixed += small && large && m.num_edges() > 0 ? 1 : 0;
    const double opt = exhaustive_search(m).energy;
    const std::string what = "trial " + std::to_string(trial);
    const auto r = trws(m, many_iterations(100));
    expect_conforms(m, r, opt, what);
    if ((spec.shape == test::Shape::chain || spec.shape == test::Shape::tree) && std::isfinite(opt)) {
      EXPECT_NEAR(r.lower_bound, opt, tol(opt)) << what;
    }
    const auto f = trws<float>(m, many_iterations(100));
    EXPECT_EQ(f.energy, energy(m, f.labeling)) << what;
    if (std::isfinite(opt)) {
      EXPECT_LE(f.lower_bound, opt + 1e-4 * (1 + std::abs(opt))) << what;
    }
    const TablesWithoutIds view{m};
    const auto v = trws(view, many_iterations(100));
    EXPECT_EQ(v.lower_bound, r.lower_bound) << what;
    EXPECT_EQ(v.energy, r.energy) << what;
  }
  EXPECT_GT(kernels_mixed, 30);
}

TEST(Trws, InvalidCostsOfAModelOfYourOwnAreRejectedByName) {
  // gmopt's own models refuse NaN and -inf when built; a model of the caller's is checked by the solver.
  std::mt19937 rng(5);
  test::RandomModelSpec spec;
  spec.nodes = 4;
  spec.max_labels = 3;
  const auto m = test::random_model(spec, rng);
  struct Broken : TablesWithoutIds {
    NodeId bad_node = kInvalidNode;
    std::vector<double> bad_table;
    double unary(NodeId u, Label l) const {
      return u == bad_node && l + 1 == num_labels(u) ? std::nan("") : TablesWithoutIds::unary(u, l);
    }
    TableView<double> pairwise_function(EdgeId e) const {
      if (e != 0 || bad_table.empty()) return TablesWithoutIds::pairwise_function(e);
      const auto t = TablesWithoutIds::pairwise_function(e);
      return TableView<double>{bad_table.data(), t.rows, t.cols};
    }
  };
  Broken unary_nan{{m}, kInvalidNode, {}};
  unary_nan.bad_node = 2;
  try {
    (void)trws(unary_nan, many_iterations(5));
    ADD_FAILURE() << "a NaN unary was accepted";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("node 2 label " + std::to_string(m.num_labels(2) - 1)), std::string::npos) << e.what();
  }
  ASSERT_GT(m.num_edges(), 0u);
  Broken pairwise_minus_inf{{m}, kInvalidNode, {}};
  const auto t0 = m.pairwise_function(0);
  pairwise_minus_inf.bad_table.assign(t0.data, t0.data + static_cast<std::size_t>(t0.rows) * t0.cols);
  pairwise_minus_inf.bad_table.back() = -infinity<double>();
  EXPECT_THROW((void)trws(pairwise_minus_inf, many_iterations(5)), ModelError);
  EXPECT_THROW((void)trws<float>(pairwise_minus_inf, many_iterations(5)), ModelError);
}

TEST(Trws, FloatMessagesGiveValidBounds) {
  std::mt19937 rng(99);
  for (int trial = 0; trial < 120; ++trial) {
    const test::RandomModelSpec spec = test::mixed_trial_spec(trial, 3, 6);
    const auto m = test::random_model(spec, rng);
    const double opt = exhaustive_search(m).energy;
    const auto r = trws<float>(m, many_iterations(100));
    EXPECT_EQ(r.energy, energy(m, r.labeling));
    if (std::isfinite(opt)) {
      EXPECT_LE(r.lower_bound, opt + 1e-4 * (1 + std::abs(opt))) << "trial " << trial;
      EXPECT_GE(r.energy, opt - 1e-9);
    } else {
      EXPECT_EQ(r.status, SolverStatus::infeasible);
    }
  }
}

// ------------------------------------------------------------------------------------------------ infinity

TEST(Trws, InfiniteCostsWithAFeasibleLabellingGiveFiniteEnergyAndBound) {
  // A chain where every label pair but one path is forbidden: only x = (0, 1, 2, 0) is feasible.
  TableModelBuilder<double> b({3, 3, 3, 3});
  const double I = infinity<double>();
  b.add_unary(0, {5, I, I});
  b.add_pairwise(0, 1, {I, 1, I, I, I, I, I, I, I});
  b.add_pairwise(1, 2, {I, I, I, I, I, 2, I, I, I});
  b.add_pairwise(2, 3, {I, I, I, I, I, I, 3, I, I});
  b.add_pairwise(0, 3, {0.5, I, I, I, I, I, I, I, I});  // closes a cycle
  const auto m = std::move(b).build();
  const auto r = trws(m, many_iterations(20));
  EXPECT_EQ(r.labeling, (Labeling{0, 1, 2, 0}));
  EXPECT_DOUBLE_EQ(r.energy, 11.5);
  EXPECT_TRUE(std::isfinite(r.lower_bound));
  EXPECT_LE(r.lower_bound, 11.5 + 1e-9);
  EXPECT_EQ(r.status, SolverStatus::optimal);
}

TEST(Trws, AnInfeasibleModelReportsInfeasible) {
  TableModelBuilder<double> b({2, 2, 2});
  const double I = infinity<double>();
  // A frustrated triangle with "must differ" constraints: no labelling is finite.
  for (auto [u, v] : {std::pair{0u, 1u}, {1u, 2u}, {0u, 2u}}) b.add_pairwise(u, v, {I, 0, 0, I});
  const auto m = std::move(b).build();
  EXPECT_TRUE(is_plus_infinity(exhaustive_search(m).energy));
  const auto r = trws(m, many_iterations(50));
  // The LP relaxation of this problem is feasible (x = 1/2 everywhere), so TRW-S need not detect infeasibility; it
  // must still never claim a finite energy.
  EXPECT_TRUE(is_plus_infinity(r.energy));
  TableModelBuilder<double> c({2, 2});
  c.add_unary(0, {I, I});
  const auto r2 = trws(std::move(c).build());
  EXPECT_EQ(r2.status, SolverStatus::infeasible);
  EXPECT_TRUE(is_plus_infinity(r2.lower_bound));
}

// ------------------------------------------------------------------------------------------------ control

TEST(Trws, StoppingRulesAreReported) {
  std::mt19937 rng(1);
  test::RandomModelSpec spec;
  spec.shape = test::Shape::grid;
  spec.nodes = 30;
  spec.max_labels = 4;
  const auto m = test::random_model(spec, rng);
  TrwsParams p;
  p.max_iterations = 3;
  p.bound_tolerance = -1;
  p.optimality_tolerance = -1;
  auto r = trws(m, p);
  EXPECT_EQ(r.status, SolverStatus::iteration_limit);
  EXPECT_EQ(r.iterations, 3u);
  ASSERT_EQ(r.history.size(), 3u);
  for (std::size_t i = 1; i < 3; ++i) EXPECT_GE(r.history[i].lower_bound, r.history[i - 1].lower_bound - 1e-9);
  for (const auto& h : r.history) EXPECT_TRUE(std::isfinite(h.energy));

  std::size_t calls = 0;
  p.max_iterations = 100;
  p.progress = [&](const TrwsProgress& pr) {
    ++calls;
    EXPECT_EQ(pr.iteration, calls);
    return pr.iteration < 4;
  };
  r = trws(m, p);
  EXPECT_EQ(r.status, SolverStatus::stopped_by_callback);
  EXPECT_EQ(r.iterations, 4u);
  EXPECT_EQ(calls, 4u);

  p.progress = nullptr;
  p.time_limit_s = 0;
  r = trws(m, p);
  EXPECT_EQ(r.status, SolverStatus::time_limit);
  EXPECT_EQ(r.iterations, 1u);

  p.time_limit_s = infinity<double>();
  p.bound_tolerance = 1e-6;
  p.max_iterations = 100000;
  r = trws(m, p);
  EXPECT_TRUE(r.status == SolverStatus::converged || r.status == SolverStatus::optimal) << to_string(r.status);
  EXPECT_LT(r.iterations, 100000u);

  p.order = {0, 1};
  EXPECT_THROW(trws(m, p), ModelError);
  p.order.assign(m.num_nodes(), 0);
  EXPECT_THROW(trws(m, p), ModelError);

  p = TrwsParams{};
  p.max_iterations = 0;
  r = trws(m, p);
  EXPECT_EQ(r.iterations, 0u);
  EXPECT_EQ(r.labeling.size(), m.num_nodes());
  EXPECT_EQ(r.energy, energy(m, r.labeling));
}

// ------------------------------------------------------------------------------------------------ real instances

namespace {
const std::string kMrf = std::string(GMOPT_SHARED_DATA_DIR) + "/mrf/";

template <class M>
TrwsResult<double> run_iterations(const M& m, std::size_t iterations) {
  TrwsParams p;
  p.max_iterations = iterations;
  p.bound_tolerance = -1;
  p.optimality_tolerance = -1;
  return trws(m, p);
}
}  // namespace

// Kolmogorov's TRW-S v1.3 figures (energy / bound after 10 iterations) from the issue; ours must agree, since both
// run the same algorithm from the same messages. The Potts-as-general path of that code reads an uninitialised
// buffer on triplepoint4 and reports a bound above the optimum: our general path must give the Potts path's bound.
TEST(TrwsReference, MatchesKolmogorovTrwsOnTheSharedInstances) {
  struct Case {
    const char* file;
    bool potts;
    double energy10, bound10;
  };
  for (const Case c : {Case{"converted/triplepoint4-plain-ring.LG.gz", true, 492.44, 477.77},
                       Case{"uai2012-MPE/pdb1i24.uai.gz", false, 446.46, 435.75},
                       Case{"toulbar2/1cb6.LG.gz", false, -120.51, -149.78}}) {
    const auto m = read_uai(kMrf + c.file);
    const auto r = c.potts ? run_iterations(*as_potts(m), 10) : run_iterations(m, 10);
    EXPECT_NEAR(r.history.back().energy, c.energy10, 0.006) << c.file;
    EXPECT_NEAR(r.lower_bound, c.bound10, 0.006) << c.file;
  }
}

TEST(TrwsReference, PottsAndGeneralPathsAgreeOnTriplepoint4AndTheBoundStaysBelowEveryEnergy) {
  const auto m = read_uai(kMrf + "converted/triplepoint4-plain-ring.LG.gz");
  const auto potts = as_potts(m);
  ASSERT_TRUE(potts.has_value());
  const auto a = run_iterations(*potts, 30);
  const auto b = run_iterations(m, 30);
  ASSERT_EQ(a.history.size(), b.history.size());
  for (std::size_t i = 0; i < a.history.size(); ++i) {
    EXPECT_NEAR(a.history[i].lower_bound, b.history[i].lower_bound, 1e-6) << "iteration " << i + 1;
    EXPECT_LE(b.history[i].lower_bound, std::min(a.energy, b.energy) + 1e-9);
  }
  EXPECT_NEAR(a.lower_bound, b.lower_bound, 1e-6);
}

TEST(TrwsReference, TsukubaBoundAndEnergyAfterTenIterations) {
  const auto m = read_uai(kMrf + "converted/tsukuba.LG.gz");
  const auto r = run_iterations(*as_potts(m), 10);
  EXPECT_NEAR(r.history.back().energy, 2713136, 0.5);
  EXPECT_NEAR(r.lower_bound, 2709418.6, 0.06);
}
