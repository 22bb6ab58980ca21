// The pipeline's stages on LM-O frame 3: forest prediction of a 640 x 480 frame (all its trees, 8 objects, on 1 and
// 2 threads), the CRF pipeline and the RANSAC baseline per object on oracle predictions at 10 % inliers.
// The forest is read from $POSE_BENCH_FOREST (e.g. build/lmo.forest, which scripts/run.sh trains); without it a
// reduced forest (40 composite scenes, depth 14) is trained first on the shared backgrounds (the label says which).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "pose/bop.hpp"
#include "pose/crf.hpp"
#include "pose/forest.hpp"
#include "pose/frame.hpp"
#include "pose/predictor.hpp"
#include "pose/ransac.hpp"

namespace {
const std::string kLmo = std::string(GMOPT_SHARED_DATA_DIR) + "/pose/lmo";
const std::string kBackgrounds = std::string(GMOPT_SHARED_DATA_DIR) + "/backgrounds";

const pose::Dataset& dataset() {
  static const pose::Dataset d = pose::load_dataset(kLmo);
  return d;
}
const pose::Frame& frame3() {
  static const pose::Frame f = pose::load_frame(dataset(), pose::load_scene(dataset(), 2), 3);
  return f;
}
const char* forest_source() { return std::getenv("POSE_BENCH_FOREST"); }
const pose::Forest& forest() {
  static const pose::Forest f = [] {
    if (const char* path = forest_source()) return pose::Forest::load(path);
    pose::ForestParams p;
    p.backgrounds = kBackgrounds;
    p.train_frames = 40;
    p.max_depth = 14;
    return pose::train_forest(dataset(), p);
  }();
  return f;
}

void forest_predict(benchmark::State& state) {
  const pose::Forest& f = forest();
  std::vector<pose::ObjectPrediction> out;
  f.predict(frame3(), f.objects, out, static_cast<int>(state.range(0)));  // buffers allocated once, as in a run
  for (auto _ : state) {
    f.predict(frame3(), f.objects, out, static_cast<int>(state.range(0)));
    benchmark::DoNotOptimize(out.data());
  }
  std::size_t nodes = 0;
  for (const auto& t : f.trees) nodes += t.nodes.size();
  state.counters["nodes"] = static_cast<double>(nodes);
  state.SetLabel(std::string(forest_source() ? "forest from $POSE_BENCH_FOREST" : "reduced forest (40 frames, depth 14)") +
                 ", " + std::to_string(f.objects.size()) + " objects");
}

/// crf: the CRF pipeline (else RANSAC); cached: stage one's tables computed once at TRW-S's setup
/// (CrfParams::table_cache_bytes) rather than each message by the cost's own kernel (the default); grow: stage
/// three's second hypothesis per set by inlier growth (CrfParams::grow_inliers, the default; false: the paper's).
template <bool crf, bool cached = false, bool grow = true>
void estimate(benchmark::State& state) {
  const int obj = static_cast<int>(state.range(0));
  pose::OracleParams op;
  op.inlier_ratio = 0.1;
  pose::OraclePredictor oracle(dataset(), op);
  const pose::ObjectPrediction pred = oracle.predict(frame3(), {obj})[0];
  const pose::ObjectModel model = pose::load_object_model(dataset(), obj);
  pose::PoseEstimate e;
  pose::CrfParams params;
  if (cached) params.table_cache_bytes = std::size_t{1} << 30;
  params.grow_inliers = grow;
  for (auto _ : state) {
    e = crf ? pose::estimate_crf(frame3(), pred, model, params) : pose::estimate_ransac(frame3(), pred, model);
    benchmark::DoNotOptimize(e.score);
  }
  state.counters["stage1_ms"] = 1e3 * e.times.stage_one_s;
  state.counters["stage2_ms"] = 1e3 * e.times.stage_two_s;
  state.counters["stage3_ms"] = 1e3 * e.times.stage_three_s;
  state.counters["nodes"] = static_cast<double>(e.graph_nodes);
  state.counters["hypotheses"] = static_cast<double>(e.hypotheses);
  state.SetLabel(dataset().object_name(obj) + (e.pose ? "" : " (no pose)"));
}

}  // namespace

BENCHMARK(forest_predict)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(estimate, true)->Arg(1)->Arg(5)->Arg(6)->Arg(8)->Arg(9)->Arg(10)->Arg(11)->Arg(12)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(estimate, true, true)->Arg(1)->Arg(5)->Arg(6)->Arg(8)->Arg(9)->Arg(10)->Arg(11)->Arg(12)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(estimate, true, false, false)->Arg(1)->Arg(5)->Arg(6)->Arg(8)->Arg(9)->Arg(10)->Arg(11)->Arg(12)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(estimate, false)->Arg(1)->Arg(5)->Arg(6)->Arg(8)->Arg(9)->Arg(10)->Arg(11)->Arg(12)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
