// The pose application's data layer on the real LM-O files: BOP JSON, PLY meshes, PNG images, results CSV, the
// ADD/ADI metrics by hand, the evaluation of the shared results files, and a corpus of broken files.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "pose/bop.hpp"
#include "pose/error.hpp"
#include "pose/estimator.hpp"
#include "pose/evaluation.hpp"
#include "pose/forest.hpp"
#include "pose/frame.hpp"
#include "pose/image.hpp"
#include "pose/mesh.hpp"
#include "pose/metrics.hpp"
#include "pose/results.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace pose;

using pose::test::kLmo;
using pose::test::run;

namespace {
const fs::path& temp_dir() { return test::process_dir(); }
}  // namespace

TEST(Bop, LoadsTheLmoDatasetAndScene) {
  const Dataset d = load_dataset(kLmo);
  EXPECT_EQ(d.camera.width, 640);
  EXPECT_EQ(d.camera.height, 480);
  EXPECT_DOUBLE_EQ(d.camera.fx, 572.4114);
  EXPECT_EQ(d.models.size(), 8u);
  EXPECT_DOUBLE_EQ(d.models.at(1).diameter, 102.099);
  EXPECT_TRUE(d.models.at(10).symmetric);
  EXPECT_TRUE(d.models.at(11).symmetric);
  EXPECT_FALSE(d.models.at(1).symmetric);
  EXPECT_EQ(d.targets.size(), 1445u);
  const Scene s = load_scene(d, 2);
  EXPECT_EQ(s.frames.size(), 200u);
  const SceneFrame& f = s.frames.at(3);
  ASSERT_EQ(f.gt.size(), 8u);
  ASSERT_EQ(f.gt_info.size(), 8u);
  EXPECT_EQ(f.gt[0].obj_id, 1);
  EXPECT_DOUBLE_EQ(f.gt[0].pose.R(0, 1), 0.47867615);  // row-major
  EXPECT_DOUBLE_EQ(f.gt[0].pose.t.z(), 1112.83112737);
  EXPECT_NEAR(f.gt_info[0].visib_fract, 0.1996, 1e-4);
  // The BOP files round rotations to 8 digits of an already approximate matrix: orthonormal to about 1e-3.
  EXPECT_NEAR((f.gt[0].pose.R * f.gt[0].pose.R.transpose() - Eigen::Matrix3d::Identity()).norm(), 0, 1e-3);
  EXPECT_EQ(load_dataset(kLmo).object_name(12), "holepuncher");
  EXPECT_EQ(known_object_name("ycbv", 2), "cracker_box");
  EXPECT_EQ(known_object_name("tless", 2), "");
}

TEST(Ply, ReadsAsciiModelsWithNormalsAndColoursAndBinaryEvalModels) {
  const Dataset d = load_dataset(kLmo);
  const Mesh m = read_ply(d.model_path(1));
  EXPECT_EQ(m.vertices.size(), 5841u);
  EXPECT_EQ(m.faces.size(), 11678u);
  EXPECT_EQ(m.normals.size(), m.vertices.size());
  EXPECT_EQ(m.colors.size(), m.vertices.size());
  const Mesh e = read_ply(d.model_path(1, true));
  EXPECT_EQ(e.vertices.size(), 2825u);
  EXPECT_EQ(e.faces.size(), 5646u);
  EXPECT_TRUE(e.normals.empty());
  // The model fits its models_info bounding box.
  const ModelInfo& info = d.models.at(1);
  for (const auto& v : m.vertices)
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(v[k], info.min[k] - 0.01);
      EXPECT_LE(v[k], info.min[k] + info.size[k] + 0.01);
    }
}

