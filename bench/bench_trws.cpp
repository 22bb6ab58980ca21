// TRW-S benchmarks: the pose stage-one shape (functor model), a stereo-like truncated-linear grid, and the shared
// real instances (Potts and general tables). Counters: time per iteration, bound and energy at the end, peak RSS.
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <map>
#include <memory>
#include <random>
#include <string>

#include "gmopt/graph/grid.hpp"
#include "gmopt/io/uai.hpp"
#include "gmopt/model/convert.hpp"
#include "gmopt/model/parametric_model.hpp"
#include "gmopt/solvers/trws.hpp"
#include "pose_like_model.hpp"
#include "stereo_like_model.hpp"

namespace {

double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

template <class Msg, class M>
void run_trws(benchmark::State& state, const M& m, std::size_t iterations, std::size_t extract_every = 1) {
  gmopt::TrwsParams p;
  p.max_iterations = iterations;
  p.extract_every = extract_every;
  p.bound_tolerance = -1;
  p.optimality_tolerance = -1;
  gmopt::TrwsResult<gmopt::value_type_t<M>> r;
  for (auto _ : state) {
    r = gmopt::trws<Msg>(m, p);
    benchmark::DoNotOptimize(r.lower_bound);
  }
  const double iter_time = r.history.empty() ? 0 : (r.history.back().time_s - r.setup_time_s) / static_cast<double>(r.iterations);
  state.counters["iterations"] = static_cast<double>(r.iterations);
  state.counters["ms_per_iter"] = 1e3 * iter_time;
  state.counters["setup_ms"] = 1e3 * r.setup_time_s;
  state.counters["bound"] = static_cast<double>(r.lower_bound);
  state.counters["energy"] = static_cast<double>(r.energy);
  state.counters["solver_MB"] = static_cast<double>(r.message_bytes) / (1 << 20);
  state.counters["peak_rss_MB"] = peak_rss_mb();
}

void pose_stage_one(benchmark::State& state) {
  static const auto data = gmopt::bench::make_pose_like_data(320, 240, 1);
  static const auto model = gmopt::bench::make_pose_like_model(data);
  run_trws<float>(state, model, static_cast<std::size_t>(state.range(0)), static_cast<std::size_t>(state.range(1)));
  state.counters["edges"] = static_cast<double>(model.num_edges());
}

void stereo_truncated_linear(benchmark::State& state) {
  const auto& model = gmopt::bench::stereo_like_model();
  // Arguments: iterations, messages in float (1) or double (0), extract_every.
  const auto iterations = static_cast<std::size_t>(state.range(0));
  const auto extract_every = static_cast<std::size_t>(state.range(2));
  if (state.range(1) == 0) {
    run_trws<double>(state, model, iterations, extract_every);
  } else {
    run_trws<float>(state, model, iterations, extract_every);
  }
}

const std::string kMrf = std::string(GMOPT_SHARED_DATA_DIR) + "/mrf/";

const gmopt::TableModel<double>& instance(const std::string& rel) {
  static std::map<std::string, std::unique_ptr<gmopt::TableModel<double>>> cache;
  auto& slot = cache[rel];
  if (!slot) slot = std::make_unique<gmopt::TableModel<double>>(gmopt::read_uai(kMrf + rel));
  return *slot;
}

void shared_instance(benchmark::State& state, const std::string& rel, bool general) {
  const auto& m = instance(rel);
  const auto iterations = static_cast<std::size_t>(state.range(0));
  // Second argument: extract a labelling after every iteration (1) or only after the last (0, as the reference
  // figures were taken: Kolmogorov's code computes the energy when it prints).
  const auto extract_every = static_cast<std::size_t>(state.range(1));
  if (!general) {
    static std::map<std::string, std::unique_ptr<gmopt::PottsModel<double>>> potts;
    auto& p = potts[rel];
    if (!p) {
      auto q = gmopt::as_potts(m);
      if (!q) {
        state.SkipWithError("not a Potts model");
        return;
      }
      p = std::make_unique<gmopt::PottsModel<double>>(std::move(*q));
    }
    run_trws<double>(state, *p, iterations, extract_every);
  } else {
    run_trws<double>(state, m, iterations, extract_every);
  }
}

}  // namespace

BENCHMARK(pose_stage_one)->Args({10, 1})->Args({10, 0})->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(stereo_truncated_linear)->Args({10, 0, 1})->Args({10, 1, 1})->Args({10, 1, 0})->Unit(benchmark::kMillisecond)->Iterations(2);

#define GMOPT_INSTANCE(name, rel, general)                                                                     \
  BENCHMARK_CAPTURE(shared_instance, name, std::string(rel), general)                                           \
      ->Args({10, 0})                                                                                            \
      ->Args({100, 0})                                                                                           \
      ->Args({10, 1})                                                                                            \
      ->Unit(benchmark::kMillisecond)

GMOPT_INSTANCE(tsukuba_potts, "converted/tsukuba.LG.gz", false);
GMOPT_INSTANCE(tsukuba_general, "converted/tsukuba.LG.gz", true)->Iterations(1);
GMOPT_INSTANCE(triplepoint4_potts, "converted/triplepoint4-plain-ring.LG.gz", false);
GMOPT_INSTANCE(triplepoint4_general, "converted/triplepoint4-plain-ring.LG.gz", true);
GMOPT_INSTANCE(pdb1i24, "uai2012-MPE/pdb1i24.uai.gz", true);
GMOPT_INSTANCE(cb6_1, "toulbar2/1cb6.LG.gz", true);
GMOPT_INSTANCE(Grids_20, "uai2014-MAP/Grids_20.uai", true);
GMOPT_INSTANCE(ObjectDetection_11, "uai2014-MAP/ObjectDetection_11.uai", true);
GMOPT_INSTANCE(Segmentation_11, "uai2014-MAP/Segmentation_11.uai", true);
GMOPT_INSTANCE(wcsp_13, "uai2014-MAP/wcsp_13.uai", true);

BENCHMARK_MAIN();
