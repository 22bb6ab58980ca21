// Geometry of the pose application: rendering against back-projection, the real frame 3 against its measured depth,
// Kabsch and ICP recovering known poses, and overlays.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <vector>

#include "pose/bop.hpp"
#include "pose/depth.hpp"
#include "pose/error.hpp"
#include "pose/image.hpp"
#include "pose/mesh.hpp"
#include "pose/overlay.hpp"
#include "pose/registration.hpp"
#include "pose/render.hpp"
#include "pose/synth.hpp"
#include "test_support.hpp"

using namespace pose;
using pose::test::kLmo;
namespace fs = std::filesystem;

namespace {
Pose random_pose(std::mt19937& rng) {
  std::uniform_real_distribution<double> a(-M_PI, M_PI), c(-100, 100);
  Pose p;
  p.R = (Eigen::AngleAxisd(a(rng), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(a(rng) / 2, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(a(rng), Eigen::Vector3d::UnitX()))
            .toRotationMatrix();
  p.t = {c(rng), c(rng), 800 + c(rng)};
  return p;
}
}  // namespace

TEST(Render, DepthBackProjectsOntoTheRenderedCoordinates) {
  const Dataset d = load_dataset(kLmo);
  const Mesh mesh = read_ply(d.model_path(5));
  const Scene s = load_scene(d, 2);
  const SceneFrame& f = s.frames.at(3);
  const Pose gt = f.gt[1].pose;  // can
  const Rendering r = render(mesh, gt, f.camera);
  DepthImage depth;
  depth.width = r.depth.width;
  depth.height = r.depth.height;
  depth.pixels.resize(r.depth.pixels.size());
  std::size_t seen = 0;
  double worst = 0;
  const Image<Eigen::Vector3f> pts = [&] {
    // Back-project the float depth directly (no 1 mm quantisation) for the check.
    Image<Eigen::Vector3f> out;
    out.width = r.depth.width;
    out.height = r.depth.height;
    out.pixels.resize(r.depth.pixels.size());
    for (int v = 0; v < out.height; ++v)
      for (int u = 0; u < out.width; ++u) {
        const float z = r.depth.at(u, v);
        out.at(u, v) = Eigen::Vector3f(float((u - f.camera.cx) * z / f.camera.fx), float((v - f.camera.cy) * z / f.camera.fy), z);
      }
    return out;
  }();
  for (std::size_t i = 0; i < r.mask.pixels.size(); ++i) {
    if (!r.mask.pixels[i]) continue;
    ++seen;
    const Eigen::Vector3d model_point = r.coordinates.pixels[i].cast<double>();
    worst = std::max(worst, (gt.apply(model_point) - pts.pixels[i].cast<double>()).norm());
  }
  EXPECT_GT(seen, 3000u);   // the can covers about 4300 pixels in frame 3
  EXPECT_LT(worst, 0.05);   // the coordinate seen at a pixel is the surface point behind that pixel
}

TEST(Render, IntoAReusedBufferEqualsAFreshRenderingWhateverCameBefore) {
  const Dataset d = load_dataset(kLmo);
  const Scene s = load_scene(d, 2);
  const SceneFrame& f = s.frames.at(3);
  const Mesh can = read_ply(d.model_path(5)), driller = read_ply(d.model_path(8));
  Pose left = f.gt[1].pose, behind = f.gt[1].pose;
  left.t.x() -= 350;   // partly out of the image on the left
  behind.t.z() = -500;  // behind the camera: nothing is drawn
  const Camera small = pose::test::scaled_camera(f.camera, 0.5);  // half the resolution, the same view
  const RenderOptions all, coordinates_only{true, false}, color_only{false, true}, depth_only{false, false};
  struct Step {
    const Mesh* mesh;
    Pose pose;
    Camera camera;
    RenderOptions options;
  };
  const Pose driller_gt = f.gt[3].pose;
  const std::vector<Step> steps = {{&can, f.gt[1].pose, f.camera, all},   {&driller, driller_gt, f.camera, coordinates_only},
                                   {&can, left, f.camera, color_only},    {&can, behind, f.camera, depth_only},
                                   {&driller, driller_gt, f.camera, all}, {&can, f.gt[1].pose, small, all},
                                   {&driller, driller_gt, f.camera, all}};
  Rendering reused;
  for (std::size_t k = 0; k < steps.size(); ++k) {
    const Step& st = steps[k];
    render_into(*st.mesh, st.pose, st.camera, st.options, reused);
    const Rendering fresh = render(*st.mesh, st.pose, st.camera, st.options);
    EXPECT_EQ(reused.depth.width, st.camera.width) << k;
    EXPECT_EQ(reused.depth.height, st.camera.height) << k;
    EXPECT_EQ(reused.depth.pixels, fresh.depth.pixels) << k;
    EXPECT_EQ(reused.mask.pixels, fresh.mask.pixels) << k;
    EXPECT_TRUE(reused.coordinates.pixels == fresh.coordinates.pixels) << k;
    EXPECT_EQ(reused.coordinates.pixels.empty(), !st.options.coordinates) << k;
    EXPECT_EQ(reused.color.pixels.size(), fresh.color.pixels.size()) << k;
    EXPECT_TRUE(std::equal(reused.color.pixels.begin(), reused.color.pixels.end(), fresh.color.pixels.begin(),
                           [](const Rgb& a, const Rgb& b) { return a.r == b.r && a.g == b.g && a.b == b.b; }))
        << k;
    // The covered box holds every covered pixel.
    std::size_t covered = 0, outside = 0;
    for (int y = 0; y < fresh.mask.height; ++y)
      for (int x = 0; x < fresh.mask.width; ++x) {
        if (!fresh.mask.at(x, y)) continue;
        ++covered;
        const PixelBox& b = reused.covered;
        outside += x < b.x0 || x > b.x1 || y < b.y0 || y > b.y1;
      }
    EXPECT_EQ(outside, 0u) << k;
    EXPECT_EQ(covered == 0, reused.covered.empty()) << k;
    if (k == 3) {
      EXPECT_EQ(covered, 0u);  // behind the camera
    } else {
      EXPECT_GT(covered, 500u) << k;
    }
  }
}

namespace {
/// A cube of side 2 s around the origin, its faces counter-clockwise seen from outside.
Mesh cube(float s = 40) {
  Mesh m;
  for (int i = 0; i < 8; ++i) m.vertices.emplace_back(i & 1 ? s : -s, i & 2 ? s : -s, i & 4 ? s : -s);
  m.faces = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
             {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}
}  // namespace

TEST(Mesh, ClosedSurfaceOrientationAcceptsOnlyClosedConsistentlyWoundSurfaces) {
  const Mesh closed = cube();
  EXPECT_EQ(closed_surface_orientation(closed), 1);
  Mesh reversed = closed;
  for (auto& f : reversed.faces) std::swap(f[1], f[2]);
  EXPECT_EQ(closed_surface_orientation(reversed), -1);
  Mesh two = closed;  // two disjoint closed surfaces are one closed surface
  for (const auto& f : closed.faces) two.faces.push_back({f[0] + 8, f[1] + 8, f[2] + 8});
  for (const auto& v : closed.vertices) two.vertices.push_back(v + Eigen::Vector3f(200, 0, 0));
  EXPECT_EQ(closed_surface_orientation(two), 1);

  Mesh hole = closed;
  hole.faces.pop_back();
  Mesh flipped = closed;
  std::swap(flipped.faces[4][1], flipped.faces[4][2]);
  Mesh repeated = closed;
  repeated.faces.push_back(closed.faces[0]);
  Mesh degenerate = closed;
  degenerate.faces.push_back({3, 3, 5});
  Mesh seam = closed;  // vertex 7 duplicated for one of its faces: geometrically closed, topologically open
  seam.vertices.push_back(seam.vertices[7]);
  seam.faces[3][1] = 8;
  Mesh flat = closed;  // closed and consistent, but of no volume
  for (auto& v : flat.vertices) v.z() = 0;
  const Mesh empty;
  const std::vector<const Mesh*> open = {&hole, &flipped, &repeated, &degenerate, &seam, &flat, &empty};
  for (std::size_t k = 0; k < open.size(); ++k) EXPECT_EQ(closed_surface_orientation(*open[k]), 0) << k;

  // Six of the LM-O models are closed; the can's and the eggbox's meshes have open edges.
  const Dataset d = load_dataset(kLmo);
  for (const int obj : {1, 6, 8, 9, 11, 12}) EXPECT_EQ(closed_surface_orientation(read_ply(d.model_path(obj))), 1) << obj;
  for (const int obj : {5, 10}) EXPECT_EQ(closed_surface_orientation(read_ply(d.model_path(obj))), 0) << obj;
}

TEST(Render, SkippingTheBackFacesOfAClosedSurfaceChangesNoPixel) {
  const Dataset d = load_dataset(kLmo);
  const Scene s = load_scene(d, 2);
  const SceneFrame& f = s.frames.at(3);
  std::mt19937 rng(11);
  for (const int obj : {1, 8}) {  // ape, driller
    const Mesh mesh = read_ply(d.model_path(obj));
    ASSERT_EQ(closed_surface_orientation(mesh), 1);
    std::vector<Pose> poses;
    for (const GtInstance& g : f.gt)
      if (g.obj_id == obj) poses.push_back(g.pose);
    for (int k = 0; k < 20; ++k) poses.push_back(random_pose(rng));
    Pose off = poses.front();
    off.t.x() -= 330;  // partly out of the image
    poses.push_back(off);
    std::size_t pixels = 0, differ_wrong_sign = 0;
    for (const RenderOptions& base : {RenderOptions{false, false}, RenderOptions{true, true}}) {
      RenderOptions culled = base, wrong = base;
      culled.closed_orientation = 1;
      wrong.closed_orientation = -1;  // keeps the back faces only: must show the far side
      Rendering all, front, back;
      for (std::size_t k = 0; k < poses.size(); ++k) {
        render_into(mesh, poses[k], f.camera, base, all);
        render_into(mesh, poses[k], f.camera, culled, front);
        EXPECT_EQ(all.mask.pixels, front.mask.pixels) << obj << " pose " << k;
        EXPECT_EQ(all.depth.pixels, front.depth.pixels) << obj << " pose " << k;
        EXPECT_TRUE(all.coordinates.pixels == front.coordinates.pixels) << obj << " pose " << k;
        for (const auto m : all.mask.pixels) pixels += m;
        render_into(mesh, poses[k], f.camera, wrong, back);
        for (std::size_t i = 0; i < back.depth.pixels.size(); ++i)
          differ_wrong_sign += all.mask.pixels[i] && back.depth.pixels[i] > all.depth.pixels[i] + 1;
      }
    }
    EXPECT_GT(pixels, 2 * 22 * 800u) << obj;          // the poses show the object
    EXPECT_GT(differ_wrong_sign, pixels / 2) << obj;  // and the far side lies behind nearly every pixel
  }
}

// Acceptance: each of the 8 objects rendered at its ground-truth pose agrees with the real measured depth of frame 3.
TEST(Render, GroundTruthRenderingsAgreeWithTheMeasuredDepthOfFrame3) {
  const Dataset d = load_dataset(kLmo);
  const Scene s = load_scene(d, 2);
  const SceneFrame& f = s.frames.at(3);
  const DepthImage measured = read_depth_png(d.depth_path(2, 3));
  ASSERT_EQ(f.gt.size(), 8u);
  for (const GtInstance& g : f.gt) {
    const Mesh mesh = read_ply(d.model_path(g.obj_id));
    const Rendering r = render(mesh, g.pose, f.camera, RenderOptions{false, false});
    std::vector<double> diffs;
    for (std::size_t i = 0; i < r.mask.pixels.size(); ++i) {
      if (!r.mask.pixels[i] || measured.pixels[i] == 0) continue;
      const double m = measured.pixels[i] * f.camera.depth_scale, e = r.depth.pixels[i];
      if (e > m + 15) continue;  // occluded by something in front (bop_toolkit's visibility test, delta 15 mm)
      diffs.push_back(std::abs(m - e));
    }
    ASSERT_GT(diffs.size(), 50u) << load_dataset(kLmo).object_name(g.obj_id);
    std::nth_element(diffs.begin(), diffs.begin() + static_cast<std::ptrdiff_t>(diffs.size() / 2), diffs.end());
    const double median = diffs[diffs.size() / 2];
    std::printf("%-12s median |measured - rendered| = %5.2f mm over %zu visible pixels\n", load_dataset(kLmo).object_name(g.obj_id).c_str(),
                median, diffs.size());
    EXPECT_LT(median, 10.0) << load_dataset(kLmo).object_name(g.obj_id) << ": median |measured - rendered| " << median << " mm over "
                            << diffs.size() << " pixels";
  }
}

TEST(Kabsch, RecoversRandomPosesWeightsAndRejectsDegenerateInput) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> c(-50, 50);
  for (int trial = 0; trial < 200; ++trial) {
    const Pose truth = random_pose(rng);
    std::vector<Eigen::Vector3d> model(3 + trial % 20), scene;
    for (auto& p : model) p = {c(rng), c(rng), c(rng)};
    for (const auto& p : model) scene.push_back(truth.apply(p));
    std::vector<double> w(model.size(), 1.0);
    // Outliers with zero weight must not matter.
    model.push_back({1000, 0, 0});
    scene.push_back({-1000, 5, 5});
    w.push_back(0.0);
    const auto est = kabsch(model, scene, w);
    ASSERT_TRUE(est.has_value());
    EXPECT_NEAR((est->R - truth.R).norm(), 0, 1e-9) << "trial " << trial;
    EXPECT_NEAR((est->t - truth.t).norm(), 0, 1e-7);
    EXPECT_NEAR(est->R.determinant(), 1, 1e-12);
  }
  // A mirrored point set: the best proper rotation, never a reflection.
  const std::vector<Eigen::Vector3d> a = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}};
  std::vector<Eigen::Vector3d> b;
  for (const auto& p : a) b.push_back({-p.x(), p.y(), p.z()});
  const auto m = kabsch(a, b);
  ASSERT_TRUE(m.has_value());
  EXPECT_NEAR(m->R.determinant(), 1, 1e-12);
  EXPECT_FALSE(kabsch({{0, 0, 0}, {1, 1, 1}}, {{0, 0, 0}, {1, 1, 1}}).has_value());                       // 2 points
  EXPECT_FALSE(kabsch({{0, 0, 0}, {1, 1, 1}, {2, 2, 2}}, {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}}).has_value());  // collinear
}