TEST(Png, ReadsRealDepthAndRgbAndRoundTrips) {
  const Dataset d = load_dataset(kLmo);
  const DepthImage depth = read_depth_png(d.depth_path(2, 3));
  ASSERT_EQ(depth.width, 640);
  ASSERT_EQ(depth.height, 480);
  std::vector<std::uint16_t> valid;
  for (auto v : depth.pixels)
    if (v) valid.push_back(v);
  ASSERT_GT(valid.size(), depth.pixels.size() / 2);
  std::nth_element(valid.begin(), valid.begin() + static_cast<std::ptrdiff_t>(valid.size() / 2), valid.end());
  EXPECT_GT(valid[valid.size() / 2], 500);   // a table-top scene about a metre away, in mm
  EXPECT_LT(valid[valid.size() / 2], 2000);
  const RgbImage rgb = read_rgb_png(d.rgb_path(2, 3));
  EXPECT_EQ(rgb.width, 640);
  EXPECT_EQ(rgb.height, 480);
  const std::string dp = (temp_dir() / "depth.png").string(), rp = (temp_dir() / "rgb.png").string();
  write_depth_png(dp, depth);
  write_rgb_png(rp, rgb);
  EXPECT_EQ(read_depth_png(dp).pixels, depth.pixels);
  const RgbImage back = read_rgb_png(rp);
  ASSERT_EQ(back.pixels.size(), rgb.pixels.size());
  for (std::size_t i = 0; i < rgb.pixels.size(); i += 997)
    EXPECT_TRUE(back.pixels[i].r == rgb.pixels[i].r && back.pixels[i].g == rgb.pixels[i].g && back.pixels[i].b == rgb.pixels[i].b);
  EXPECT_THROW(read_depth_png(d.rgb_path(2, 3)), DataError);  // RGB is not 16-bit grey
}

TEST(ResultsCsv, ReadsTheSharedFilesAndRoundTrips) {
  const auto gt = read_results_csv(kLmo + "/peer_results/gt-pbrreal-rgb-mmodel_lmo-test_lmo.csv");
  EXPECT_EQ(gt.size(), 1445u);
  const auto peer = read_results_csv(kLmo + "/peer_results/cnos-fastsammegapose_lmo-test.csv");
  EXPECT_EQ(peer.size(), 1645u);
  const std::string path = (temp_dir() / "round.csv").string();
  write_results_csv(path, peer);
  const auto back = read_results_csv(path);
  ASSERT_EQ(back.size(), peer.size());
  for (std::size_t i = 0; i < peer.size(); ++i) {
    EXPECT_EQ(back[i].im_id, peer[i].im_id);
    EXPECT_EQ(back[i].score, peer[i].score);
    EXPECT_EQ(back[i].pose.R, peer[i].pose.R);
    EXPECT_EQ(back[i].pose.t, peer[i].pose.t);
  }
}

