// Object symmetries: the canonical copy of a pose (the one training takes coordinates at) against brute force over
// the symmetry group, the symmetric distance against a sweep, and models_info.json's symmetries read or rejected.
// Shape symmetries found from meshes (a box, a can, a lopsided box), and stage three's shape copies on a box whose
// faces have different colours.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cstdint>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "geometry/primitives.hpp"
#include "pose/bop.hpp"
#include "pose/estimator.hpp"
#include "pose/frame.hpp"
#include "pose/mesh.hpp"
#include "pose/metrics.hpp"
#include "pose/render.hpp"
#include "pose/shape_symmetry.hpp"
#include "pose/symmetry.hpp"
#include "test_support.hpp"

using namespace pose;
namespace fs = std::filesystem;

namespace {

Eigen::Matrix3d random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> n;
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
}

Pose random_pose(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-100, 100);
  return Pose{random_rotation(rng), Eigen::Vector3d(u(rng), u(rng), 800 + u(rng))};
}

/// A rotation by `angle` about `axis` through `offset`, as a transform of the model frame.
Pose turn(const Eigen::Vector3d& axis, const Eigen::Vector3d& offset, double angle) {
  const Eigen::Matrix3d r = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  return Pose{r, offset - r * offset};
}

/// The groups the tests use: a half turn (LM-O's eggbox and glue are such), the four quarter turns of a square box
/// about a tilted axis off the origin (three listed, as BOP lists them), and a can: a continuous axis with a flip.
struct Group {
  std::string name;
  Symmetries symmetries;
  std::vector<Pose> elements;  ///< every element to test invariance with, the identity first
};

std::vector<Group> groups() {
  std::vector<Group> out;
  const Eigen::Vector3d tilted = Eigen::Vector3d(0.3, -0.2, 1).normalized(), off(12, -5, 7);
  Group half{"half turn", {}, {Pose{}}};
  half.symmetries.discrete.push_back(turn(Eigen::Vector3d::UnitZ(), Eigen::Vector3d(3, 4, 0), M_PI));
  half.elements.push_back(half.symmetries.discrete[0]);
  out.push_back(half);
  Group square{"quarter turns", {}, {Pose{}}};
  for (int k = 1; k < 4; ++k) {
    square.symmetries.discrete.push_back(turn(tilted, off, k * M_PI / 2));
    square.elements.push_back(square.symmetries.discrete.back());
  }
  out.push_back(square);
  Group can{"can", {}, {}};
  can.symmetries.continuous.push_back(SymmetryAxis{tilted, off});
  const Pose flip = turn(tilted.unitOrthogonal(), off, M_PI);
  can.symmetries.discrete.push_back(flip);
  for (double a : {0.0, 0.7, 2.9, -1.3}) {
    can.elements.push_back(turn(tilted, off, a));
    can.elements.push_back(compose(flip, turn(tilted, off, a)));
  }
  out.push_back(can);
  return out;
}

}  // namespace

TEST(Symmetry, EverySymmetricCopyOfAPoseGivesTheSameCanonicalCoordinates) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-60, 60);
  for (const Group& g : groups())
    for (int trial = 0; trial < 200; ++trial) {
      const Pose pose = random_pose(rng);
      const Eigen::Vector3d y(u(rng), u(rng), u(rng));
      const Pose s = canonical_symmetry(pose, g.symmetries);
      const Eigen::Vector3d canonical = coordinate_under(s, y);
      // The canonical pose sees the canonical coordinate where the pose saw y.
      EXPECT_LT((compose(pose, s).apply(canonical) - pose.apply(y)).norm(), 1e-6) << g.name;
      for (const Pose& e : g.elements) {  // the same point seen at pose e: its coordinate there is e^-1 y
        const Pose other = compose(pose, e);
        const Eigen::Vector3d c = coordinate_under(canonical_symmetry(other, g.symmetries), coordinate_under(e, y));
        EXPECT_LT((c - canonical).norm(), 1e-6) << g.name << ", trial " << trial;
      }
    }
}

