// Max-flow and QPBO benchmarks: a segmentation-like 512x512 grid, random non-submodular grids, the binary shared
// instances. Counters: labelled fraction, bound, energy.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <memory>
#include <random>
#include <string>

#include "gmopt/graph/grid.hpp"
#include "gmopt/io/uai.hpp"
#include "gmopt/maxflow/bk_maxflow.hpp"
#include "gmopt/graph/complete_graph.hpp"
#include "gmopt/model/functor_model.hpp"
#include "gmopt/optimality/candidate_sets.hpp"
#include "gmopt/optimality/subproblem_qpbo.hpp"
#include "gmopt/solvers/qpbo.hpp"

namespace {

/// A segmentation-like 512 x 512 grid: a disc of "object" whose pixels prefer the source, smoothness on the
/// 4-connected edges (the max-flow and the QPBO benchmark share it).
struct SegmentationGrid {
  static constexpr std::size_t w = 512, h = 512, n = w * h;
  std::vector<int> s, t, right, down;
  SegmentationGrid() : s(n), t(n), right(n), down(n) {
    std::mt19937 rng(1);
    std::uniform_int_distribution<int> data(0, 100), smooth(20, 60);
    for (std::size_t u = 0; u < n; ++u) {
      const double dx = double(u % w) - w / 2.0, dy = double(u / w) - h / 2.0;
      const bool inside = dx * dx + dy * dy < 150.0 * 150.0;
      s[u] = inside ? data(rng) + 40 : data(rng);
      t[u] = inside ? data(rng) : data(rng) + 40;
      right[u] = smooth(rng);
      down[u] = smooth(rng);
    }
  }
};

void maxflow_segmentation_grid(benchmark::State& state) {
  const SegmentationGrid d;
  const std::size_t w = d.w, n = d.n;
  int flow = 0;
  for (auto _ : state) {
    gmopt::BkMaxflow<int> g(n, 2 * n);
    for (std::size_t u = 0; u < n; ++u) {
      g.add_terminal_weights(static_cast<std::uint32_t>(u), d.s[u], d.t[u]);
      if ((u + 1) % w != 0) g.add_edge(static_cast<std::uint32_t>(u), static_cast<std::uint32_t>(u + 1), d.right[u], d.right[u]);
      if (u + w < n) g.add_edge(static_cast<std::uint32_t>(u), static_cast<std::uint32_t>(u + w), d.down[u], d.down[u]);
    }
    flow = g.maxflow();
    benchmark::DoNotOptimize(flow);
  }
  state.counters["flow"] = flow;
}

gmopt::TableModel<double> random_binary_grid(std::size_t side, double nonsubmodular_share, unsigned seed) {
  const gmopt::Graph g = gmopt::grid_graph(side, side, gmopt::Stencil::four_connected());
  gmopt::TableModelBuilder<double> b(std::vector<gmopt::Label>(g.num_nodes(), 2));
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> c(-1, 1), unit(0, 1);
  for (gmopt::NodeId u = 0; u < g.num_nodes(); ++u) b.add_unary(u, {0, c(rng)});
  for (const gmopt::Edge& e : g.edges()) {
    const double w = std::abs(c(rng));
    const bool attractive = unit(rng) >= nonsubmodular_share;
    b.add_pairwise(e.u, e.v, attractive ? std::vector<double>{0, w, w, 0} : std::vector<double>{w, 0, 0, w});
  }
  return std::move(b).build();
}

template <class M>
void run_qpbo(benchmark::State& state, const M& m) {
  gmopt::QpboResult<double> r;
  double solve_s = 0;
  for (auto _ : state) {
    r = gmopt::qpbo(m);
    solve_s += r.solve_time_s;
    benchmark::DoNotOptimize(r.lower_bound);
  }
  // The part Kolmogorov's reference figures time (Solve + weak persistencies), per run.
  state.counters["solve_ms"] = 1e3 * solve_s / static_cast<double>(state.iterations());
  state.counters["labeled_pct"] = 100.0 * static_cast<double>(r.labeled) / static_cast<double>(m.num_nodes());
  state.counters["bound"] = r.lower_bound;
  state.counters["energy"] = r.energy;
}

/// QPBO on the segmentation grid as a binary energy: label 1 (sink side) pays s, label 0 pays t, and neighbours with
/// different labels pay the smoothness weight. Submodular: QPBO labels every node and its energy is the max-flow's.
void qpbo_segmentation_grid(benchmark::State& state) {
  static const auto m = [] {
    const SegmentationGrid d;
    const gmopt::Graph g = gmopt::grid_graph(d.w, d.h, gmopt::Stencil::four_connected());
    gmopt::TableModelBuilder<double> b(std::vector<gmopt::Label>(g.num_nodes(), 2));
    for (gmopt::NodeId u = 0; u < g.num_nodes(); ++u) b.add_unary(u, {double(d.t[u]), double(d.s[u])});
    for (const gmopt::Edge& e : g.edges()) {
      const double c = e.v == e.u + 1 ? d.right[e.u] : d.down[e.u];
      b.add_pairwise(e.u, e.v, std::vector<double>{0, c, c, 0});
    }
    return std::move(b).build();
  }();
  run_qpbo(state, m);
}

void qpbo_random_grid(benchmark::State& state) {
  static std::map<int, std::unique_ptr<gmopt::TableModel<double>>> cache;
  auto& m = cache[static_cast<int>(state.range(0))];
  if (!m) m = std::make_unique<gmopt::TableModel<double>>(random_binary_grid(256, state.range(0) / 100.0, 4));
  run_qpbo(state, *m);
}

const std::string kMrf = std::string(GMOPT_SHARED_DATA_DIR) + "/mrf/";

void qpbo_instance(benchmark::State& state, const std::string& rel) {
  static std::map<std::string, std::unique_ptr<gmopt::TableModel<double>>> cache;
  auto& m = cache[rel];
  if (!m) m = std::make_unique<gmopt::TableModel<double>>(gmopt::read_uai(kMrf + rel));
  run_qpbo(state, *m);
}

/// A fully connected stage-two model like the pose CRF's: a third of the nodes are inliers of one rigid placement.
struct PoseLikeBinary {
  std::vector<std::array<double, 3>> scene, coord;
  std::vector<double> p;
  double D = 0.2, alpha = 0.2, beta = 2.0;
  std::vector<std::vector<gmopt::NodeId>> components;

