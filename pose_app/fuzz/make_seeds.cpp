// Writes one small valid input per reader into <dir>/<reader>/, the fuzzers' starting corpus: libFuzzer gets past
// the magic numbers and headers of the binary formats from these rather than by chance.
//
//   pose_fuzz_seeds DIR
#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
#include <string>

#include "fuzz_support.hpp"
#include "pose/forest.hpp"
#include "pose/image.hpp"
#include "pose/predictor.hpp"
#include "pose/results.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: pose_fuzz_seeds DIR\n";
    return 2;
  }
  const std::string dir = argv[1];
  for (const char* r : {"ply", "depth_png", "rgb_png", "results_csv", "forest", "prediction", "bop_json"})
    std::filesystem::create_directories(dir + "/" + r);
  using pose::fuzz::write_text;
  write_text(dir + "/ply/ascii.ply",
             "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
             "property float nx\nproperty float ny\nproperty float nz\nproperty uchar red\nproperty uchar green\n"
             "property uchar blue\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
             "0 0 0 0 0 1 255 0 0\n10 0 0 0 0 1 0 255 0\n0 10 0 0 0 1 0 0 255\n3 0 1 2\n");
  {
    std::string bin = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
    const float v[9] = {0, 0, 0, 10, 0, 0, 0, 10, 0};
    bin.append(reinterpret_cast<const char*>(v), sizeof v);
    const unsigned char three = 3;
    const int idx[3] = {0, 1, 2};
    bin.push_back(static_cast<char>(three));
    bin.append(reinterpret_cast<const char*>(idx), sizeof idx);
    write_text(dir + "/ply/binary.ply", bin);
  }
  pose::DepthImage depth;
  depth.width = 4;
  depth.height = 3;
  depth.pixels = {0, 500, 501, 65535, 700, 0, 800, 900, 1000, 1100, 0, 1200};
  pose::write_depth_png(dir + "/depth_png/depth.png", depth);
  pose::RgbImage rgb;
  rgb.width = 3;
  rgb.height = 2;
  rgb.pixels = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {10, 20, 30}, {40, 50, 60}, {70, 80, 90}};
  pose::write_rgb_png(dir + "/rgb_png/rgb.png", rgb);
  pose::Estimate e;
  e.scene_id = 2;
  e.im_id = 3;
  e.obj_id = 1;
  e.score = 0.5;
  e.pose.t = {10, -20, 800};
  e.time_s = 0.2;
  pose::write_results_csv(dir + "/results_csv/results.csv", {e, e});
  pose::Forest f;
  f.objects = {1};
  f.focal_length = 572.4f;
  f.colour_sigma = 1.5f;
  f.box_min = {Eigen::Vector3f(-40, -40, -40)};
  f.box_size = {Eigen::Vector3f(80, 80, 80)};
  pose::Forest::Tree t;
  pose::Forest::Node split;
  split.kind = 1;
  split.threshold = 12;
  split.o1x = 3;
  split.o2y = -4;
  split.child = 1;
  pose::Forest::Node leaf0, leaf1;
  leaf0.child = 0;
  leaf1.child = 1;
  t.nodes = {split, leaf0, leaf1};
  t.distribution = {0.8f, 0.2f, 0.1f, 0.9f};
  const float nan = std::numeric_limits<float>::quiet_NaN();
  t.modes = {Eigen::Vector3f(nan, nan, nan), Eigen::Vector3f(1, 2, 3)};
  f.trees = {t, t};
  f.trees[1].role = pose::Forest::Role::coordinates;
  f.save(dir + "/forest/tiny.forest");
  // With an auto-context tree, whose split reads the first layer's probability of object 1 (class 1) nearby.
  pose::Forest::Tree context = t;
  context.role = pose::Forest::Role::context;
  context.nodes[0].kind = 3;
  context.nodes[0].c1 = 1;
  context.nodes[0].threshold = 128;
  context.modes = {Eigen::Vector3f(nan, nan, nan), Eigen::Vector3f(nan, nan, nan)};
  f.trees.push_back(context);
  f.save(dir + "/forest/context.forest");
  pose::ObjectPrediction p;
  p.obj_id = 1;
  p.probability.width = p.coordinates.width = 2;
  p.probability.height = p.coordinates.height = 2;
  p.probability.pixels = {0.f, 0.25f, 0.5f, 1.f};
  pose::Candidates c;
  c[0] = Eigen::Vector3f(1, 2, 3);
  c[1] = c[2] = Eigen::Vector3f(nan, nan, nan);
  p.coordinates.pixels.assign(4, c);
  pose::write_prediction_file(dir + "/prediction/tiny.pred", p);
  // BOP JSON: the first byte picks the file (0 camera.json, 1 models_info, 2 targets, 3 scene_camera, 4 scene_gt,
  // 5 scene_gt_info).
  write_text(dir + "/bop_json/camera", std::string(1, '\0') +
                                           R"({"fx": 572.4, "fy": 573.6, "cx": 325.3, "cy": 242.0, "width": 640, "height": 480})");
  write_text(dir + "/bop_json/models_info",
             std::string(1, '\1') + R"({"1": {"diameter": 102.1, "min_x": -37.9, "min_y": -38.8, "min_z": -45.9, "size_x": 75.9, "size_y": 77.6, "size_z": 91.8, "symmetries_discrete": [], "name": "ape"}})");
  write_text(dir + "/bop_json/models_info_symmetric",
             std::string(1, '\1') + R"({"10": {"diameter": 164.6, "min_x": -50.0, "min_y": -54.0, "min_z": -37.0, "size_x": 100.0, "size_y": 108.0, "size_z": 74.0, "symmetries_discrete": [[-1, 0, 0, 0.2, 0, -1, 0, 0.7, 0, 0, 1, 0, 0, 0, 0, 1]], "symmetries_continuous": [{"axis": [0, 0, 1], "offset": [0, 0, 0]}]}})");
  write_text(dir + "/bop_json/targets", std::string(1, '\2') + R"([{"scene_id": 2, "im_id": 3, "obj_id": 1, "inst_count": 1}])");
  write_text(dir + "/bop_json/scene_camera",
             std::string(1, '\3') + R"({"3": {"cam_K": [572.4, 0, 325.3, 0, 573.6, 242.0, 0, 0, 1], "depth_scale": 0.1}})");
  write_text(dir + "/bop_json/scene_gt",
             std::string(1, '\4') + R"({"3": [{"cam_R_m2c": [1, 0, 0, 0, 1, 0, 0, 0, 1], "cam_t_m2c": [1, 2, 800], "obj_id": 1}]})");
  write_text(dir + "/bop_json/scene_gt_info",
             std::string(1, '\5') + R"({"3": [{"bbox_obj": [1, 2, 30, 40], "bbox_visib": [1, 2, 30, 40], "px_count_all": 100, "px_count_valid": 90, "px_count_visib": 80, "visib_fract": 0.8}]})");
  return 0;
}