TEST(Symmetry, TheCanonicalCopyHasTheLargestTraceOfTheGroup) {
  std::mt19937 rng(11);
  for (const Group& g : groups())
    for (int trial = 0; trial < 100; ++trial) {
      const Pose pose = random_pose(rng);
      const double chosen = (pose.R * canonical_symmetry(pose, g.symmetries).R).trace();
      // Brute force: every discrete element (and the identity), swept in steps of 0.1 degree about a continuous axis.
      std::vector<Pose> discrete{Pose{}};
      discrete.insert(discrete.end(), g.symmetries.discrete.begin(), g.symmetries.discrete.end());
      double best = -std::numeric_limits<double>::infinity();
      for (const Pose& d : discrete) {
        if (g.symmetries.continuous.empty()) {
          best = std::max(best, (pose.R * d.R).trace());
          continue;
        }
        const SymmetryAxis& a = g.symmetries.continuous[0];
        for (int k = 0; k < 3600; ++k)
          best = std::max(best, (pose.R * compose(d, turn(a.axis, a.offset, k * M_PI / 1800)).R).trace());
      }
      EXPECT_GE(chosen, best - 1e-5) << g.name << ", trial " << trial;
      EXPECT_LE(chosen, 3 + 1e-9);
    }
}

TEST(Symmetry, SymmetricDistanceIsTheDistanceToTheNearestImageOfTheTruth) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-60, 60);
  const Eigen::Vector3d c(10, 20, 30), y(-15, 4, 22);
  EXPECT_NEAR(symmetric_distance(Symmetries{}, c, y), (c - y).norm(), 1e-12);
  for (const Group& g : groups())
    for (int trial = 0; trial < 100; ++trial) {
      const Eigen::Vector3d truth(u(rng), u(rng), u(rng)), cand(u(rng), u(rng), u(rng));
      std::vector<Pose> discrete{Pose{}};
      discrete.insert(discrete.end(), g.symmetries.discrete.begin(), g.symmetries.discrete.end());
      double best = std::numeric_limits<double>::infinity();
      for (const Pose& d : discrete) {
        const Eigen::Vector3d yd = coordinate_under(d, truth);
        if (g.symmetries.continuous.empty()) {
          best = std::min(best, (cand - yd).norm());
          continue;
        }
        const SymmetryAxis& a = g.symmetries.continuous[0];
        for (int k = 0; k < 3600; ++k) best = std::min(best, (cand - coordinate_under(turn(a.axis, a.offset, k * M_PI / 1800), yd)).norm());
      }
      const double d = symmetric_distance(g.symmetries, cand, truth);
      EXPECT_LE(d, best + 1e-9) << g.name;
      EXPECT_GE(d, best - 0.1) << g.name;  // the sweep's 0.1 degree steps at radii under 150 mm
      // An exact symmetric image of the truth is at distance 0.
      EXPECT_NEAR(symmetric_distance(g.symmetries, coordinate_under(g.elements.back(), truth), truth), 0, 1e-6) << g.name;
    }
}