TEST(Icp, RefinesAPerturbedPoseFromASubsetOfPoints) {
  const Dataset d = load_dataset(kLmo);
  const Mesh eval = read_ply(d.model_path(8, true));  // driller
  std::mt19937 rng(2);
  for (bool plane : {false, true}) {
    for (int trial = 0; trial < 5; ++trial) {
      const Pose truth = random_pose(rng);
      // The scene: a third of the model's points (one side), in the camera frame, with their normals.
      const Mesh full = read_ply(d.model_path(8));
      std::vector<Eigen::Vector3f> scene, normals;
      for (std::size_t i = 0; i < full.vertices.size(); i += 3) {
        scene.push_back((truth.R.cast<float>() * full.vertices[i] + truth.t.cast<float>()));
        normals.push_back(truth.R.cast<float>() * full.normals[i]);
      }
      Pose start = truth;
      start.R = Eigen::AngleAxisd(0.08, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix() * truth.R;
      start.t += Eigen::Vector3d(6, -4, 8);
      IcpParams p;
      p.point_to_plane = plane;
      p.max_iterations = 60;
      p.trim_fraction = 0.9;
      const IcpResult r = icp(eval.vertices, scene, start, p, normals);
      double err = 0;
      for (const auto& v : eval.vertices) err = std::max(err, (r.pose.apply(v.cast<double>()) - truth.apply(v.cast<double>())).norm());
      EXPECT_LT(err, 3.0) << (plane ? "point-to-plane" : "point-to-point") << " trial " << trial;
      EXPECT_GT(r.inliers, scene.size() * 9 / 10);
      EXPECT_LT(r.residual_mm, 3.0);
    }
  }
}

TEST(Icp, AModelIndexedOnceServesEveryRefinementAndFindsTheNearestPoint) {
  const Dataset d = load_dataset(kLmo);
  const Mesh eval = read_ply(d.model_path(1, true));  // ape
  const IcpModel model(eval.vertices);
  const IcpModel copy = model;  // shares the index
  ASSERT_EQ(model.points().size(), eval.vertices.size());
  EXPECT_EQ(&copy.points(), &model.points());
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> coord(-80.0f, 80.0f);
  for (int q = 0; q < 300; ++q) {  // nearest() against a scan of all points, near and far from the cloud
    const Eigen::Vector3f x(coord(rng), coord(rng), coord(rng) * (q % 3 == 0 ? 4.0f : 1.0f));
    float best = std::numeric_limits<float>::infinity();
    for (const auto& v : eval.vertices) best = std::min(best, (v - x).squaredNorm());
    const auto [index, d2] = copy.nearest(x);
    ASSERT_LT(index, eval.vertices.size());
    EXPECT_EQ(d2, best);
    EXPECT_EQ((eval.vertices[index] - x).squaredNorm(), d2);
  }
  EXPECT_EQ(IcpModel().points().size(), 0u);
  EXPECT_EQ(IcpModel().nearest(Eigen::Vector3f::Zero()).second, std::numeric_limits<float>::infinity());
  // Several refinements against one index give what each gets with the points alone.
  for (int trial = 0; trial < 4; ++trial) {
    const Pose truth = random_pose(rng);
    std::vector<Eigen::Vector3f> scene;
    for (std::size_t i = trial; i < eval.vertices.size(); i += 4) scene.push_back(truth.R.cast<float>() * eval.vertices[i] + truth.t.cast<float>());
    Pose start = truth;
    start.t += Eigen::Vector3d(3, -2, 4);
    const IcpResult shared = icp(model, scene, start), alone = icp(eval.vertices, scene, start);
    EXPECT_TRUE(shared.pose.R == alone.pose.R && shared.pose.t == alone.pose.t) << trial;  // the same, bit for bit
    EXPECT_EQ(shared.inliers, alone.inliers);
    EXPECT_EQ(shared.iterations, alone.iterations);
    EXPECT_LT((shared.pose.t - truth.t).norm(), 1.0) << trial;
  }
  EXPECT_EQ(icp(IcpModel(), {{1, 2, 3}}, Pose{}).iterations, 0);  // no model points: the start, untouched
}

TEST(Overlay, ContoursAndCoordinateImagesAreWritten) {
  const Dataset d = load_dataset(kLmo);
  const Scene s = load_scene(d, 2);
  const SceneFrame& f = s.frames.at(3);
  RgbImage rgb = read_rgb_png(d.rgb_path(2, 3));
  const RgbImage before = rgb;
  const Mesh mesh = read_ply(d.model_path(8));
  const Rendering r = render(mesh, f.gt[3].pose, f.camera);
  draw_contour(rgb, r.mask, Rgb{0, 0, 255});
  std::size_t changed = 0;
  for (std::size_t i = 0; i < rgb.pixels.size(); ++i) changed += rgb.pixels[i].b != before.pixels[i].b;
  EXPECT_GT(changed, 200u);
  const auto& info = d.models.at(8);
  const RgbImage coords = coordinates_image(r.coordinates, r.mask, info.min.cast<float>(), info.size.cast<float>());
  const fs::path dir = fs::temp_directory_path() / "pose_app_test";
  fs::create_directories(dir);
  draw_contour(rgb, r.mask, Rgb{0, 255, 0}, 1);  // an estimate's contour in green over the ground truth's
  write_rgb_png((dir / "overlay.png").string(), rgb);
  // Probability maps: p in [0, 1] as grey levels, clamped outside.
  Image<float> prob;
  prob.width = 3;
  prob.height = 1;
  prob.pixels = {0.0f, 0.5f, 2.0f};
  const RgbImage grey = probability_image(prob);
  EXPECT_EQ(grey.pixels[0].r, 0);
  EXPECT_EQ(grey.pixels[1].g, 127);
  EXPECT_EQ(grey.pixels[2].b, 255);
  write_rgb_png((dir / "coords.png").string(), coords);
  EXPECT_EQ(read_rgb_png((dir / "coords.png").string()).width, 640);
}

namespace {
std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}
/// Parameters for synthesising `frames` scenes of `kind` from LM-O into a fresh temporary directory `name`.
SynthParams fresh_synth(const std::string& name, const std::string& kind, int frames, unsigned seed) {
  const fs::path out = fs::temp_directory_path() / name;
  fs::remove_all(out);
  SynthParams p;
  p.source = kLmo;
  p.out = out.string();
  p.kind = kind;
  p.frames = frames;
  p.seed = seed;
  return p;
}
}  // namespace

