// The forest's training data: resting poses from meshes, real background frames and their re-projection, the sensor
// model, and composite scenes.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>

#include "geometry/primitives.hpp"
#include "pose/backgrounds.hpp"
#include "pose/bop.hpp"
#include "pose/composite.hpp"
#include "pose/depth.hpp"
#include "pose/error.hpp"
#include "pose/resting_poses.hpp"
#include "pose/sensor.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace pose;
using pose::test::expect_rejected;
using pose::test::kLmo;
using pose::test::kYcbv;
using pose::test::process_dir;
using pose::test::tiny_backgrounds;

namespace {

const std::string& backgrounds_dir() {
  static const std::string d = tiny_backgrounds(process_dir() / "backgrounds");
  return d;
}

const BackgroundSet& backgrounds() {
  static const BackgroundSet b = load_backgrounds(backgrounds_dir());
  return b;
}

/// The probability of the resting pose whose down direction is nearest `down`, and the angle to it (degrees).
std::pair<double, double> pose_near(const std::vector<RestingPose>& rests, const Eigen::Vector3d& down) {
  double best = -2, p = 0;
  for (const RestingPose& r : rests)
    if (r.down.dot(down) > best) {
      best = r.down.dot(down);
      p = r.probability;
    }
  return {p, std::acos(std::min(1.0, best)) * 180 / M_PI};
}

}  // namespace

TEST(RestingPoses, ABoxRestsOnItsSixFacesMostOftenOnTheLargest) {
  // 100 x 60 x 20 mm: lying flat (down +-z) is the most probable, on its end (down +-x) the least.
  const Mesh box = detail::make_box(Eigen::Vector3f(50, 30, 10), {100, 100, 100});
  EXPECT_NEAR((centre_of_mass(box) - Eigen::Vector3d::Zero()).norm(), 0, 1e-9);
  const auto rests = resting_poses(box);
  ASSERT_EQ(rests.size(), 6u);
  double sum = 0;
  for (const RestingPose& r : rests) sum += r.probability;
  EXPECT_NEAR(sum, 1.0, 1e-9);
  const Eigen::Vector3d axes[3] = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ()};
  double p[3];
  for (int a = 0; a < 3; ++a) {
    const auto [plus, angle_plus] = pose_near(rests, axes[a]);
    const auto [minus, angle_minus] = pose_near(rests, -axes[a]);
    EXPECT_LT(angle_plus, 3.0);  // each minimum at a face normal
    EXPECT_LT(angle_minus, 3.0);
    EXPECT_NEAR(plus, minus, 0.03);  // the box is symmetric
    p[a] = plus;
  }
  EXPECT_GT(p[2], p[1]);
  EXPECT_GT(p[1], p[0]);
  EXPECT_EQ(rests.front().down.cwiseAbs().maxCoeff(), std::abs(rests.front().down.z()));  // most probable first
  // Set down by hand, every face alike: six surfaces of one pose each.
  for (const RestingPose& r : rests) EXPECT_NEAR(r.placement, 1.0 / 6, 1e-9);
  // A cube: six poses of equal chance.
  for (const RestingPose& r : resting_poses(detail::make_box(Eigen::Vector3f(20, 20, 20), {0, 0, 0})))
    EXPECT_NEAR(r.probability, 1.0 / 6, 0.03);
  EXPECT_THROW(resting_poses(Mesh{}), std::invalid_argument);
}