TEST(Symmetry, ModelsInfoSymmetriesAreReadAndMalformedOnesRejected) {
  const Dataset lmo = load_dataset(test::kLmo);
  ASSERT_EQ(lmo.models.at(10).symmetries.discrete.size(), 1u);  // the eggbox: a half turn about its z axis
  const Pose& s = lmo.models.at(10).symmetries.discrete[0];
  EXPECT_LT((s.R.transpose() * s.R - Eigen::Matrix3d::Identity()).norm(), 1e-9);
  EXPECT_NEAR(s.R(2, 2), 1.0, 1e-3);
  EXPECT_NEAR(s.t.y(), 0.694388, 1e-9);
  EXPECT_TRUE(lmo.models.at(1).symmetries.empty());

  const fs::path root = test::process_dir() / "symmetries";
  fs::create_directories(root / "models");
  std::ofstream(root / "camera.json") << R"({"fx": 10, "fy": 10, "cx": 4, "cy": 3, "width": 8, "height": 6})";
  const auto info = [&](const std::string& symmetries) {
    std::ofstream(root / "models" / "models_info.json")
        << R"({"1": {"diameter": 14.2, "min_x": 0, "min_y": 0, "min_z": 0, "size_x": 10, "size_y": 10, "size_z": 10)"
        << symmetries << "}}";
  };
  info(R"(, "symmetries_continuous": [{"axis": [0, 0, 2], "offset": [1, 2, 3]}])");
  const Dataset can = load_dataset(root.string());
  ASSERT_EQ(can.models.at(1).symmetries.continuous.size(), 1u);
  EXPECT_NEAR(can.models.at(1).symmetries.continuous[0].axis.z(), 1.0, 1e-12);  // normalised
  EXPECT_TRUE(can.models.at(1).symmetric);
  const std::string half = "[-1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]";
  info(R"(, "symmetries_discrete": [)" + half + "]");
  EXPECT_EQ(load_dataset(root.string()).models.at(1).symmetries.discrete.size(), 1u);
  for (const auto& [text, phrase] : std::vector<std::pair<std::string, std::string>>{
           {R"(, "symmetries_discrete": 5)", "must be an array of 4 x 4 matrices"},
           {R"(, "symmetries_discrete": [[1, 0, 0]])", "symmetries_discrete[0] must be 16 numbers"},
           {R"(, "symmetries_discrete": [[1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, "a"]])", "[15] is not a number"},
           {R"(, "symmetries_discrete": [[1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 1, 1]])", "the last row must be 0 0 0 1"},
           {R"(, "symmetries_discrete": [[2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]])", "is not a rotation"},
           {R"(, "symmetries_discrete": [[-1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]])", "is not a rotation"},
           {R"(, "symmetries_continuous": [{"axis": [0, 0, 0], "offset": [0, 0, 0]}])", "non-zero"},
           {R"(, "symmetries_continuous": [{"axis": [0, 0, 1]}])", "missing \"offset\""},
           {R"(, "symmetries_continuous": {"axis": [0, 0, 1]})", "must be an array of axes"}}) {
    info(text);
    test::expect_rejected([&] { load_dataset(root.string()); }, "models_info.json", phrase);
  }
}