TEST(Synth, LmoPosesScenesAreConsistentAndDeterministic) {
  const fs::path a = fs::temp_directory_path() / "pose_app_synth_a", b = fs::temp_directory_path() / "pose_app_synth_b";
  fs::remove_all(a);
  fs::remove_all(b);
  SynthParams p;
  p.source = kLmo;
  p.out = a.string();
  p.frames = 3;
  p.seed = 7;
  EXPECT_EQ(synthesize(p), 3);
  p.out = b.string();
  synthesize(p);
  const Dataset src = load_dataset(kLmo);
  const Dataset syn = load_dataset(a.string());
  const Scene real = load_scene(src, 2), made = load_scene(syn, 2);
  ASSERT_EQ(made.frames.size(), 3u);
  std::vector<double> errors;
  for (const auto& [im, f] : made.frames) {
    EXPECT_EQ(file_bytes(syn.rgb_path(2, im)), file_bytes(load_dataset(b.string()).rgb_path(2, im)));  // same seed
    const SceneFrame& r = real.frames.at(im);
    ASSERT_EQ(f.gt.size(), r.gt.size());
    const DepthImage depth = read_depth_png(syn.depth_path(2, im));
    const auto points = back_project(depth, f.camera);
    for (std::size_t i = 0; i < f.gt.size(); ++i) {
      EXPECT_EQ(f.gt[i].obj_id, r.gt[i].obj_id);
      EXPECT_NEAR((f.gt[i].pose.t - r.gt[i].pose.t).norm(), 0, 1e-6);
      EXPECT_GE(f.gt_info[i].visib_fract, 0.0);
      EXPECT_LE(f.gt_info[i].visib_fract, 1.0);
      char stem[32];
      std::snprintf(stem, sizeof stem, "/coords/%06d_%06d.png", im, static_cast<int>(i));
      Image<std::uint8_t> mask;
      const auto coords = read_coords_png(made.dir + stem, syn.models.at(f.gt[i].obj_id).min, &mask);
      for (std::size_t k = 0; k < mask.pixels.size(); ++k)
        if (mask.pixels[k] && points.pixels[k].allFinite())
          errors.push_back((f.gt[i].pose.apply(coords.pixels[k].cast<double>()) - points.pixels[k].cast<double>()).norm());
    }
  }
  ASSERT_GT(errors.size(), 5000u);
  std::nth_element(errors.begin(), errors.begin() + static_cast<std::ptrdiff_t>(errors.size() / 2), errors.end());
  // The stored coordinate of a visible pixel, moved by the ground truth, lands on the noisy measured point.
  EXPECT_LT(errors[errors.size() / 2], 3.0);
}