TEST(RestingPoses, ATallCylinderMostlyLiesOnItsSideAndARestedPoseTouchesThePlane) {
  const Mesh can = detail::make_cylinder(20, 60, {0, 0, 0}, 48);  // 40 mm across, 120 mm tall
  const auto rests = resting_poses(can);
  double side = 0, ends = 0;
  for (const RestingPose& r : rests) (std::abs(r.down.z()) > 0.9 ? ends : side) += r.probability;
  EXPECT_GT(side, ends);
  EXPECT_GT(ends, 0.02);  // standing on an end is a resting pose too
  // Three surfaces: the two ends and the side, which every lying pose rolls along; each is set down on alike.
  std::set<int> surfaces;
  double side_placement = 0;
  for (const RestingPose& r : rests) {
    surfaces.insert(r.surface);
    if (std::abs(r.down.z()) < 0.1) side_placement += r.placement;
  }
  EXPECT_EQ(surfaces.size(), 3u);
  EXPECT_NEAR(side_placement, 1.0 / 3, 1e-9);
  // rest_on_plane: the support vertices on the plane, every vertex on its side of it.
  const Eigen::Vector3d point(30, -20, 900), up = Eigen::Vector3d(0.1, -0.8, -0.5).normalized();
  for (const RestingPose& r : rests) {
    const Pose p = rest_on_plane(r, point, up, 1.3);
    double lowest = INFINITY;
    for (const auto& v : can.vertices) lowest = std::min(lowest, (p.apply(v.cast<double>()) - point).dot(up));
    EXPECT_NEAR(lowest, 0, 1e-4);  // float vertices
    EXPECT_NEAR((p.R * r.down).dot(-up), 1.0, 1e-9);
  }
}

TEST(RestingPoses, TheCentreOfMassOfAnOpenMeshIsItsSurfaces) {
  // An open box (no lid): no enclosed volume to speak of, so the area-weighted centroid of its five faces.
  Mesh open = detail::make_box(Eigen::Vector3f(10, 10, 10), {0, 0, 0});
  open.faces.erase(open.faces.begin() + 2, open.faces.begin() + 4);  // the z = +10 face
  const Eigen::Vector3d c = centre_of_mass(open);
  EXPECT_NEAR(c.x(), 0, 1e-9);
  EXPECT_NEAR(c.y(), 0, 1e-9);
  EXPECT_NEAR(c.z(), -2.0, 1e-6);  // four sides at z 0 and the bottom at -10, each of area 400: -10 / 5
}

TEST(Backgrounds, FramesLoadAndTheSameCameraSeesTheSameFrame) {
  const BackgroundSet& set = backgrounds();
  ASSERT_EQ(set.frames.size(), 3u);
  EXPECT_EQ(set.sources().size(), 3u);
  const BackgroundFrame& f = set.frames.front();
  Image<float> depth;
  RgbImage rgb;
  view_background(f, f.camera, BackgroundView{}, depth, rgb);
  std::size_t same = 0, with_depth = 0;
  for (std::size_t i = 0; i < depth.pixels.size(); ++i) {
    with_depth += f.depth.pixels[i] != 0;
    same += f.depth.pixels[i] != 0 && depth.pixels[i] == static_cast<float>(f.depth.pixels[i]);
  }
  EXPECT_GT(with_depth, depth.pixels.size() / 2);
  EXPECT_EQ(same, with_depth);
  EXPECT_EQ(rgb.at(100, 100).r, f.rgb.at(100, 100).r);
  // The world scaled: depths scale, the image does not.
  BackgroundView scaled;
  scaled.scale = 1.5;
  view_background(f, f.camera, scaled, depth, rgb);
  for (int k = 0; k < 50; ++k) {
    const int x = 10 + 11 * k, y = 30 + 8 * k;
    if (f.depth.at(x, y)) {
      EXPECT_FLOAT_EQ(depth.at(x, y), 1.5f * f.depth.at(x, y));
    }
  }
  // Turned about the optical axis by 90 degrees, the view no longer fits in a 4:3 frame.
  BackgroundView turned;
  turned.rotation = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_FALSE(view_inside(f, f.camera, turned));
  EXPECT_TRUE(view_inside(f, f.camera, BackgroundView{}));
}