TEST(Metrics, AddAndAdiAgreeWithHandComputedValues) {
  // Four points of a square in the z = 0 plane.
  const std::vector<Eigen::Vector3f> pts = {{1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}};
  Pose truth;
  Pose shifted;
  shifted.t = {3, 4, 0};
  EXPECT_DOUBLE_EQ(add_error(truth, truth, pts), 0);
  EXPECT_DOUBLE_EQ(add_error(shifted, truth, pts), 5);  // every point moves by |(3, 4, 0)| = 5
  // A quarter turn about z maps the square onto itself: ADD sees sqrt(2) per point, ADI nothing.
  Pose turned;
  turned.R = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_NEAR(add_error(turned, truth, pts), std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(adi_error(turned, truth, pts), 0, 1e-6);
  // Shift by 0.5 along x: every shifted point is 0.5 from its own original, and no other point is nearer.
  Pose half;
  half.t = {0.5, 0, 0};
  EXPECT_NEAR(adi_error(half, truth, pts), 0.5, 1e-6);
  // Shift by 1.5 along x: estimated points (2.5,0), (1.5,1), (0.5,0), (1.5,-1). Each ground-truth point's nearest
  // estimated point: (1,0) -> (0.5,0) at 0.5, (0,1) and (0,-1) -> (0.5,0) at sqrt(1.25), (-1,0) -> (0.5,0) at 1.5.
  Pose far;
  far.t = {1.5, 0, 0};
  EXPECT_NEAR(adi_error(far, truth, pts), (0.5 + std::sqrt(1.25) + 1.5 + std::sqrt(1.25)) / 4, 1e-6);
  // ADI is not symmetric, and bop_toolkit's direction is ground truth to estimate. Three points on a line, unevenly
  // spaced, moved by 1:
  const std::vector<Eigen::Vector3f> line = {{0, 0, 0}, {1, 0, 0}, {1.2f, 0, 0}};
  Pose moved;
  moved.t = {1.0, 0, 0};  // estimated points (1,0), (2,0), (2.2,0)
  // Ground truth to estimate (bop_toolkit): 0 -> 1 at 1, 1 -> 1 at 0, 1.2 -> 1 at 0.2: mean 0.4.
  // Estimate to ground truth (the reverse): 1 -> 1 at 0, 2 -> 1.2 at 0.8, 2.2 -> 1.2 at 1.0: mean 0.6.
  EXPECT_NEAR(adi_error(moved, Pose{}, line), 0.4, 1e-6);
  EXPECT_NEAR(adi_error(Pose{}, moved, line), 0.6, 1e-6);  // the roles swapped: the other direction
  std::vector<Pose> pool = {moved};
  EXPECT_EQ(first_within(pool, Pose{}, line, true, 0.45), 0);   // 0.4 < 0.45: correct by bop_toolkit's ADI
  EXPECT_EQ(first_within(pool, Pose{}, line, true, 0.35), -1);
  EXPECT_NEAR(add_error(half, truth, pts), 0.5, 1e-12);
}

TEST(Metrics, FirstWithinAndPoseErrorAgreeWithTestingEachPoseOnItsOwn) {
  // Real eval models (the cat, ADD; the eggbox, ADI), a ground-truth pose, and pools of poses from nearly right to
  // far off: first_within must name the same pose as a loop over add_error / adi_error, or none when none is, and
  // PoseError (its index built once) must give each pose's add_error / adi_error exactly.
  const Dataset d = load_dataset(kLmo);
  std::mt19937 rng(5);
  std::normal_distribution<double> n01(0, 1);
  auto turn = [&](double deg) {
    Eigen::Vector3d axis(n01(rng), n01(rng), n01(rng));
    return Eigen::AngleAxisd(deg * M_PI / 180 * n01(rng), axis.normalized()).toRotationMatrix();
  };
  for (int obj : {6, 10}) {
    const auto pts = read_ply(d.model_path(obj, true)).vertices;
    const bool symmetric = d.models.at(obj).symmetric;
    const double threshold = 0.1 * d.models.at(obj).diameter;
    const PoseError error(pts, symmetric);
    int found = 0, none = 0;
    for (int trial = 0; trial < 40; ++trial) {
      Pose truth;
      truth.R = turn(180);
      truth.t = Eigen::Vector3d(100 * n01(rng), 100 * n01(rng), 900 + 100 * n01(rng));
      std::vector<Pose> pool(1 + trial % 3);
      for (Pose& p : pool) {
        const double scale = std::exp(3 + 2 * n01(rng));  // 0.4 to 1000 x a mm and 2 degrees
        p.R = turn(2 * scale) * truth.R;
        p.t = truth.t + scale * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
      }
      std::ptrdiff_t expected = -1;
      for (std::size_t k = 0; k < pool.size(); ++k) {
        const double e = symmetric ? adi_error(pool[k], truth, pts) : add_error(pool[k], truth, pts);
        EXPECT_EQ(error(pool[k], truth), e) << "object " << obj << ", trial " << trial;
        if (e < threshold && expected < 0) expected = static_cast<std::ptrdiff_t>(k);
      }
      EXPECT_EQ(first_within(pool, truth, pts, symmetric, threshold), expected) << "object " << obj << ", trial " << trial;
      (expected >= 0 ? found : none) += 1;
    }
    // Both outcomes occur, so the comparison above tested something either way.
    EXPECT_GT(found, 5) << obj;
    EXPECT_GT(none, 5) << obj;
    std::printf("object %d: %d pools with a correct pose, %d without\n", obj, found, none);
  }
  EXPECT_EQ(first_within({}, Pose{}, {{1, 0, 0}}, false, 1.0), -1);
}

TEST(Evaluation, GroundTruthScoresFullyAndThePeerIsScored) {
  const Dataset d = load_dataset(kLmo);
  const auto gt = evaluate(d, read_results_csv(kLmo + "/peer_results/gt-pbrreal-rgb-mmodel_lmo-test_lmo.csv"));
  EXPECT_EQ(gt.targets.size(), 1445u);
  EXPECT_DOUBLE_EQ(gt.average_recall, 1.0);
  for (const auto& [id, o] : gt.objects) EXPECT_EQ(o.correct, o.count) << d.object_name(id);
  const auto peer = evaluate(d, read_results_csv(kLmo + "/peer_results/cnos-fastsammegapose_lmo-test.csv"));
  EXPECT_EQ(peer.targets.size(), 1445u);
  EXPECT_GT(peer.average_recall, 0.2);  // MegaPose is a strong method; a broken metric would give ~0
  EXPECT_LT(peer.average_recall, 1.0);
  // The symmetric objects as bop_toolkit's adi scores them (62.8 % and 57.9 %; the reverse direction gave 66.1 % and
  // 56.4 %).
  EXPECT_EQ(peer.objects.at(10).correct, 113u);  // eggbox, of 180
  EXPECT_EQ(peer.objects.at(11).correct, 81u);   // glue, of 140
  std::printf("%s", format_recall_table(peer, "MegaPose (peer)").c_str());
}

TEST(Evaluation, AnObjectSeenTwiceIsOneTargetOfTwoInstancesMatchedAsBopMatchesThem) {
  // A dataset of LM-O's duck (object 9) seen twice in one image, without test_targets_bop19.json.
  const fs::path root = temp_dir() / "twins";
  fs::create_directories(root / "models");
  fs::create_directories(root / "test/000001");
  fs::copy_file(kLmo + "/models/obj_000009.ply", root / "models/obj_000009.ply", fs::copy_options::overwrite_existing);
  std::ofstream(root / "models/models_info.json")
      << R"({"9": {"diameter": 104.4, "min_x": -52, "min_y": -39, "min_z": -38, "size_x": 104, "size_y": 78, "size_z": 77}})";
  std::ofstream(root / "camera.json") << R"({"fx": 572.4, "fy": 573.6, "cx": 325.3, "cy": 242.0, "width": 640, "height": 480})";
  std::ofstream(root / "test/000001/scene_camera.json")
      << R"({"0": {"cam_K": [572.4, 0, 325.3, 0, 573.6, 242.0, 0, 0, 1], "depth_scale": 1.0}})";
  std::ofstream(root / "test/000001/scene_gt.json")
      << R"({"0": [{"obj_id": 9, "cam_R_m2c": [1, 0, 0, 0, 1, 0, 0, 0, 1], "cam_t_m2c": [-150, 0, 900]},
                   {"obj_id": 9, "cam_R_m2c": [1, 0, 0, 0, 1, 0, 0, 0, 1], "cam_t_m2c": [150, 0, 900]}]})";
  const Dataset d = load_dataset(root.string());
  const auto at = [](double x, double score) {
    Estimate e;
    e.scene_id = 1;
    e.obj_id = 9;
    e.score = score;
    e.pose.t = Eigen::Vector3d(x, 0, 900);
    return e;
  };
  const auto score = [&](const std::vector<Estimate>& estimates) {
    const EvaluationReport r = evaluate(d, estimates, EvaluationScope{{{1, 0}}, {}, false});
    EXPECT_EQ(r.targets.size(), 1u);  // one target, not one per instance
    EXPECT_EQ(r.objects.at(9).count, 2u);
    return r;
  };
  // One estimate at the second instance is right (it was scored against the first instance alone).
  const EvaluationReport second = score({at(152, 0.5)});
  EXPECT_EQ(second.objects.at(9).correct, 1u);
  EXPECT_TRUE(second.targets[0].correct);
  EXPECT_NEAR(*second.targets[0].error, 2.0, 1e-6);
  EXPECT_DOUBLE_EQ(second.targets[0].truth.t.x(), 150);
  EXPECT_DOUBLE_EQ(second.average_recall, 0.5);
  // Two estimates find both; two at the same instance find one, as an instance is matched once; the best two of three
  // are taken, by score.
  EXPECT_EQ(score({at(-149, 0.9), at(151, 0.4)}).objects.at(9).correct, 2u);
  EXPECT_EQ(score({at(-149, 0.9), at(-151, 0.8)}).objects.at(9).correct, 1u);
  EXPECT_EQ(score({at(-149, 0.9), at(400, 0.8), at(151, 0.1)}).objects.at(9).correct, 1u);
  EXPECT_EQ(score({at(-149, 0.1), at(400, 0.8), at(151, 0.9)}).objects.at(9).correct, 1u);
  EXPECT_EQ(score({at(-149, 0.7), at(400, 0.1), at(151, 0.9)}).objects.at(9).correct, 2u);
  const EvaluationReport none = score({at(0, 0.9)});  // between the two: 150 mm from either
  EXPECT_EQ(none.objects.at(9).correct, 0u);
  EXPECT_FALSE(none.targets[0].correct);
  EXPECT_NEAR(*none.targets[0].error, 150.0, 1e-6);
}

