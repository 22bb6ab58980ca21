// Object symmetries: the canonical copy of a pose (the one training takes coordinates at) against brute force over
// the symmetry group, the symmetric distance against a sweep, and models_info.json's symmetries read or rejected.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "pose/bop.hpp"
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
