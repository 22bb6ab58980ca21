// BOP dataset files: JSON through nlohmann/json, every type and size checked, every error naming the file.

#include <Eigen/LU>
#include <Eigen/SVD>
#include <nlohmann/json.hpp>

#include <cctype>
#include <cstdio>
#include <cmath>
#include <filesystem>
#include <string>

#include "data/json_fields.hpp"
#include "pose/bop.hpp"
#include "pose/error.hpp"
#include "pose/symmetry.hpp"

namespace pose {
namespace {

using nlohmann::json;

using detail::integer;
using detail::member;
using detail::number;
using detail::numbers;
using detail::read_json;

/// models_info.json's symmetries of one object: each discrete one a 4 x 4 rigid transform (row-major, last row
/// 0 0 0 1, its rotation orthonormal within 1e-2 and taken at the nearest rotation), each continuous one a non-zero
/// axis (of finite length) and an offset.
Symmetries read_symmetries(const json& v, const std::string& path, const std::string& where) {
  Symmetries s;
  if (v.contains("symmetries_discrete")) {
    const json& list = v.at("symmetries_discrete");
    if (!list.is_array()) throw DataError(path, where + "\"symmetries_discrete\" must be an array of 4 x 4 matrices");
    for (std::size_t k = 0; k < list.size(); ++k) {
      const std::string at = where + "symmetries_discrete[" + std::to_string(k) + "]";
      const auto e = detail::array_numbers<16>(list[k], path, at);  // row-major 4 x 4
      if (std::abs(e[12]) > 1e-6 || std::abs(e[13]) > 1e-6 || std::abs(e[14]) > 1e-6 || std::abs(e[15] - 1) > 1e-6)
        throw DataError(path, at + ": the last row must be 0 0 0 1");
      Eigen::Matrix3d r;
      r << e[0], e[1], e[2], e[4], e[5], e[6], e[8], e[9], e[10];
      if ((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-2 || r.determinant() < 0)
        throw DataError(path, at + ": the rotation part is not a rotation");
      const Eigen::JacobiSVD<Eigen::Matrix3d> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
      s.discrete.push_back(Pose{svd.matrixU() * svd.matrixV().transpose(), Eigen::Vector3d(e[3], e[7], e[11])});
    }
  }
  if (v.contains("symmetries_continuous")) {
    const json& list = v.at("symmetries_continuous");
    if (!list.is_array()) throw DataError(path, where + "\"symmetries_continuous\" must be an array of axes");
    for (std::size_t k = 0; k < list.size(); ++k) {
      const std::string at = where + "symmetries_continuous[" + std::to_string(k) + "]: ";
      const auto a = numbers<3>(list[k], "axis", path, at);
      const auto o = numbers<3>(list[k], "offset", path, at);
      SymmetryAxis axis{Eigen::Vector3d(a[0], a[1], a[2]), Eigen::Vector3d(o[0], o[1], o[2])};
      const double length = axis.axis.norm();  // inf for components near a double's limit
      if (!(length > 1e-9) || !std::isfinite(length)) throw DataError(path, at + "the axis must be a finite non-zero vector");
      axis.axis.normalize();
      s.continuous.push_back(axis);
    }
  }
  return s;
}

int integer_key(const std::string& key, const std::string& path) {
  std::size_t used = 0;
  int v = 0;
  try {
    v = std::stoi(key, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != key.size() || key.empty()) throw DataError(path, "key \"" + key + "\" is not an integer id");
  return v;
}

/// The frame of image id `key` (from scene_camera.json) that a per-image entry of `path` refers to.
std::map<int, SceneFrame>::iterator frame_of(Scene& s, const std::string& key, const std::string& path) {
  const auto it = s.frames.find(integer_key(key, path));
  if (it == s.frames.end()) throw DataError(path, "image " + key + " is not in scene_camera.json");
  return it;
}

}  // namespace

std::string pad6(int v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%06d", v);
  return buf;
}

std::string Dataset::scene_dir(int scene_id) const { return root + "/test/" + pad6(scene_id); }
std::string Dataset::model_path(int obj_id, bool eval) const {
  return root + (eval && has_models_eval ? "/models_eval/obj_" : "/models/obj_") + pad6(obj_id) + ".ply";
}

std::string Dataset::object_name(int obj_id) const {
  const auto it = models.find(obj_id);
  if (it != models.end() && !it->second.name.empty()) return it->second.name;
  const std::string known = known_object_name(name, obj_id);
  return known.empty() ? "obj_" + pad6(obj_id) : known;
}
std::string Dataset::depth_path(int scene_id, int im_id) const { return scene_dir(scene_id) + "/depth/" + pad6(im_id) + ".png"; }
std::string Dataset::rgb_path(int scene_id, int im_id) const { return scene_dir(scene_id) + "/rgb/" + pad6(im_id) + ".png"; }

Dataset load_dataset(const std::string& root) {
  Dataset d;
  d.root = root;
  {
    std::string folder = std::filesystem::path(root).lexically_normal().filename().string();
    if (folder.empty()) folder = std::filesystem::path(root).lexically_normal().parent_path().filename().string();
    d.name = folder.substr(0, folder.find_first_of("-_"));
    for (char& c : d.name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  d.has_models_eval = std::filesystem::is_directory(root + "/models_eval");
  {
    const std::string path = root + "/camera.json";
    const json j = read_json(path);
    d.camera.fx = number(j, "fx", path, "");
    d.camera.fy = number(j, "fy", path, "");
    d.camera.cx = number(j, "cx", path, "");
    d.camera.cy = number(j, "cy", path, "");
    d.camera.width = integer(j, "width", path, "");
    d.camera.height = integer(j, "height", path, "");
    d.camera.depth_scale = j.contains("depth_scale") ? number(j, "depth_scale", path, "") : 1.0;
    if (d.camera.width <= 0 || d.camera.height <= 0 || d.camera.fx <= 0 || d.camera.fy <= 0)
      throw DataError(path, "image size and focal lengths must be positive");
  }
  {
    const std::string path = root + "/models/models_info.json";
    const json j = read_json(path);
    if (!j.is_object()) throw DataError(path, "expected an object of object ids");
    for (const auto& [key, v] : j.items()) {
      const std::string where = "object " + key + ": ";
      ModelInfo info;
      info.diameter = number(v, "diameter", path, where);
      if (!(info.diameter > 0)) throw DataError(path, where + "diameter must be positive");
      info.min = {number(v, "min_x", path, where), number(v, "min_y", path, where), number(v, "min_z", path, where)};
      info.size = {number(v, "size_x", path, where), number(v, "size_y", path, where), number(v, "size_z", path, where)};
      info.symmetric = v.contains("symmetries_discrete") || v.contains("symmetries_continuous");
      info.symmetries = read_symmetries(v, path, where);
      if (v.contains("name")) info.name = detail::text(v, "name", path, where);
      d.models[integer_key(key, path)] = info;
    }
  }
  const std::string targets = root + "/test_targets_bop19.json";
  if (std::filesystem::exists(targets)) {
    const json j = read_json(targets);
    if (!j.is_array()) throw DataError(targets, "expected an array of targets");
    for (std::size_t i = 0; i < j.size(); ++i) {
      const std::string where = "target " + std::to_string(i) + ": ";
      Target t;
      t.scene_id = integer(j[i], "scene_id", targets, where);
      t.im_id = integer(j[i], "im_id", targets, where);
      t.obj_id = integer(j[i], "obj_id", targets, where);
      t.inst_count = integer(j[i], "inst_count", targets, where);
      d.targets.push_back(t);
    }
  }
  return d;
}

Scene load_scene(const Dataset& dataset, int scene_id) {
  Scene s;
  s.id = scene_id;
  s.dir = dataset.scene_dir(scene_id);
  {
    const std::string path = s.dir + "/scene_camera.json";
    const json j = read_json(path);
    if (!j.is_object()) throw DataError(path, "expected an object of image ids");
    for (const auto& [key, v] : j.items()) {
      const std::string where = "image " + key + ": ";
      const auto K = numbers<9>(v, "cam_K", path, where);
      SceneFrame f;
      f.camera = dataset.camera;
      f.camera.fx = K[0];
      f.camera.cx = K[2];
      f.camera.fy = K[4];
      f.camera.cy = K[5];
      for (double k : K)
        if (!std::isfinite(k)) throw DataError(path, where + "\"cam_K\" holds a value that is not finite");
      if (!(f.camera.fx > 0 && f.camera.fy > 0))
        throw DataError(path, where + "\"cam_K\" must have positive focal lengths (entries 0 and 4)");
      if (v.contains("depth_scale")) f.camera.depth_scale = number(v, "depth_scale", path, where);
      s.frames[integer_key(key, path)] = f;
    }
  }
  const std::string gt_path = s.dir + "/scene_gt.json";
  if (std::filesystem::exists(gt_path)) {
    const json j = read_json(gt_path);
    if (!j.is_object()) throw DataError(gt_path, "expected an object of image ids");
    for (const auto& [key, v] : j.items()) {
      const auto it = frame_of(s, key, gt_path);
      if (!v.is_array()) throw DataError(gt_path, "image " + key + ": expected an array of instances");
      for (std::size_t i = 0; i < v.size(); ++i) {
        const std::string where = "image " + key + " instance " + std::to_string(i) + ": ";
        GtInstance g;
        g.obj_id = integer(v[i], "obj_id", gt_path, where);
        if (!dataset.models.count(g.obj_id))
          throw DataError(gt_path, where + "object " + std::to_string(g.obj_id) + " is not in models/models_info.json");
        const auto R = numbers<9>(v[i], "cam_R_m2c", gt_path, where);
        const auto t = numbers<3>(v[i], "cam_t_m2c", gt_path, where);
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c) g.pose.R(r, c) = R[static_cast<std::size_t>(3 * r + c)];  // row-major
        g.pose.t = {t[0], t[1], t[2]};
        it->second.gt.push_back(g);
      }
    }
  }
  const std::string info_path = s.dir + "/scene_gt_info.json";
  if (std::filesystem::exists(info_path)) {
    const json j = read_json(info_path);
    if (!j.is_object()) throw DataError(info_path, "expected an object of image ids");
    for (const auto& [key, v] : j.items()) {
      const auto it = frame_of(s, key, info_path);
      if (!v.is_array() || v.size() != it->second.gt.size())
        throw DataError(info_path, "image " + key + ": expected one entry per ground-truth instance");
      for (std::size_t i = 0; i < v.size(); ++i) {
        const std::string where = "image " + key + " instance " + std::to_string(i) + ": ";
        GtInfo g;
        g.px_count_all = integer(v[i], "px_count_all", info_path, where);
        g.px_count_valid = integer(v[i], "px_count_valid", info_path, where);
        g.px_count_visib = integer(v[i], "px_count_visib", info_path, where);
        g.visib_fract = number(v[i], "visib_fract", info_path, where);
        const auto bo = numbers<4>(v[i], "bbox_obj", info_path, where), bv = numbers<4>(v[i], "bbox_visib", info_path, where);
        for (std::size_t k = 0; k < 4; ++k) {
          g.bbox_obj[k] = detail::whole(bo[k], info_path, where + "\"bbox_obj\"");
          g.bbox_visib[k] = detail::whole(bv[k], info_path, where + "\"bbox_visib\"");
        }
        it->second.gt_info.push_back(g);
      }
    }
  }
  return s;
}

std::optional<std::pair<double, double>> stated_elevation_range(const Dataset& dataset) {
  const std::string path = dataset.root + "/dataset_info.md";
  if (!std::filesystem::exists(path)) return std::nullopt;
  const std::string text = detail::read_file_bytes(path);
  const std::string key = "Elevation range:";
  const std::size_t at = text.find(key);
  if (at == std::string::npos) return std::nullopt;
  double lo = 0, hi = 0;
  if (std::sscanf(text.c_str() + at + key.size(), " %lf - %lf", &lo, &hi) != 2 || !(lo <= hi)) return std::nullopt;
  return std::make_pair(lo, hi);
}

std::string known_object_name(const std::string& dataset_name, int obj_id) {
  static const char* linemod[] = {"ape",    "benchvise", "bowl", "camera", "can",  "cat",         "cup",  "driller",
                                  "duck",   "eggbox",    "glue", "holepuncher", "iron", "lamp", "phone"};
  static const char* ycbv[] = {"master_chef_can", "cracker_box",   "sugar_box",         "tomato_soup_can",
                               "mustard_bottle",  "tuna_fish_can", "pudding_box",       "gelatin_box",
                               "potted_meat_can", "banana",        "pitcher_base",      "bleach_cleanser",
                               "bowl",            "mug",           "power_drill",       "wood_block",
                               "scissors",        "large_marker",  "large_clamp",       "extra_large_clamp",
                               "foam_brick"};
  if ((dataset_name == "lm" || dataset_name == "lmo") && obj_id >= 1 && obj_id <= 15) return linemod[obj_id - 1];
  if (dataset_name == "ycbv" && obj_id >= 1 && obj_id <= 21) return ycbv[obj_id - 1];
  return "";
}

std::set<std::pair<int, int>> test_images(const Dataset& dataset) {
  std::set<std::pair<int, int>> ids;
  if (!dataset.targets.empty()) {
    for (const Target& t : dataset.targets) ids.insert({t.scene_id, t.im_id});
    return ids;
  }
  const std::filesystem::path test = std::filesystem::path(dataset.root) / "test";
  if (!std::filesystem::is_directory(test)) return ids;
  for (const auto& entry : std::filesystem::directory_iterator(test)) {
    const std::string name = entry.path().filename().string();
    if (!entry.is_directory() || name.empty() || name.find_first_not_of("0123456789") != std::string::npos) continue;
    const Scene s = load_scene(dataset, std::stoi(name));
    for (const auto& [im, frame] : s.frames) ids.insert({s.id, im});
  }
  return ids;
}

}  // namespace pose
