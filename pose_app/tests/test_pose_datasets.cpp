// pose_app on a BOP dataset it has never seen: no models_eval/, meshes without colour, no scene_gt_info.json, depth
// in 0.1 mm with saturated pixels, objects without known names; train -> predict -> eval -> absent, as a user runs it.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "pose/backgrounds.hpp"
#include "pose/bop.hpp"
#include "pose/composite.hpp"
#include "pose/mesh.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace pose;
using pose::test::kLmo;
using pose::test::process_dir;
using pose::test::run;
using pose::test::tiny_backgrounds;

namespace {

/// A mesh as ASCII PLY with vertices and faces only: no normals, no colour.
void write_plain_ply(const std::string& path, const Mesh& m) {
  std::ofstream out(path);
  out << "ply\nformat ascii 1.0\nelement vertex " << m.vertices.size()
      << "\nproperty float x\nproperty float y\nproperty float z\nelement face " << m.faces.size()
      << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const auto& v : m.vertices) out << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (const auto& f : m.faces) out << "3 " << f[0] << " " << f[1] << " " << f[2] << "\n";
}

/// The test's dataset "shelf": LM-O's cat and duck as objects 3 and 7 without colour, a 320 x 240 camera with depth in
/// 0.1 mm, and one test scene of two frames made of real background frames, written without scene_gt_info.json.
struct TinyDataset {
  std::string root, backgrounds;
};

const TinyDataset& tiny() {
  static const TinyDataset t = [] {
    TinyDataset d;
    d.backgrounds = tiny_backgrounds(process_dir() / "backgrounds");
    d.root = (process_dir() / "shelf").string();
    fs::create_directories(d.root + "/models");
    const Dataset lmo = load_dataset(kLmo);
    nlohmann::json info;
    for (const auto& [ours, theirs] : {std::pair{3, 6}, std::pair{7, 9}}) {
      write_plain_ply(d.root + "/models/obj_" + pad6(ours) + ".ply", read_ply(lmo.model_path(theirs)));
      const ModelInfo& m = lmo.models.at(theirs);
      info[std::to_string(ours)] = {{"diameter", m.diameter}, {"min_x", m.min.x()}, {"min_y", m.min.y()},
                                    {"min_z", m.min.z()},     {"size_x", m.size.x()}, {"size_y", m.size.y()},
                                    {"size_z", m.size.z()}};
    }
    std::ofstream(d.root + "/models/models_info.json") << info.dump(1);
    std::ofstream(d.root + "/camera.json")
        << R"({"fx": 300.0, "fy": 300.0, "cx": 160.0, "cy": 120.0, "width": 320, "height": 240, "depth_scale": 0.1})";
    // The test scene: composite frames of the two objects, depth written in 0.1 mm, a saturated corner.
    const Dataset shelf = load_dataset(d.root);
    const BackgroundSet bg = load_backgrounds(d.backgrounds);
    CompositeParams cp;
    cp.max_objects = 2;
    cp.min_distance_mm = 500;
    cp.max_distance_mm = 800;
    const CompositeScenes scenes(shelf, bg, cp);
    const std::string scene = d.root + "/test/000004";
    fs::create_directories(scene + "/rgb");
    fs::create_directories(scene + "/depth");
    nlohmann::json cams, gts;
    for (int im = 0; im < 2; ++im) {
      CompositeScene c = scenes.make(40 + static_cast<unsigned>(im));
      for (std::uint16_t& v : c.depth.pixels) v = static_cast<std::uint16_t>(std::min(65534, 10 * v));
      for (int y = 0; y < 10; ++y)
        for (int x = 0; x < 10; ++x) c.depth.at(x, y) = 65535;
      write_depth_png(scene + "/depth/" + pad6(im) + ".png", c.depth);
      write_rgb_png(scene + "/rgb/" + pad6(im) + ".png", c.rgb);
      cams[std::to_string(im)] = {{"cam_K", {300.0, 0.0, 160.0, 0.0, 300.0, 120.0, 0.0, 0.0, 1.0}}, {"depth_scale", 0.1}};
      gts[std::to_string(im)] = nlohmann::json::array();
      for (const CompositeInstance& in : c.instances) {
        const Pose& p = in.pose;
        gts[std::to_string(im)].push_back(
            {{"obj_id", in.obj_id},
             {"cam_R_m2c", {p.R(0, 0), p.R(0, 1), p.R(0, 2), p.R(1, 0), p.R(1, 1), p.R(1, 2), p.R(2, 0), p.R(2, 1), p.R(2, 2)}},
             {"cam_t_m2c", {p.t.x(), p.t.y(), p.t.z()}}});
      }
    }
    std::ofstream(scene + "/scene_camera.json") << cams.dump(1);
    std::ofstream(scene + "/scene_gt.json") << gts.dump(1);
    return d;
  }();
  return t;
}

/// The number in the `column`-th field (0-based, split at '|') of the table row that starts with `name`, or -1.
double table_value(const std::string& out, const std::string& name, int column) {
  std::istringstream in(out);
  for (std::string line; std::getline(in, line);) {
    if (line.compare(0, name.size(), name) != 0) continue;
    std::size_t at = 0;
    for (int k = 0; k < column && at != std::string::npos; ++k) at = line.find('|', at + 1);
    if (at == std::string::npos) return -1;
    return std::atof(line.c_str() + at + 1);
  }
  return -1;
}

}  // namespace