TEST(Synth, RandomScenesReachTheRequestedOcclusion) {
  SynthParams p = fresh_synth("pose_app_synth_r", "random", 4, 11);
  p.occlusion = 0.5;
  EXPECT_EQ(synthesize(p), 4);
  const Scene s = load_scene(load_dataset(p.out), 1);
  double sum = 0;
  int n = 0;
  for (const auto& [im, f] : s.frames)
    for (const auto& info : f.gt_info) {
      sum += info.visib_fract;
      ++n;
    }
  ASSERT_GT(n, 0);
  EXPECT_LT(sum / n, 0.65);
  EXPECT_GT(sum / n, 0.05);
  p.kind = "nonsense";
  EXPECT_THROW(synthesize(p), DataError);
}

TEST(Synth, TabletopScenesStandTheObjectsUprightApartAndSeenFromAbove) {
  const SynthParams p = fresh_synth("pose_app_synth_t", "tabletop", 12, 5);
  EXPECT_EQ(synthesize(p), 12);
  const Dataset d = load_dataset(p.out);
  const Scene s = load_scene(d, 1);
  int several = 0;
  for (const auto& [im, f] : s.frames) {
    ASSERT_FALSE(f.gt.empty());
    const Eigen::Vector3d up = f.gt.front().pose.R.col(2);
    several += f.gt.size() > 1;
    for (std::size_t i = 0; i < f.gt.size(); ++i) {
      const Pose& pi = f.gt[i].pose;
      // Every object's z axis is the same table normal, 10 to 80 degrees above the plane normal to the optical axis.
      EXPECT_GT(pi.R.col(2).dot(up), 1 - 1e-9) << "frame " << im;
      const double elevation = std::asin(-up.z()) * 180 / M_PI;
      EXPECT_GE(elevation, 10 - 1e-6) << "frame " << im;
      EXPECT_LE(elevation, 80 + 1e-6) << "frame " << im;
      // The bases lie in one plane: the height of each base along the normal is the same.
      const double base_i = up.dot(pi.t) + d.models.at(f.gt[i].obj_id).min.z();
      const double base_0 = up.dot(f.gt.front().pose.t) + d.models.at(f.gt.front().obj_id).min.z();
      EXPECT_NEAR(base_i, base_0, 1e-6) << "frame " << im;
      for (std::size_t j = 0; j < i; ++j)
        EXPECT_GT((pi.t - f.gt[j].pose.t).norm(),
                  0.5 * (d.models.at(f.gt[i].obj_id).diameter + d.models.at(f.gt[j].obj_id).diameter))
            << "frame " << im << ": objects " << i << " and " << j << " intersect";
    }
  }
  EXPECT_GT(several, 3);  // the apartness check was exercised
}

