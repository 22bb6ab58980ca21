// Reading the shared real instances and solving them with ICM: the reader's throughput and the baseline solver.
#include <benchmark/benchmark.h>

#include <string>

#include "gmopt/io/uai.hpp"
#include "gmopt/solvers/icm.hpp"

namespace {
const std::string kMrf = std::string(GMOPT_SHARED_DATA_DIR) + "/mrf/";

void read_instance(benchmark::State& state, const std::string& rel) {
  std::size_t nodes = 0;
  for (auto _ : state) {
    const auto m = gmopt::read_uai(kMrf + rel);
    nodes = m.num_nodes();
    benchmark::DoNotOptimize(nodes);
  }
  state.counters["nodes"] = static_cast<double>(nodes);
}

void icm_instance(benchmark::State& state, const std::string& rel) {
  const auto m = gmopt::read_uai(kMrf + rel);
  double e = 0;
  for (auto _ : state) {
    const auto r = gmopt::icm(m);
    e = r.energy;
    benchmark::DoNotOptimize(e);
  }
  state.counters["energy"] = e;
}
}  // namespace

BENCHMARK_CAPTURE(read_instance, tsukuba, std::string("converted/tsukuba.LG.gz"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(read_instance, Grids_20, std::string("uai2014-MAP/Grids_20.uai"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(read_instance, ObjectDetection_11, std::string("uai2014-MAP/ObjectDetection_11.uai"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(icm_instance, tsukuba, std::string("converted/tsukuba.LG.gz"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(icm_instance, Grids_20, std::string("uai2014-MAP/Grids_20.uai"))->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