TEST(Evaluation, CommandLineReportHasTheDocumentedShape) {
  const std::string report = (temp_dir() / "report.json").string();
  const std::string out = run(std::string(POSE_APP_EXE) + " eval-results --dataset " + kLmo + " --results " + kLmo +
                              "/peer_results/gt-pbrreal-rgb-mmodel_lmo-test_lmo.csv --report " + report);
  EXPECT_NE(out.find("Average"), std::string::npos) << out;
  EXPECT_NE(out.find("100.0%"), std::string::npos) << out;
  std::ifstream in(report);
  const auto j = nlohmann::json::parse(in);
  EXPECT_DOUBLE_EQ(j["average_recall"].get<double>(), 1.0);
  EXPECT_EQ(j["objects"]["1"]["count"].get<int>(), 175);  // ape: a target in 175 of the 200 frames
  EXPECT_DOUBLE_EQ(j["objects"]["10"]["recall"].get<double>(), 1.0);
  EXPECT_EQ(j["estimates"].size(), 1445u);
  EXPECT_EQ(j["estimates"][0]["metric"], "ADD");
}

// A results file that leaves images out: by default their targets count as misses (BOP); with
// --covered-images-only only the mentioned images count.
TEST(Evaluation, MissingImagesCountAsMissesUnlessAskedOtherwise) {
  const fs::path csv = temp_dir() / "first_images.csv";
  {
    std::ifstream in(kLmo + "/peer_results/gt-pbrreal-rgb-mmodel_lmo-test_lmo.csv");
    std::ofstream out(csv);
    std::string line;
    std::getline(in, line);
    out << line << "\n";
    std::set<std::string> images;
    while (std::getline(in, line)) {
      const std::string image = line.substr(0, line.find(',', line.find(',') + 1));  // "scene_id,im_id"
      if (images.size() == 10 && !images.count(image)) continue;
      images.insert(image);
      out << line << "\n";
    }
  }
  const std::string all = (temp_dir() / "all.json").string(), covered = (temp_dir() / "covered.json").string();
  run(std::string(POSE_APP_EXE) + " eval-results --dataset " + kLmo + " --results " + csv.string() + " --report " + all);
  run(std::string(POSE_APP_EXE) + " eval-results --covered-images-only --dataset " + kLmo + " --results " + csv.string() +
      " --report " + covered);
  std::ifstream a(all), c(covered);
  const auto ja = nlohmann::json::parse(a), jc = nlohmann::json::parse(c);
  EXPECT_EQ(ja["estimates"].size(), 1445u);
  EXPECT_LT(ja["average_recall"].get<double>(), 0.2);  // 10 of 200 images answered
  EXPECT_GT(jc["estimates"].size(), 30u);
  EXPECT_LT(jc["estimates"].size(), 100u);
  EXPECT_DOUBLE_EQ(jc["average_recall"].get<double>(), 1.0);
}