TEST(Depth, BackProjectionAndNormalsOfAPlane) {
  // A tilted plane z = 800 + 0.5 x (camera frame, mm) seen by the LM-O camera.
  const Dataset d = load_dataset(kLmo);
  const Camera& cam = d.camera;
  DepthImage depth;
  depth.width = cam.width;
  depth.height = cam.height;
  depth.pixels.resize(static_cast<std::size_t>(cam.width) * cam.height);
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      // Solve z = 800 + 0.5 X with X = (u - cx) z / fx.
      const double z = 800.0 / (1.0 - 0.5 * (u - cam.cx) / cam.fx);
      depth.at(u, v) = static_cast<std::uint16_t>(std::lround(z));
    }
  depth.at(10, 10) = 0;  // a hole
  const auto pts = back_project(depth, cam);
  EXPECT_FALSE(pts.at(10, 10).allFinite());
  const Eigen::Vector3f p = pts.at(400, 300);
  EXPECT_NEAR(p.z(), 800 + 0.5 * p.x(), 1.0);  // 1 mm depth steps
  EXPECT_NEAR(p.x(), (400 - cam.cx) * p.z() / cam.fx, 1e-3);
  // Normals of the exact plane (1 mm depth steps over a 2-pixel baseline would tilt them by several degrees).
  Image<Eigen::Vector3f> exact = pts;
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      const double z = 800.0 / (1.0 - 0.5 * (u - cam.cx) / cam.fx);
      exact.at(u, v) = Eigen::Vector3f(float((u - cam.cx) * z / cam.fx), float((v - cam.cy) * z / cam.fy), float(z));
    }
  exact.at(10, 10) = pts.at(10, 10);
  const auto normals = depth_normals(exact);
  const Eigen::Vector3f expected = Eigen::Vector3f(0.5f, 0.0f, -1.0f).normalized();  // facing the camera
  int checked = 0;
  for (int v = 50; v < cam.height - 50; v += 37)
    for (int u = 50; u < cam.width - 50; u += 41) {
      const Eigen::Vector3f n = normals.at(u, v);
      ASSERT_TRUE(n.allFinite());
      EXPECT_GT(n.dot(expected), 0.9999f) << u << "," << v;
      ++checked;
    }
  EXPECT_GT(checked, 100);
  EXPECT_FALSE(normals.at(10, 11).allFinite());  // next to the hole
  // On the depth as measured (1 mm steps), differences over 3 pixels to either side tilt the normals less than
  // over one: the quantisation's error is spread over a baseline three times as long.
  const auto near = depth_normals(pts), wide = depth_normals(pts, 60.0f, 3);
  double near_error = 0, wide_error = 0, wide_worst = 0;
  int n = 0;
  for (int v = 50; v < cam.height - 50; v += 7)
    for (int u = 50; u < cam.width - 50; u += 5) {
      ASSERT_TRUE(near.at(u, v).allFinite() && wide.at(u, v).allFinite());
      const double a = std::acos(std::min(1.0f, near.at(u, v).dot(expected)));
      const double b = std::acos(std::min(1.0f, wide.at(u, v).dot(expected)));
      near_error += a;
      wide_error += b;
      wide_worst = std::max(wide_worst, b);
      ++n;
    }
  EXPECT_LT(wide_error, 0.5 * near_error);
  EXPECT_LT(wide_worst, 10.0 * 3.14159265358979 / 180.0);
  EXPECT_FALSE(wide.at(13, 10).allFinite());  // three pixels beside the hole
  EXPECT_FALSE(wide.at(2, 100).allFinite());  // no neighbour three pixels to the left
}
