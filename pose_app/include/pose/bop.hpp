#pragma once
// A dataset in the BOP format (bop_toolkit docs/bop_datasets_format.md): camera.json, models/models_info.json,
// models/obj_XXXXXX.ply, models_eval/, and per test scene scene_camera.json, scene_gt.json, scene_gt_info.json,
// depth/ and rgb/ PNGs. Every malformed or missing file throws DataError naming it.

#include <array>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "pose/geometry.hpp"
#include "pose/symmetry.hpp"

namespace pose {

struct ModelInfo {
  std::string name;     ///< models_info.json's optional "name", else the known name of the BOP dataset's object
  double diameter = 0;  ///< mm
  Eigen::Vector3d min = Eigen::Vector3d::Zero(), size = Eigen::Vector3d::Zero();
  bool symmetric = false;  ///< symmetries_discrete or symmetries_continuous present: scored by ADI
  Symmetries symmetries;   ///< the transforms themselves
};

struct GtInstance {
  int obj_id = 0;
  Pose pose;
};

struct GtInfo {
  int px_count_all = 0, px_count_valid = 0, px_count_visib = 0;
  double visib_fract = 0;
  std::array<int, 4> bbox_obj{}, bbox_visib{};
};

struct SceneFrame {
  Camera camera;                   ///< from scene_camera.json (cam_K, depth_scale) and the dataset's image size
  std::vector<GtInstance> gt;      ///< empty if the scene has no scene_gt.json
  std::vector<GtInfo> gt_info;     ///< parallel to gt, empty if no scene_gt_info.json
};

struct Scene {
  int id = 0;
  std::string dir;
  std::map<int, SceneFrame> frames;  ///< by image id
};

struct Target {
  int scene_id = 0, im_id = 0, obj_id = 0, inst_count = 1;
};

struct Dataset {
  std::string root;
  std::string name;                 ///< the BOP dataset's name: its folder's name up to a '-' or '_' ("ycbv-val": ycbv)
  Camera camera;
  std::map<int, ModelInfo> models;  ///< by object id, from models/models_info.json
  std::vector<Target> targets;      ///< test_targets_bop19.json if present

  /// The mesh of an object: models/obj_ID.ply, or with `eval` models_eval/obj_ID.ply when that folder exists (BOP's
  /// evaluation meshes) and models/ otherwise.
  std::string model_path(int obj_id, bool eval = false) const;
  bool has_models_eval = false;     ///< models_eval/ exists
  /// The object's name: models_info.json's "name", the known one of a BOP dataset (LINEMOD and LM-O, YCB-Video),
  /// or its BOP id as obj_000005.
  std::string object_name(int obj_id) const;
  std::string depth_path(int scene_id, int im_id) const;
  std::string rgb_path(int scene_id, int im_id) const;
  std::string scene_dir(int scene_id) const;
};

/// Reads camera.json, models/models_info.json and test_targets_bop19.json (if present). models_eval/ and
/// scene_gt_info.json are optional.
Dataset load_dataset(const std::string& root);
/// The elevation range of the test views over the models' xy plane, in degrees, as BOP's dataset_info.md states it
/// ("Elevation range: -14 - 89 deg", LINEMOD and LM-O), or nothing when the dataset says nothing of it.
std::optional<std::pair<double, double>> stated_elevation_range(const Dataset& dataset);

/// Reads a test scene's JSON files (scene_camera.json required; scene_gt*.json if present).
Scene load_scene(const Dataset& dataset, int scene_id);
/// The test images as (scene_id, im_id): those of test_targets_bop19.json if present, else every frame of every
/// scene under test/.
std::set<std::pair<int, int>> test_images(const Dataset& dataset);

/// A BOP id as six digits, as file and folder names spell it ("000042").
std::string pad6(int v);

/// The name of object `obj_id` in the BOP dataset `dataset_name` (lm and lmo: LINEMOD's, ycbv: YCB-Video's without
/// the YCB number), or empty when not known.
std::string known_object_name(const std::string& dataset_name, int obj_id);

}  // namespace pose