  explicit PoseLikeBinary(std::size_t n, unsigned seed) : scene(n), coord(n), p(n) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> spread(0, 0.6), jitter(-0.003, 0.003), unit(0, 1), box(-0.1, 0.1);
    for (std::size_t u = 0; u < n; ++u) {
      scene[u] = {spread(rng), spread(rng) * 0.5, 1.0 + spread(rng) * 0.1};
      const bool inlier = scene[u][0] < 0.15 && unit(rng) < 0.7;
      coord[u] = inlier ? std::array<double, 3>{scene[u][0] + jitter(rng), scene[u][1] + jitter(rng), scene[u][2] - 1}
                        : std::array<double, 3>{box(rng), box(rng), box(rng)};
      p[u] = inlier ? 0.6 + 0.4 * unit(rng) : 0.7 * unit(rng);
    }
    std::vector<gmopt::NodeId> by_x(n);
    for (std::size_t u = 0; u < n; ++u) by_x[u] = static_cast<gmopt::NodeId>(u);
    std::sort(by_x.begin(), by_x.end(), [&](gmopt::NodeId a, gmopt::NodeId b) { return scene[a][0] < scene[b][0]; });
    for (std::size_t i = 0; i < n; i += 8)
      components.emplace_back(by_x.begin() + static_cast<std::ptrdiff_t>(i),
                              by_x.begin() + static_cast<std::ptrdiff_t>(std::min(n, i + 8)));
  }
  static double dist(const std::array<double, 3>& a, const std::array<double, 3>& b) {
    return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
  }
  auto model() const {
    auto unary = [this](gmopt::NodeId u, gmopt::Label l) { return l == 1 ? (1 - p[u]) * alpha : p[u] * alpha; };
    auto pairwise = [this](gmopt::NodeId u, gmopt::NodeId v, gmopt::Label a, gmopt::Label b) {
      if (a == 0 || b == 0) return 0.0;
      const double d = dist(scene[u], scene[v]);
      return d > D ? gmopt::infinity<double>() : beta * std::abs(dist(coord[u], coord[v]) - d);
    };
    return gmopt::make_functor_model(gmopt::CompleteGraph(scene.size()), std::vector<gmopt::Label>(scene.size(), 2),
                                     unary, pairwise);
  }
};

