// Rendering, Kabsch and ICP timings on the LM-O models.
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <random>
#include <string>
#include <vector>

#include "pose/bop.hpp"
#include "pose/mesh.hpp"
#include "pose/registration.hpp"
#include "pose/render.hpp"

namespace {
const std::string kLmo = std::string(GMOPT_SHARED_DATA_DIR) + "/pose/lmo";

const pose::Dataset& dataset() {
  static const pose::Dataset d = pose::load_dataset(kLmo);
  return d;
}

/// An object's mesh, its ground-truth pose in the real frame 3 and the frame's camera.
struct ObjectInFrame3 {
  pose::Mesh mesh;
  pose::Pose pose;
  pose::Camera camera;
  explicit ObjectInFrame3(int obj) : mesh(pose::read_ply(dataset().model_path(obj))) {
    const pose::Scene scene = pose::load_scene(dataset(), 2);
    const pose::SceneFrame& f = scene.frames.at(3);
    camera = f.camera;
    for (const auto& g : f.gt)
      if (g.obj_id == obj) pose = g.pose;
  }
};

void render_model(benchmark::State& state) {
  const int obj = static_cast<int>(state.range(0));
  const ObjectInFrame3 o(obj);
  const pose::Mesh& mesh = o.mesh;
  const pose::Pose& p = o.pose;
  const pose::Camera& camera = o.camera;
  std::size_t pixels = 0;
  for (auto _ : state) {
    const pose::Rendering r = pose::render(mesh, p, camera);
    pixels = 0;
    for (auto m : r.mask.pixels) pixels += m;
    benchmark::DoNotOptimize(pixels);
  }
  state.counters["pixels"] = static_cast<double>(pixels);
  state.counters["faces"] = static_cast<double>(mesh.faces.size());
  state.SetLabel(pose::known_object_name("lmo", obj));
}

// What scoring does per hypothesis: depth and mask only, into a buffer reused from the last pose, back faces
// skipped when the mesh is closed (not the can's and the eggbox's).
void render_silhouette(benchmark::State& state) {
  const int obj = static_cast<int>(state.range(0));
  const ObjectInFrame3 o(obj);
  const pose::Mesh& mesh = o.mesh;
  const pose::Pose& p = o.pose;
  const pose::Camera& camera = o.camera;
  pose::RenderOptions opt;
  opt.coordinates = false;
  opt.color = false;
  opt.closed_orientation = pose::closed_surface_orientation(mesh);
  pose::Rendering r;
  std::size_t pixels = 0;
  for (auto _ : state) {
    pose::render_into(mesh, p, camera, opt, r);
    pixels = 0;
    for (int y = r.covered.y0; y <= r.covered.y1; ++y)
      for (int x = r.covered.x0; x <= r.covered.x1; ++x) pixels += r.mask.at(x, y);
    benchmark::DoNotOptimize(pixels);
  }
  state.counters["pixels"] = static_cast<double>(pixels);
  state.counters["faces"] = static_cast<double>(mesh.faces.size());
  state.counters["closed"] = opt.closed_orientation != 0;
  state.SetLabel(pose::known_object_name("lmo", obj));
}

pose::Pose some_pose() {
  pose::Pose p;
  p.R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  p.t = {20, -30, 900};
  return p;
}

void kabsch_points(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> c(-80, 80);
  std::vector<Eigen::Vector3d> a(n), b(n);
  const pose::Pose p = some_pose();
  for (std::size_t i = 0; i < n; ++i) {
    a[i] = {c(rng), c(rng), c(rng)};
    b[i] = p.apply(a[i]);
  }
  for (auto _ : state) benchmark::DoNotOptimize(pose::kabsch(a, b));
}

void icp_points(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const pose::Mesh eval = pose::read_ply(dataset().model_path(8, true));
  const pose::Mesh full = pose::read_ply(dataset().model_path(8));
  const pose::Pose truth = some_pose();
  std::vector<Eigen::Vector3f> scene;
  std::mt19937 rng(2);
  std::uniform_int_distribution<std::size_t> pick(0, full.vertices.size() - 1);
  for (std::size_t i = 0; i < n; ++i) scene.push_back(truth.R.cast<float>() * full.vertices[pick(rng)] + truth.t.cast<float>());
  pose::Pose start = truth;
  start.R = Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY()).toRotationMatrix() * truth.R;
  start.t += Eigen::Vector3d(5, 5, -5);
  pose::IcpResult r;
  for (auto _ : state) {
    r = pose::icp(eval.vertices, scene, start);
    benchmark::DoNotOptimize(r.residual_mm);
  }
  state.counters["iterations"] = r.iterations;
  state.counters["residual_mm"] = r.residual_mm;
}

}  // namespace

BENCHMARK(render_model)->DenseRange(1, 1)->Arg(5)->Arg(6)->Arg(8)->Arg(9)->Arg(10)->Arg(11)->Arg(12)->Unit(benchmark::kMillisecond);
BENCHMARK(render_silhouette)->DenseRange(1, 1)->Arg(5)->Arg(6)->Arg(8)->Arg(9)->Arg(10)->Arg(11)->Arg(12)->Unit(benchmark::kMicrosecond);
BENCHMARK(kabsch_points)->Arg(1000)->Arg(20000)->Unit(benchmark::kMicrosecond);
BENCHMARK(icp_points)->Arg(1000)->Arg(20000)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