TEST(Backgrounds, AViewTurnedAboutTheCameraMovesThePointsByTheTurn) {
  const BackgroundFrame& f = backgrounds().frames.front();
  Camera narrow = f.camera;  // a longer lens: room to turn inside the frame
  narrow.fx *= 1.6;
  narrow.fy *= 1.6;
  BackgroundView v;
  v.rotation = Eigen::AngleAxisd(0.08, Eigen::Vector3d::UnitY()).toRotationMatrix();
  ASSERT_TRUE(view_inside(f, narrow, v));
  Image<float> depth;
  RgbImage rgb;
  view_background(f, narrow, v, depth, rgb);
  // A target pixel's point, turned back, lies on the frame's surface: on the ray of a frame pixel whose depth is its z.
  std::size_t checked = 0, on_surface = 0;
  for (int y = 40; y < narrow.height; y += 37)
    for (int x = 40; x < narrow.width; x += 41) {
      const double z = depth.at(x, y);
      if (z <= 0) continue;
      const Eigen::Vector3d p((x - narrow.cx) * z / narrow.fx, (y - narrow.cy) * z / narrow.fy, z);
      const Eigen::Vector3d q = v.rotation.transpose() * p;
      const int u = static_cast<int>(std::lround(f.camera.fx * q.x() / q.z() + f.camera.cx));
      const int w = static_cast<int>(std::lround(f.camera.fy * q.y() / q.z() + f.camera.cy));
      ASSERT_TRUE(u >= 0 && w >= 0 && u < f.camera.width && w < f.camera.height);
      ++checked;
      on_surface += std::abs(f.depth.at(u, w) - q.z()) < 0.5;
    }
  EXPECT_GT(checked, 50u);
  EXPECT_EQ(on_surface, checked);
}

TEST(Backgrounds, MalformedFramesAreRejectedWithTheFileNamed) {
  const fs::path dir = process_dir() / "bad_backgrounds";
  fs::create_directories(dir);
  const auto write = [&](const std::string& text) { std::ofstream(dir / "frames.json") << text; };
  const std::string good = backgrounds().frames.front().name;
  const std::string frames = (dir / "frames.json").string();
  write("{}");
  expect_rejected([&] { load_backgrounds(dir.string()); }, "frames.json", "expected an array");
  write(R"([{"rgb": "x.png"}])");
  expect_rejected([&] { load_backgrounds(dir.string()); }, "frames.json", "missing \"depth\"");
  write(R"([{"rgb": "a_rgb.png", "depth": "a_depth.png", "fx": 500, "fy": 500, "cx": 320, "cy": 240, "width": 640,
             "height": 480, "depth_unit": "inch"}])");
  expect_rejected([&] { load_backgrounds(dir.string()); }, "frames.json", "depth_unit");
  write(R"([{"rgb": "a_rgb.png", "depth": "a_depth.png", "fx": -5, "fy": 500, "cx": 320, "cy": 240, "width": 640,
             "height": 480, "depth_unit": "mm"}])");
  expect_rejected([&] { load_backgrounds(dir.string()); }, "frames.json", "positive");
  write(R"([{"rgb": "a_rgb.png", "depth": "a_depth.png", "fx": 500, "fy": 500, "cx": 320, "cy": 240, "width": 640,
             "height": 480, "depth_unit": "mm"}])");
  expect_rejected([&] { load_backgrounds(dir.string()); }, "a_rgb.png", "cannot open");
  // Colour where depth should be, and real images of another size than their entry's.
  fs::copy_file(backgrounds_dir() + "/" + good, dir / "a_rgb.png", fs::copy_options::overwrite_existing);
  write(R"([{"rgb": "a_rgb.png", "depth": "a_rgb.png", "fx": 500, "fy": 500, "cx": 320, "cy": 240, "width": 640,
             "height": 480, "depth_unit": "mm"}])");
  expect_rejected([&] { load_backgrounds(dir.string()); }, "a_rgb.png", "16-bit");
  const std::string depth = backgrounds().frames.front().name;
  fs::copy_file(backgrounds_dir() + "/" + depth.substr(0, depth.size() - 8) + "_depth.png", dir / "a_depth.png",
                fs::copy_options::overwrite_existing);
  write(R"([{"rgb": "a_rgb.png", "depth": "a_depth.png", "fx": 500, "fy": 500, "cx": 320, "cy": 240, "width": 320,
             "height": 240, "depth_unit": "mm"}])");
  expect_rejected([&] { load_backgrounds(dir.string()); }, "a_rgb.png", "frames.json says 320 x 240");
}

namespace {

/// The 160 x 120 camera of the sensor tests (f = 500 px).
Camera sensor_test_camera() {
  Camera cam;
  cam.fx = cam.fy = 500;
  cam.cx = 80;
  cam.cy = 60;
  cam.width = 160;
  cam.height = 120;
  return cam;
}

}  // namespace