void qpbo_fully_connected_pose_like(benchmark::State& state) {
  const PoseLikeBinary data(static_cast<std::size_t>(state.range(0)), 9);
  const auto m = data.model();
  auto compatible = [&](gmopt::NodeId u, gmopt::NodeId v) { return PoseLikeBinary::dist(data.scene[u], data.scene[v]) <= data.D; };
  std::size_t whole = 0, whole_ones = 0, best = 0, best_labeled = 0, sets = 0;
  for (auto _ : state) {
    const auto r = gmopt::qpbo(m);
    whole = r.labeled;
    whole_ones = static_cast<std::size_t>(std::count(r.partial.begin(), r.partial.end(), gmopt::PartialLabel::one));
    const auto cs = gmopt::candidate_sets(data.components, compatible, gmopt::CandidateRule::guaranteed);
    const auto rs = gmopt::solve_candidate_submodels(m, cs);
    sets = cs.size();
    best = 0;
    best_labeled = 0;
    for (const auto& s : rs) {
      best = std::max(best, s.labeled_ones);
      best_labeled = std::max(best_labeled, s.labeled);
    }
    benchmark::DoNotOptimize(best);
  }
  state.counters["whole_labeled"] = static_cast<double>(whole);
  state.counters["submodels"] = static_cast<double>(sets);
  state.counters["whole_ones"] = static_cast<double>(whole_ones);
  state.counters["best_sub_labeled"] = static_cast<double>(best_labeled);
  state.counters["best_sub_ones"] = static_cast<double>(best);
}

}  // namespace

BENCHMARK(qpbo_fully_connected_pose_like)->Arg(50)->Arg(200)->Arg(500)->Unit(benchmark::kMillisecond);
BENCHMARK(maxflow_segmentation_grid)->Unit(benchmark::kMillisecond);
BENCHMARK(qpbo_segmentation_grid)->Unit(benchmark::kMillisecond);
BENCHMARK(qpbo_random_grid)->Arg(0)->Arg(10)->Arg(50)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(qpbo_instance, grid80x80_f10, std::string("uai2012-MPE/grid80x80.f10.uai.gz"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(qpbo_instance, Grids_20, std::string("uai2014-MAP/Grids_20.uai"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(qpbo_instance, rus_100_200_7_1, std::string("uai2012-MPE/rus_100_200_7_1.uai.gz"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(qpbo_instance, rus_20_40_9_3, std::string("uai2012-MPE/rus_20_40_9_3.uai.gz"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(qpbo_instance, Segmentation_12, std::string("uai2014-MAP/Segmentation_12.uai"))->Unit(benchmark::kMicrosecond);
// The other binary instances of the shared data (no reference figures given for them).
BENCHMARK_CAPTURE(qpbo_instance, Grids_26, std::string("uai2014-MAP/Grids_26.uai"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(qpbo_instance, Grids_27, std::string("uai2014-MAP/Grids_27.uai"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(qpbo_instance, MAR_Grids_12, std::string("uai2014-MAR/Grids_12.uai"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(qpbo_instance, MAR_DBN_11, std::string("uai2014-MAR/DBN_11.uai"))->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
