// libFuzzer targets for pose_app's readers, one per build (POSE_FUZZ_<READER>): any input either reads or throws
// pose::DataError naming the file. Any other exception, a crash or a sanitizer report is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_support.hpp"
#include "pose/bop.hpp"
#include "pose/error.hpp"
#include "pose/forest.hpp"
#include "pose/frame.hpp"
#include "pose/image.hpp"
#include "pose/mesh.hpp"
#include "pose/predictor.hpp"
#include "pose/results.hpp"

namespace {

using pose::fuzz::scratch_dir;

#if defined(POSE_FUZZ_BOP_JSON)
// A small valid dataset; the first input byte picks the JSON file the rest of the input replaces.
struct Fixture {
  std::string root = scratch_dir() + "/lmo";
  const char* camera = R"({"fx": 572.4, "fy": 573.6, "cx": 325.3, "cy": 242.0, "width": 640, "height": 480, "depth_scale": 1.0})";
  const char* models_info = R"({"1": {"diameter": 102.1, "min_x": -37.9, "min_y": -38.8, "min_z": -45.9, "size_x": 75.9, "size_y": 77.6, "size_z": 91.8}})";
  const char* scene_camera = R"({"3": {"cam_K": [572.4, 0, 325.3, 0, 573.6, 242.0, 0, 0, 1], "depth_scale": 1.0}})";
  Fixture() {
    std::filesystem::create_directories(root + "/models");
    std::filesystem::create_directories(root + "/test/000002");
    reset();
  }
  void reset() const {
    pose::fuzz::write_text(root + "/camera.json", camera);
    pose::fuzz::write_text(root + "/models/models_info.json", models_info);
    pose::fuzz::write_text(root + "/test/000002/scene_camera.json", scene_camera);
    std::filesystem::remove(root + "/test_targets_bop19.json");
    std::filesystem::remove(root + "/test/000002/scene_gt.json");
    std::filesystem::remove(root + "/test/000002/scene_gt_info.json");
  }
  std::string file(std::uint8_t pick) const {
    switch (pick % 6) {
      case 0: return root + "/camera.json";
      case 1: return root + "/models/models_info.json";
      case 2: return root + "/test_targets_bop19.json";
      case 3: return root + "/test/000002/scene_camera.json";
      case 4: return root + "/test/000002/scene_gt.json";
      default: return root + "/test/000002/scene_gt_info.json";
    }
  }
};
#endif

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
#if defined(POSE_FUZZ_BOP_JSON)
  static const Fixture fixture;
  if (size == 0) return 0;
  pose::fuzz::write_bytes(fixture.file(data[0]), data + 1, size - 1);
  try {
    const pose::Dataset d = pose::load_dataset(fixture.root);
    (void)pose::load_scene(d, 2);
    (void)pose::test_images(d);
    for (const auto& [id, info] : d.models) (void)d.object_name(id);
  } catch (const pose::DataError&) {
  }
  fixture.reset();
#else
  const std::string path = scratch_dir() + "/input";
  pose::fuzz::write_bytes(path, data, size);
  try {
#if defined(POSE_FUZZ_PLY)
    (void)pose::read_ply(path);
#elif defined(POSE_FUZZ_DEPTH_PNG)
    (void)pose::read_depth_png(path);
#elif defined(POSE_FUZZ_RGB_PNG)
    (void)pose::read_rgb_png(path);
#elif defined(POSE_FUZZ_RESULTS_CSV)
    (void)pose::read_results_csv(path);
#elif defined(POSE_FUZZ_FOREST)
    // A forest that loads must also predict: its node links, leaf indices and context classes are in range.
    const pose::Forest f = pose::Forest::load(path);
    pose::Frame tiny;
    tiny.camera.width = tiny.camera.height = 5;
    tiny.camera.fx = tiny.camera.fy = 500;
    tiny.depth = pose::filled_image<std::uint16_t>(5, 5, 700);
    tiny.depth.at(1, 2) = 0;
    tiny.rgb = pose::filled_image(5, 5, pose::Rgb{90, 140, 200});
    std::vector<pose::ObjectPrediction> out;
    f.predict(tiny, f.objects, out, 1);
#elif defined(POSE_FUZZ_PREDICTION)
    (void)pose::read_prediction_file(path, 1);
#else
#error "define one POSE_FUZZ_<READER>"
#endif
  } catch (const pose::DataError&) {
  }
#endif
  return 0;
}