TEST(Sensor, ShadowsFallBesideNearSurfacesAndDepthLiesOnTheDisparityGrid) {
  // A wall at 1000 mm and, rendered in front of it at 500 mm, a square of 40 x 40 pixels.
  const Camera cam = sensor_test_camera();
  Image<float> depth = filled_image(160, 120, 1000.0f);
  Image<std::uint8_t> rendered = filled_image(160, 120, std::uint8_t{0});
  for (int y = 40; y < 80; ++y)
    for (int x = 60; x < 100; ++x) {
      depth.at(x, y) = 500;
      rendered.at(x, y) = 1;
    }
  const RgbImage albedo = filled_image(160, 120, Rgb{200, 200, 200});
  DepthSensorModel m;
  m.fb = 40000;  // disparity 80 px at 500 mm, 40 px at 1000 mm: a shadow 40 px wide
  m.sigma_d = 0;
  m.lateral_px = 0;
  m.edge_dropout = m.dark_dropout = m.speckle = 0;
  m.grazing_cos = 0;
  m.disparity_step = 0.125;
  for (int side : {1, -1}) {
    m.projector_side = side;
    Image<float> d = depth;
    std::mt19937 rng(1);
    simulate_depth_sensor(d, rendered, albedo, Image<float>{}, cam, m, rng);
    // Projector at +x: the shadow is the 40 pixels left of the square (at -x, right of it), on the square's rows.
    const int shadow_from = side > 0 ? 20 : 100, shadow_to = side > 0 ? 60 : 140;
    for (int x = 0; x < 160; ++x) {
      const bool in_shadow = x >= shadow_from && x < shadow_to;
      EXPECT_EQ(d.at(x, 60) == 0, in_shadow) << "side " << side << " x " << x;
      EXPECT_EQ(d.at(x, 20), 1000.0f);  // a row without the square: the wall as measured
    }
    // The square's depth on the grid of disparity steps: 40000 / z a multiple of 1/8.
    const double disparity = m.fb / d.at(80, 60);
    EXPECT_NEAR(disparity * 8, std::round(disparity * 8), 1e-3);
    EXPECT_NEAR(d.at(80, 60), 500, 1);
  }
}

TEST(Sensor, NoiseAndDropoutsOnlyTouchRenderedPixels) {
  const Camera cam = sensor_test_camera();
  Image<float> depth = filled_image(160, 120, 900.0f);
  Image<std::uint8_t> rendered = filled_image(160, 120, std::uint8_t{0});
  for (int y = 0; y < 120; ++y)
    for (int x = 80; x < 160; ++x) rendered.at(x, y) = 1;  // the right half, a plane at 900 mm as well
  RgbImage albedo = filled_image(160, 120, Rgb{200, 200, 200});
  for (int y = 0; y < 60; ++y)
    for (int x = 80; x < 160; ++x) albedo.at(x, y) = Rgb{5, 5, 5};  // a dark top right
  DepthSensorModel m;
  m.sigma_d = 0.1;
  m.dark_dropout = 1.0;
  m.dark_luminance = 30;
  m.speckle = 0;
  std::mt19937 rng(2);
  simulate_depth_sensor(depth, rendered, albedo, Image<float>{}, cam, m, rng);
  std::size_t changed = 0, missing_dark = 0, dark = 0;
  for (int y = 0; y < 120; ++y)
    for (int x = 0; x < 160; ++x) {
      if (!rendered.at(x, y)) {
        ASSERT_EQ(depth.at(x, y), 900.0f);
        continue;
      }
      if (y < 60) {
        ++dark;
        missing_dark += depth.at(x, y) == 0;
      } else if (depth.at(x, y) > 0) {
        changed += depth.at(x, y) != 900.0f;
        EXPECT_NEAR(depth.at(x, y), 900, 25);
      }
    }
  EXPECT_EQ(missing_dark, dark);  // no infrared comes back from a black surface
  EXPECT_GT(changed, 1000u);      // and the rest is noisy
}