// Broken files: each is rejected with a DataError naming the file and the problem.
TEST(BrokenFiles, EveryReaderRejectsMalformedInputWithAClearMessage) {
  const fs::path dir = temp_dir() / "broken";
  fs::create_directories(dir);
  auto write = [&](const std::string& name, const std::string& bytes) {
    std::ofstream(dir / name, std::ios::binary) << bytes;
    return (dir / name).string();
  };
  const std::string good_ply =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  EXPECT_EQ(parse_ply(good_ply, "good.ply").faces.size(), 1u);
  struct Case {
    std::string file, bytes, phrase;
  };
  const std::vector<Case> plys = {
      {"no_magic.ply", "plx\n", "no 'ply' magic"},
      {"no_end.ply", "ply\nformat ascii 1.0\nelement vertex 1\n", "no end_header"},
      {"big_endian.ply", "ply\nformat binary_big_endian 1.0\nend_header\n", "binary_big_endian"},
      {"too_few_vertices.ply",
       "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 0 0\n",
       "unexpected end of data"},
      {"bad_index.ply",
       "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
       "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n3 0 1 7\n",
       "refers to vertex"},
      {"truncated_binary.ply",
       std::string("ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                   "property float z\nend_header\n") + std::string(10, '\0'),
       "truncated binary data"},
      {"huge_count.ply", "ply\nformat ascii 1.0\nelement vertex 999999999999\nproperty float x\nend_header\n",
       "exceeds the file size"},
      {"no_xyz.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float q\nend_header\n1\n", "lacks x, y or z"},
      {"bad_type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n", "unknown property type"},
  };
  for (const Case& c : plys) {
    const std::string path = write(c.file, c.bytes);
    test::expect_rejected([&] { read_ply(path); }, c.file, c.phrase);
  }
  // PNG: not a PNG, a truncated one, a missing one.
  const std::string rgb_bytes = [] {
    std::ifstream in(kLmo + "/test/000002/rgb/000003.png", std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }();
  const std::vector<Case> pngs = {{"not_png.png", "hello", "not a PNG"},
                                  {"truncated.png", rgb_bytes.substr(0, 5000), "PNG error"},
                                  {"missing.png", "", "cannot open"}};
  for (const Case& c : pngs) {
    const std::string path = c.file == "missing.png" ? (dir / c.file).string() : write(c.file, c.bytes);
    if (c.file == "missing.png") fs::remove(path);
    test::expect_rejected([&] { read_rgb_png(path); }, c.file, c.phrase);
  }
  // JSON: a dataset whose camera.json is malformed, or lacks a field.
  const fs::path ds = dir / "dataset";
  fs::create_directories(ds / "models");
  for (const auto& [text, phrase] : std::vector<std::pair<std::string, std::string>>{
           {"{\"fx\": 1, ", "invalid JSON"}, {"{\"fx\": 1, \"fy\": 1, \"cx\": 0, \"cy\": 0, \"width\": 640}", "missing \"height\""},
           {"{\"fx\": \"a\", \"fy\": 1, \"cx\": 0, \"cy\": 0, \"width\": 6, \"height\": 4}", "\"fx\" is not a number"},
           {"{\"fx\": 1e999, \"fy\": 1, \"cx\": 0, \"cy\": 0, \"width\": 6, \"height\": 4}", "number overflow"}}) {
    std::ofstream(ds / "camera.json") << text;
    test::expect_rejected([&] { load_dataset(ds.string()); }, "camera.json", phrase);
  }
  // CSV: wrong header, wrong field counts, bad numbers.
  const std::vector<Case> csvs = {
      {"header.csv", "a,b\n", "expected the header"},
      {"fields.csv", "scene_id,im_id,obj_id,score,R,t,time\n2,3,1,1.0\n", "expected 7 fields"},
      {"rotation.csv", "scene_id,im_id,obj_id,score,R,t,time\n2,3,1,1.0,1 0 0 0 1 0 0 0,0 0 0,1\n", "R needs 9 numbers"},
      {"number.csv", "scene_id,im_id,obj_id,score,R,t,time\n2,3,1,x,1 0 0 0 1 0 0 0 1,0 0 0,1\n", "score holds 'x'"},
      {"huge_id.csv", "scene_id,im_id,obj_id,score,R,t,time\n3e111,3,1,1,1 0 0 0 1 0 0 0 1,0 0 0,1\n", "scene_id must be a whole number"},
      {"fraction_id.csv", "scene_id,im_id,obj_id,score,R,t,time\n2,3,1.5,1,1 0 0 0 1 0 0 0 1,0 0 0,1\n", "obj_id must be a whole number"}};
  for (const Case& c : csvs) {
    const std::string path = write(c.file, c.bytes);
    test::expect_rejected([&] { read_results_csv(path); }, c.file, c.phrase);
  }
}

TEST(BadInputs, EachGivesOneClearMessageNamingTheFile) {
  // A dataset of one object and one 8 x 6 frame; each case breaks one file and restores it.
  const fs::path root = temp_dir() / "bad_inputs";
  const fs::path scene = root / "test" / "000001";
  fs::create_directories(root / "models");
  fs::create_directories(scene / "depth");
  auto write = [](const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; };
  const std::string camera = R"({"fx": 10, "fy": 10, "cx": 4, "cy": 3, "width": 8, "height": 6})";
  const std::string scene_camera = R"({"0": {"cam_K": [10, 0, 4, 0, 10, 3, 0, 0, 1]}})";
  const std::string ply_header =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 4\nproperty list uchar int vertex_indices\nend_header\n";
  const std::string faces = "3 0 1 2\n3 0 1 3\n3 0 2 3\n3 1 2 3\n";
  const std::string tetrahedron = ply_header + "0 0 0\n10 0 0\n0 10 0\n0 0 10\n" + faces;
  write(root / "camera.json", camera);
  write(root / "models" / "models_info.json",
        R"({"1": {"diameter": 14.2, "min_x": 0, "min_y": 0, "min_z": 0, "size_x": 10, "size_y": 10, "size_z": 10}})");
  write(root / "models" / "obj_000001.ply", tetrahedron);
  write(scene / "scene_camera.json", scene_camera);
  DepthImage depth;
  depth.width = 8;
  depth.height = 6;
  depth.pixels.assign(48, 500);
  write_depth_png((scene / "depth" / "000000.png").string(), depth);
  const Dataset d = load_dataset(root.string());
  ASSERT_NO_THROW(load_frame(d, load_scene(d, 1), 0));
  ASSERT_NO_THROW(load_object_model(d, 1));

  // A depth image whose size differs from the camera's.
  DepthImage small = depth;
  small.width = 5;
  small.height = 4;
  small.pixels.assign(20, 500);
  write_depth_png((scene / "depth" / "000000.png").string(), small);
  test::expect_rejected([&] { load_frame(d, load_scene(d, 1), 0); }, "depth/000000.png", "the camera says 8 x 6");
  write_depth_png((scene / "depth" / "000000.png").string(), depth);

  // A camera without cam_K, and one with a focal length of 0.
  write(scene / "scene_camera.json", R"({"0": {"depth_scale": 1.0}})");
  test::expect_rejected([&] { load_scene(d, 1); }, "scene_camera.json", "missing \"cam_K\"");
  write(scene / "scene_camera.json", R"({"0": {"cam_K": [0, 0, 4, 0, 10, 3, 0, 0, 1]}})");
  test::expect_rejected([&] { load_scene(d, 1); }, "scene_camera.json", "positive focal lengths");
  write(scene / "scene_camera.json", scene_camera);

  // Ground truth naming an object the dataset does not have.
  write(scene / "scene_gt.json", R"({"0": [{"obj_id": 9, "cam_R_m2c": [1, 0, 0, 0, 1, 0, 0, 0, 1], "cam_t_m2c": [0, 0, 500]}]})");
  test::expect_rejected([&] { load_scene(d, 1); }, "scene_gt.json", "object 9 is not in models/models_info.json");
  fs::remove(scene / "scene_gt.json");

  // NaN and degenerate meshes.
  const fs::path mesh = root / "models" / "obj_000001.ply";
  write(mesh, ply_header + "0 0 0\nnan 0 0\n0 10 0\n0 0 10\n" + faces);
  test::expect_rejected([&] { load_object_model(d, 1); }, "obj_000001.ply", "vertex 1 is not finite");
  write(mesh, ply_header + "1 2 3\n1 2 3\n1 2 3\n1 2 3\n" + faces);
  test::expect_rejected([&] { load_object_model(d, 1); }, "obj_000001.ply", "degenerate");
  write(mesh,
        "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
        "0 0 0\n1 1 1\n");
  test::expect_rejected([&] { load_object_model(d, 1); }, "obj_000001.ply", "no faces");
  write(mesh, tetrahedron);

  // An empty mask: no visible pixel of the object. Every rate is 0, none NaN; sizes that differ are refused.
  ObjectPrediction p;
  p.probability.width = p.coordinates.width = 8;
  p.probability.height = p.coordinates.height = 6;
  p.probability.pixels.assign(48, 0.9f);
  p.coordinates.pixels.assign(48, Candidates{});
  Image<std::uint8_t> empty;
  empty.width = 8;
  empty.height = 6;
  empty.pixels.assign(48, 0);
  Image<Eigen::Vector3f> truth;
  truth.width = 8;
  truth.height = 6;
  truth.pixels.assign(48, Eigen::Vector3f::Zero());
  const PredictionQuality q = prediction_quality(p, empty, truth);
  EXPECT_EQ(q.visible, 0u);
  EXPECT_EQ(q.predicted, 48u);
  for (double r : {q.precision(), q.recall(), q.true_ratio(), q.inlier_ratio(), q.patch_pixels(), q.ring_support()})
    EXPECT_EQ(r, 0.0);
  empty.pixels.resize(47);
  EXPECT_THROW(prediction_quality(p, empty, truth), std::invalid_argument);
}
