// Move-making benchmarks: alpha-expansion (adaptive and full cycles), swap and fusion on the shared Potts instances;
// expansion against TRW-S on a truncated-linear stereo grid (640 x 480, 16 labels); fusion against TRW-S at equal
// time on the pose stage-one shape, where the energy is not metric. Counters: energy, cycles (passes), and for
// TRW-S its bound; each run is one whole solver call, setup included.
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>

#include "gmopt/model/parametric_model.hpp"
#include "gmopt/solvers/fusion.hpp"
#include "gmopt/solvers/move_making.hpp"
#include "gmopt/solvers/trws.hpp"
#include "pose_like_model.hpp"
#include "shared_instances.hpp"
#include "stereo_like_model.hpp"

namespace {

using gmopt::bench::potts_instance;

template <class R>
void report(benchmark::State& state, const R& r) {
  state.counters["energy"] = static_cast<double>(r.energy);
  state.counters["cycles"] = static_cast<double>(r.iterations);
}

/// Which move solver: 0 expansion (adaptive cycles), 1 expansion (full cycles), 2 swap, 3 fusion (alpha proposals).
template <class M>
void run_moves(benchmark::State& state, const M& m, int solver) {
  gmopt::MoveParams p;
  p.adaptive_cycles = solver == 0;
  gmopt::MoveResult<gmopt::value_type_t<M>> r;
  for (auto _ : state) {
    if (solver <= 1) r = gmopt::alpha_expansion(m, p);
    else if (solver == 2) r = gmopt::alpha_beta_swap(m, p);
    else r = gmopt::fusion_moves(m);
    benchmark::DoNotOptimize(r.energy);
  }
  report(state, r);
}

void shared_instance(benchmark::State& state, const std::string& rel) {
  run_moves(state, potts_instance(rel), static_cast<int>(state.range(0)));
}

/// TRW-S for `iterations`, every one of them (no early stop), extracting at the end as Kolmogorov's code is timed.
gmopt::TrwsParams trws_params(std::size_t iterations) {
  gmopt::TrwsParams p;
  p.max_iterations = iterations;
  p.extract_every = 0;
  p.bound_tolerance = -1;
  p.optimality_tolerance = -1;
  return p;
}

template <class Msg, class M>
void run_trws(benchmark::State& state, const M& m, const gmopt::TrwsParams& p) {
  gmopt::TrwsResult<gmopt::value_type_t<M>> r;
  for (auto _ : state) {
    r = gmopt::trws<Msg>(m, p);
    benchmark::DoNotOptimize(r.energy);
  }
  report(state, r);
  state.counters["bound"] = static_cast<double>(r.lower_bound);
}

/// TRW-S on the same instance in the same run: the yardstick that makes figures taken in different phases of a
/// virtual machine comparable.
void shared_instance_trws(benchmark::State& state, const std::string& rel) {
  run_trws<double>(state, potts_instance(rel), trws_params(static_cast<std::size_t>(state.range(0))));
}

const gmopt::TruncatedLinearModel<double>& stereo() { return gmopt::bench::stereo_like_model(); }

void stereo_expansion(benchmark::State& state) { run_moves(state, stereo(), 0); }

void stereo_trws(benchmark::State& state) {
  run_trws<float>(state, stereo(), trws_params(static_cast<std::size_t>(state.range(0))));
}

const auto& pose_model() {
  static const auto data = gmopt::bench::make_pose_like_data(320, 240, 1);
  static const auto model = gmopt::bench::make_pose_like_model(data);
  return model;
}

/// The pose shape: TRW-S for 10 iterations (the pipeline's setting), and fusion given the time TRW-S took
/// (measured once, before the timed runs; fusion checks it after every fusion), so the energies compare at equal
/// time.
gmopt::TrwsParams pose_trws_params() {
  gmopt::TrwsParams p = trws_params(10);  // all 10 iterations, as the pipeline runs them
  p.extract_every = 1;                    // and, as there, a labelling from each
  return p;
}

void pose_trws(benchmark::State& state) { run_trws<float>(state, pose_model(), pose_trws_params()); }

void pose_fusion(benchmark::State& state) {
  static const double budget = gmopt::trws<float>(pose_model(), pose_trws_params()).time_s;
  // Argument 0: alpha proposals only; 1: the labellings of up to 10 TRW-S iterations fused as they come, then
  // alpha proposals, all within TRW-S's time (TRW-S stops early when the fusions have used it up); 2: one TRW-S
  // iteration's labelling fused, no alpha proposals (how soon fusion reaches TRW-S's energy).
  gmopt::FusionParams p;
  p.trws_iterations = state.range(0) == 1 ? 10 : state.range(0) == 2 ? 1 : 0;
  p.alpha_proposals = state.range(0) != 2;
  p.time_limit_s = budget;
  gmopt::MoveResult<float> r;
  for (auto _ : state) {
    r = gmopt::fusion_moves(pose_model(), p);
    benchmark::DoNotOptimize(r.energy);
  }
  report(state, r);
  state.counters["budget_s"] = budget;
}

}  // namespace

// Argument: 0 expansion (adaptive), 1 expansion (full cycles), 2 swap, 3 fusion.
BENCHMARK_CAPTURE(shared_instance, tsukuba, std::string("converted/tsukuba.LG.gz"))
    ->DenseRange(0, 3)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(shared_instance_trws, tsukuba, std::string("converted/tsukuba.LG.gz"))
    ->Arg(100)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(shared_instance, triplepoint4, std::string("converted/triplepoint4-plain-ring.LG.gz"))
    ->DenseRange(0, 3)->Unit(benchmark::kMillisecond);
BENCHMARK(stereo_expansion)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(stereo_trws)->Arg(10)->Arg(100)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(pose_trws)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(pose_fusion)->DenseRange(0, 2)->Unit(benchmark::kMillisecond)->Iterations(2);

BENCHMARK_MAIN();