TEST(Composite, ScenesAreDeterministicAndTheirTruthLandsOnTheDepth) {
  const Dataset lmo = load_dataset(kLmo);
  CompositeParams p;
  const CompositeScenes scenes(lmo, backgrounds(), p);
  EXPECT_EQ(scenes.orientation(), "upright");  // LM-O's dataset_info.md: views from above
  EXPECT_TRUE(scenes.all_coloured());
  std::vector<double> errors;
  std::size_t instances = 0;
  for (unsigned seed : {1u, 2u, 3u, 4u}) {
    const CompositeScene c = scenes.make(seed);
    const CompositeScene again = scenes.make(seed);
    EXPECT_EQ(c.depth.pixels, again.depth.pixels);
    ASSERT_FALSE(c.instances.empty());
    const auto points = back_project(c.depth, c.camera);
    for (const CompositeInstance& in : c.instances) {
      ++instances;
      EXPECT_GE(in.pose.t.z(), p.min_distance_mm * 0.8);
      EXPECT_LE(in.pose.t.z(), p.max_distance_mm * 1.2 + lmo.models.at(in.obj_id).diameter);
      std::size_t sil = 0, vis = 0;
      for (std::size_t i = 0; i < in.visible.pixels.size(); ++i) {
        sil += in.silhouette.pixels[i] != 0;
        if (!in.visible.pixels[i]) continue;
        ++vis;
        ASSERT_TRUE(in.silhouette.pixels[i]);  // seen only where it is
        if (points.pixels[i].allFinite())
          errors.push_back((in.pose.apply(in.coordinates.pixels[i].cast<double>()) - points.pixels[i].cast<double>()).norm());
      }
      EXPECT_GE(static_cast<double>(vis), p.min_visible * static_cast<double>(sil));
    }
  }
  EXPECT_GE(instances, 4u);
  ASSERT_GT(errors.size(), 2000u);
  std::nth_element(errors.begin(), errors.begin() + static_cast<std::ptrdiff_t>(errors.size() / 2), errors.end());
  EXPECT_LT(errors[errors.size() / 2], 3.0);  // the coordinate, moved by the truth, lands on the measured point
}

/// `m` as an ASCII PLY with vertex colours.
void write_coloured_ply(const std::string& path, const Mesh& m) {
  std::ofstream f(path);
  f << "ply\nformat ascii 1.0\nelement vertex " << m.vertices.size()
    << "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
    << "element face " << m.faces.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (std::size_t v = 0; v < m.vertices.size(); ++v)
    f << m.vertices[v].x() << " " << m.vertices[v].y() << " " << m.vertices[v].z() << " " << int{m.colors[v][0]} << " "
      << int{m.colors[v][1]} << " " << int{m.colors[v][2]} << "\n";
  for (const auto& t : m.faces) f << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
}

TEST(Composite, MeshDistractorsStandAmongTheObjectsAsBackground) {
  // LM-O with its duck alone: the scenes' makers compute the resting poses of one mesh only (seconds under the
  // sanitizers).
  Dataset lmo = load_dataset(kLmo);
  const auto duck = lmo.models.find(9);
  ASSERT_NE(duck, lmo.models.end());
  lmo.models = {*duck};
  const pose::test::ProcessDir dir("pose_app_distractor_");
  const std::string magenta = (dir.path() / "magenta_box.ply").string();
  write_coloured_ply(magenta, detail::make_box(Eigen::Vector3f(45, 35, 30), {255, 0, 255}));
  CompositeParams plain, with = plain;
  with.distractor_meshes = {magenta};
  with.distractor_mesh_share = 1;
  const CompositeScenes primitives(lmo, backgrounds(), plain), meshes(lmo, backgrounds(), with);
  // Magenta (no LM-O object and almost nothing in the backgrounds is) after shading and the camera's response.
  const auto is_magenta = [](const Rgb& c) { return c.r > 60 && c.b > 60 && c.r > 2 * c.g && c.b > 2 * c.g; };
  std::size_t outside_with = 0, outside_without = 0, on_objects = 0, object_pixels = 0;
  for (unsigned seed = 1; seed <= 4; ++seed) {
    const CompositeScene a = meshes.make(seed), b = primitives.make(seed);
    if (seed == 1) {  // the same scene for the same seed
      const CompositeScene again = meshes.make(seed);
      EXPECT_EQ(a.depth.pixels, again.depth.pixels);
      EXPECT_TRUE(std::equal(a.rgb.pixels.begin(), a.rgb.pixels.end(), again.rgb.pixels.begin(), again.rgb.pixels.end(),
                             [](const Rgb& x, const Rgb& y) { return x.r == y.r && x.g == y.g && x.b == y.b; }));
    }
    for (const CompositeScene* c : {&a, &b}) {
      std::vector<std::uint8_t> object(c->rgb.pixels.size(), 0);
      for (const CompositeInstance& in : c->instances) {
        EXPECT_TRUE(lmo.models.count(in.obj_id)) << in.obj_id;  // a distractor is no instance
        for (std::size_t i = 0; i < object.size(); ++i) object[i] |= in.visible.pixels[i];
      }
      for (std::size_t i = 0; i < object.size(); ++i) {
        if (!is_magenta(c->rgb.pixels[i])) continue;
        if (object[i]) ++on_objects;
        else ++(c == &a ? outside_with : outside_without);
      }
      if (c == &a)
        for (std::uint8_t o : object) object_pixels += o;
    }
  }
  EXPECT_GT(object_pixels, 2000u);
  EXPECT_GT(outside_with, outside_without + 2000);  // the box is seen, outside every object's visible pixels
  EXPECT_LT(on_objects, object_pixels / 200);        // and where it hides an object, the object is not visible there
  // A model of the dataset itself cannot be background; a mesh that cannot be read is named.
  CompositeParams own = plain;
  own.distractor_meshes = {lmo.model_path(lmo.models.begin()->first)};
  EXPECT_THROW(CompositeScenes(lmo, backgrounds(), own), std::invalid_argument);
  CompositeParams missing = plain;
  missing.distractor_meshes = {(dir.path() / "none.ply").string()};
  EXPECT_THROW(CompositeScenes(lmo, backgrounds(), missing), DataError);
  CompositeParams share = with;
  share.distractor_mesh_share = 1.5;
  EXPECT_THROW(CompositeScenes(lmo, backgrounds(), share), std::invalid_argument);
}