TEST(AnyBopDataset, TrainsPredictsAndEvaluatesWithoutModelsEvalColourOrGtInfo) {
  const TinyDataset& d = tiny();
  ASSERT_FALSE(fs::exists(d.root + "/models_eval"));
  ASSERT_FALSE(fs::exists(d.root + "/test/000004/scene_gt_info.json"));
  const std::string exe = POSE_APP_EXE, forest = (process_dir() / "shelf.forest").string();
  int rc = 0;
  const std::string train = run(exe + " train --dataset " + d.root + " --backgrounds " + d.backgrounds + " --out " +
                                    forest + " --frames 6 --desk-scenes 3 --hard-negatives 30 --depth 8 --features 20 --seed 3 --threads 2", &rc);
  ASSERT_EQ(rc, 0) << train;
  EXPECT_NE(train.find("no mesh has vertex colours: depth features only"), std::string::npos) << train;
  EXPECT_NE(train.find("resting poses"), std::string::npos) << train;  // nothing says which model axis is up
  // The ground truth checked against the depth finds the objects: the depth is read in the scene's 0.1 mm.
  const std::string pred = run(exe + " predict --dataset " + d.root + " --forest " + forest, &rc);
  ASSERT_EQ(rc, 0) << pred;
  EXPECT_GT(table_value(pred, "obj_000003", 1), 100) << pred;
  EXPECT_GT(table_value(pred, "obj_000007", 1), 100) << pred;
  const std::string out = (process_dir() / "shelf_eval").string();
  const std::string ev = run(exe + " eval --dataset " + d.root + " --predictor forest --forest " + forest +
                                 " --method both --overlay-every 1 --out " + out, &rc);
  ASSERT_EQ(rc, 0) << ev;
  EXPECT_NE(ev.find("has no models_eval/"), std::string::npos) << ev;
  EXPECT_NE(ev.find("obj_000003"), std::string::npos) << ev;  // no name known for them: the BOP id
  EXPECT_NE(ev.find("obj_000007"), std::string::npos) << ev;
  EXPECT_TRUE(fs::exists(out + "/crf_shelf-test.csv"));
  EXPECT_TRUE(fs::exists(out + "/ransac_shelf-test.csv"));
  std::ifstream in(out + "/report.json");
  const auto report = nlohmann::json::parse(in);
  EXPECT_EQ(report["methods"]["crf"]["objects"]["3"]["name"], "obj_000003");
  EXPECT_EQ(report["methods"]["ransac"]["objects"].size(), 2u);
  // The same forest on frames that show neither object: the report counts the poses it answers there.
  const std::string absent = run(exe + " absent --dataset " + d.root + " --predictor forest --forest " + forest +
                                     " --frames " + d.backgrounds + " --out " + out + "/absent", &rc);
  ASSERT_EQ(rc, 0) << absent;
  EXPECT_NE(absent.find("Absent objects"), std::string::npos) << absent;
  std::ifstream ain(out + "/absent/report.json");
  const auto a = nlohmann::json::parse(ain);
  EXPECT_EQ(a["methods"]["crf"]["pairs"], 6);  // 3 frames x 2 objects
}

TEST(AnyBopDataset, MinScoreDecidesWhatIsAnAnswer) {
  const TinyDataset& d = tiny();
  const std::string exe = POSE_APP_EXE, forest = (process_dir() / "shelf_oracle").string();
  int rc = 0;
  // With the oracle's predictions the objects are found; a threshold above any score (scores are at most 1) answers
  // "no pose" for every object, and says why.
  const std::string found = run(exe + " estimate --dataset " + d.root + " --scene 4 --frame 0 --method both "
                                      "--predictor oracle --inlier-ratio 0.5 --out " + forest, &rc);
  ASSERT_EQ(rc, 0) << found;
  const auto j = nlohmann::json::parse(found.substr(found.find('{'), found.rfind('}') - found.find('{') + 1));
  std::size_t answers = 0;
  for (const auto& e : j["methods"]["crf"]) answers += e["found"].get<bool>();
  EXPECT_GE(answers, 1u) << found;
  for (const auto& e : j["methods"]["crf"])
    if (e["found"].get<bool>()) {
      EXPECT_LE(e["score"].get<double>(), 1.0);
      EXPECT_GE(e["score"].get<double>(), 0.0);
    }
  const std::string none = run(exe + " estimate --dataset " + d.root + " --scene 4 --frame 0 --method both "
                                     "--predictor oracle --inlier-ratio 0.5 --min-score 1.01 --out " + forest, &rc);
  ASSERT_EQ(rc, 0) << none;
  const auto k = nlohmann::json::parse(none.substr(none.find('{'), none.rfind('}') - none.find('{') + 1));
  for (const auto& m : {"crf", "ransac"})
    for (const auto& e : k["methods"][m]) {
      EXPECT_FALSE(e["found"].get<bool>());
      EXPECT_NE(e["reason"].get<std::string>().find("accepted from 1.010"), std::string::npos) << e.dump();
    }
}