namespace {

/// detail::make_box of `size` moved to `centre`; with `colours`, quad k of the six has colours[k].
Mesh box_mesh(const Eigen::Vector3f& size, const Eigen::Vector3f& centre, const std::vector<std::array<std::uint8_t, 3>>& colours = {}) {
  Mesh m = detail::make_box(size / 2, {128, 128, 128});
  for (auto& v : m.vertices) v += centre;
  if (colours.empty()) m.colors.clear();
  else
    for (std::size_t i = 0; i < m.colors.size(); ++i) m.colors[i] = colours[i / 4];  // make_box: 4 vertices per quad
  return m;
}

double diameter_of(const Mesh& m) {
  double d = 0;
  for (const auto& a : m.vertices)
    for (const auto& b : m.vertices) d = std::max(d, static_cast<double>((a - b).norm()));
  return d;
}

Mesh joined(Mesh a, const Mesh& b) {
  const auto base = static_cast<std::uint32_t>(a.vertices.size());
  a.vertices.insert(a.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (auto f : b.faces) a.faces.push_back({f[0] + base, f[1] + base, f[2] + base});
  return a;
}

}  // namespace

// A box has the three half turns about its axes through its centre, and each maps every corner onto a corner; a can
// every turn about its axis (every 30 degrees, as tried) and the two half turns across it; a box with a block on one
// corner has none, and neither has a mesh without faces.
TEST(ShapeSymmetry, ABoxHasItsHalfTurnsACanItsTurnsAndALopsidedShapeNone) {
  const Eigen::Vector3f centre(5, -3, 12), size(40, 70, 110);
  const Mesh box = box_mesh(size, centre);
  const std::vector<Pose> turns = shape_symmetries(box, diameter_of(box));
  ASSERT_EQ(turns.size(), 3u);
  for (const Pose& s : turns) {
    EXPECT_NEAR(Eigen::AngleAxisd(s.R).angle(), M_PI, 1e-9);
    EXPECT_LT((s.apply(centre.cast<double>()) - centre.cast<double>()).norm(), 1e-4);
    for (const auto& v : box.vertices) {
      const Eigen::Vector3d moved = s.apply(v.cast<double>());
      double nearest = std::numeric_limits<double>::infinity();
      for (const auto& w : box.vertices) nearest = std::min(nearest, (moved - w.cast<double>()).norm());
      EXPECT_LT(nearest, 1e-3);
    }
  }
  const Mesh can = detail::make_cylinder(40, 50, {128, 128, 128}, 96);
  const std::vector<Pose> can_turns = shape_symmetries(can, diameter_of(can));
  std::size_t about_axis = 0, across = 0;
  for (const Pose& s : can_turns) {
    const Eigen::AngleAxisd aa(s.R);
    if (std::abs(std::abs(aa.axis().z()) - 1) < 1e-6) {
      ++about_axis;
      const double steps = aa.angle() / (M_PI / 6);
      EXPECT_NEAR(steps, std::round(steps), 1e-6);
    } else {
      ++across;
      EXPECT_NEAR(aa.axis().z(), 0, 1e-6);
      EXPECT_NEAR(aa.angle(), M_PI, 1e-6);
    }
  }
  EXPECT_EQ(about_axis, 11u);
  EXPECT_EQ(across, 2u);
  const Mesh lopsided = joined(box, box_mesh({30, 30, 30}, centre + Eigen::Vector3f(35, 35, 55)));
  EXPECT_TRUE(shape_symmetries(lopsided, diameter_of(lopsided)).empty());
  EXPECT_TRUE(shape_symmetries(Mesh{}, 100).empty());
}

namespace {

/// A one-object BOP dataset written by the test: a box of six colours (quad k of box_mesh in kFaceColours[k]).
const std::vector<std::array<std::uint8_t, 3>> kFaceColours = {{200, 40, 40}, {40, 40, 200}, {40, 200, 40},
                                                               {200, 200, 40}, {200, 40, 200}, {40, 200, 200}};

std::string coloured_box_dataset(const Mesh& box) {
  const fs::path root = pose::test::process_dir() / "coloured_box";
  fs::create_directories(root / "models");
  std::ofstream ply(root / "models/obj_000001.ply");
  ply << "ply\nformat ascii 1.0\nelement vertex " << box.vertices.size()
      << "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\n"
         "property uchar blue\nelement face "
      << box.faces.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (std::size_t i = 0; i < box.vertices.size(); ++i)
    ply << box.vertices[i].x() << " " << box.vertices[i].y() << " " << box.vertices[i].z() << " " << int{box.colors[i][0]}
        << " " << int{box.colors[i][1]} << " " << int{box.colors[i][2]} << "\n";
  for (const auto& f : box.faces) ply << "3 " << f[0] << " " << f[1] << " " << f[2] << "\n";
  ply.close();
  std::ofstream(root / "models/models_info.json")
      << R"({"1": {"diameter": 138.2, "min_x": -20, "min_y": -35, "min_z": -55, "size_x": 40, "size_y": 70, "size_z": 110}})";
  std::ofstream(root / "camera.json")
      << R"({"fx": 300.0, "fy": 300.0, "cx": 160.0, "cy": 120.0, "width": 320, "height": 240})";
  return root.string();
}

}  // namespace

// A hypothesis half a turn off the truth of a box of six colours fits the depth as well as the truth does. With
// shape copies, stage three scores its copies, and colour picks the truth; without, the half turn stays the answer.
TEST(ShapeCopies, ColourTellsABoxFromItsHalfTurn) {
  const Mesh box = box_mesh({40, 70, 110}, Eigen::Vector3f::Zero(), kFaceColours);
  const Dataset d = load_dataset(coloured_box_dataset(box));
  const ObjectModel model = load_object_model(d, 1);
  ASSERT_EQ(model.shape_symmetries.size(), 3u);
  const Pose truth{(Eigen::AngleAxisd(0.6, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(-0.8, Eigen::Vector3d::UnitY())).toRotationMatrix(),
                   Eigen::Vector3d(10, -5, 600)};
  RenderOptions ro;
  ro.light_direction = Eigen::Vector3f(0.3f, -0.4f, -1.0f).normalized();
  const Rendering r = render(model.mesh, truth, d.camera, ro);
  Frame f;
  f.camera = d.camera;
  f.depth = filled_image<std::uint16_t>(d.camera.width, d.camera.height, 0);
  for (std::size_t i = 0; i < f.depth.pixels.size(); ++i)
    if (r.mask.pixels[i]) f.depth.pixels[i] = static_cast<std::uint16_t>(std::lround(r.depth.pixels[i]));
  f.rgb = r.color;
  derive_geometry(f);
  ObjectPrediction pred;
  pred.obj_id = 1;
  pred.probability = filled_image<float>(d.camera.width, d.camera.height, 0);
  for (std::size_t i = 0; i < f.depth.pixels.size(); ++i) pred.probability.pixels[i] = f.depth.pixels[i] ? 1.0f : 0.0f;
  Candidates none;
  none.fill(Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  pred.coordinates = filled_image(d.camera.width, d.camera.height, none);
  StageThreeParams params;
  const ColourChance chance = colour_chance_for(f, model, params.score);
  for (const Pose& s : model.shape_symmetries) {
    Hypothesis h;
    h.initial = h.pose = compose(truth, s);
    h.score = score_pose(f, pred, model, h.pose, params.score, &h.support, &chance);
    ASSERT_GT(add_error(h.pose, truth, model.surface.points()), 30.0);
    for (std::size_t copies : {std::size_t{0}, std::size_t{3}}) {
      params.shape_copies = copies;
      PoseEstimate est;
      choose_pose({h}, f, pred, model, params, est, &chance);
      ASSERT_TRUE(est.pose.has_value()) << est.reason;
      const double err = add_error(*est.pose, truth, model.surface.points());
      if (copies)
        EXPECT_LT(err, 2.0);
      else
        EXPECT_GT(err, 30.0);
    }
  }
}

// On the shared meshes: of LM-O's, only the eggbox and the glue have a shape symmetry (their listed half turns); of
// ycbv-val's, the can its turns and flips, the boxes their three half turns, the mustard bottle one. (The foam brick's
// half turns and the mug's small turns lie within a tenth of the tolerance of it, so a build's rounding may decide
// them; they are not asserted.)
TEST(ShapeSymmetry, TheSharedMeshesHaveTheShapeSymmetriesTheyLookToHave) {
  const std::map<std::string, std::map<int, std::size_t>> expected = {
      {pose::test::kLmo, {{1, 0}, {5, 0}, {6, 0}, {8, 0}, {9, 0}, {10, 1}, {11, 1}, {12, 0}}},
      {pose::test::kYcbv, {{1, 13}, {2, 3}, {3, 3}, {5, 1}, {8, 3}}}};
  for (const auto& [root, counts] : expected) {
    const Dataset d = load_dataset(root);
    for (const auto& [id, count] : counts)
      EXPECT_EQ(shape_symmetries(read_ply(d.model_path(id)), d.models.at(id).diameter).size(), count) << root << " object " << id;
  }
}