// max_instances_per_object: the duck stands up to three times in a scene, its instances apart and each visible;
// by default once.
TEST(Composite, AnObjectStandsSeveralTimesWhenAsked) {
  Dataset lmo = load_dataset(kLmo);
  const auto duck = lmo.models.find(9);
  ASSERT_NE(duck, lmo.models.end());
  const double diameter = duck->second.diameter;
  lmo.models = {*duck};  // duck is no longer valid
  CompositeParams once, thrice = once;
  once.max_objects = thrice.max_objects = 6;
  thrice.max_instances_per_object = 3;
  const CompositeScenes single(lmo, backgrounds(), once), many(lmo, backgrounds(), thrice);
  std::size_t most = 0;
  for (unsigned seed = 1; seed <= 6; ++seed) {
    EXPECT_EQ(single.make(seed).instances.size(), 1u);
    const CompositeScene c = many.make(seed);
    EXPECT_LE(c.instances.size(), 3u);
    most = std::max(most, c.instances.size());
    for (std::size_t a = 0; a < c.instances.size(); ++a) {
      EXPECT_EQ(c.instances[a].obj_id, 9);
      EXPECT_GT(std::count(c.instances[a].visible.pixels.begin(), c.instances[a].visible.pixels.end(), 1), 100);
      for (std::size_t b = a + 1; b < c.instances.size(); ++b)
        EXPECT_GT((c.instances[a].pose.t - c.instances[b].pose.t).norm(), 0.45 * 2 * diameter);
    }
  }
  EXPECT_GE(most, 2u);
  CompositeParams none = once;
  none.max_instances_per_object = 0;
  EXPECT_THROW(CompositeScenes(lmo, backgrounds(), none), std::invalid_argument);
}

TEST(Composite, ADatasetThatSaysNothingOfUpGetsRestingPoses) {
  EXPECT_EQ(stated_elevation_range(load_dataset(kLmo)), std::make_pair(-14.0, 89.0));
  const Dataset ycbv = load_dataset(kYcbv);
  EXPECT_FALSE(stated_elevation_range(ycbv));
  const CompositeScenes scenes(ycbv, backgrounds());
  EXPECT_EQ(scenes.orientation(), "resting");
  EXPECT_FALSE(scenes.all_coloured());  // three of its meshes have no vertex colour
  EXPECT_TRUE(scenes.any_coloured());
  EXPECT_THROW(CompositeScenes(ycbv, BackgroundSet{}), DataError);
}
