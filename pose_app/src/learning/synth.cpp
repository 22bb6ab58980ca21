// Synthetic BOP scenes: objects at ground-truth or random poses, a supporting plane, box and cylinder clutter,
// structured-light-like depth noise, vertex colour under a random light.

#include <nlohmann/json.hpp>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <random>

#include "pose/backgrounds.hpp"
#include "pose/bop.hpp"
#include "pose/composite.hpp"
#include "pose/depth.hpp"
#include "pose/error.hpp"
#include "pose/image.hpp"
#include "pose/mesh.hpp"
#include "pose/render.hpp"
#include "pose/resting_poses.hpp"
#include "pose/synth.hpp"
#include "data/file_bytes.hpp"
#include "data/json_fields.hpp"
#include "geometry/primitives.hpp"

namespace pose {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using detail::add_quad;
using detail::make_box;
using detail::make_cylinder;



struct Placed {
  const Mesh* mesh;
  Pose pose;
  int instance;  ///< index of the ground-truth instance, -1 for clutter and plane
};

Pose look_pose(const Eigen::Vector3d& t, std::mt19937& rng) {
  std::uniform_real_distribution<double> a(-M_PI, M_PI), u(-1, 1);
  Pose p;
  const Eigen::Vector3d axis = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
  p.R = Eigen::AngleAxisd(a(rng), axis).toRotationMatrix();
  p.t = t;
  return p;
}

/// One tabletop scene: one to three objects standing on a table (upright, the model's z axis along the table's
/// normal, or in a resting pose chosen by probability: `rests` per object, empty for upright) at random azimuths,
/// seen from a random point of the upper hemisphere (elevation 10 to 80 degrees, camera roll within +-30 degrees),
/// 650 to 1150 mm away, not intersecting one another. `up` gets the table's normal towards the camera and
/// `table_point` a point of the table, in camera coordinates.
std::vector<GtInstance> tabletop_instances(const Dataset& src, const std::map<int, std::vector<RestingPose>>& rests,
                                           std::mt19937& rng, Eigen::Vector3d& up, Eigen::Vector3d& table_point) {
  std::uniform_real_distribution<double> unit(0, 1), depth(650, 1150), lateral(-0.2, 0.2);
  const double elevation = (10 + 70 * unit(rng)) * M_PI / 180, roll = (unit(rng) - 0.5) * M_PI / 3;
  // Roll 0: the table's normal points up in the image (-y) and towards the camera (-z).
  up = Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()) *
       Eigen::Vector3d(0, -std::cos(elevation), -std::sin(elevation));
  std::vector<int> ids;
  for (const auto& [id, m] : src.models) ids.push_back(id);
  std::shuffle(ids.begin(), ids.end(), rng);
  const int count = 1 + static_cast<int>(rng() % 3);
  std::vector<GtInstance> gt;
  table_point = Eigen::Vector3d::Zero();  // set by the first object
  for (int k = 0; k < count && k < static_cast<int>(ids.size()); ++k) {
    const int id = ids[static_cast<std::size_t>(k)];
    const ModelInfo& info = lookup(src.models, id, "the models_info entry of object");
    for (int tries = 0; tries < 20; ++tries) {
      const double z = depth(rng);
      Eigen::Vector3d q(lateral(rng) * z, lateral(rng) * z * 0.75, z);
      if (gt.empty()) table_point = q;
      q -= up.dot(q - table_point) * up;  // onto the table
      RestingPose rest{-Eigen::Vector3d::UnitZ(), -info.min.z(), 1.0};  // upright: the base z = min_z on the table
      const auto it = rests.find(id);
      if (it != rests.end() && !it->second.empty()) {
        double u = unit(rng);
        rest = it->second.back();
        for (const RestingPose& r : it->second)
          if ((u -= r.placement) <= 0) {
            rest = r;
            break;
          }
      }
      const Pose p = rest_on_plane(rest, q, up, 2 * M_PI * unit(rng));
      bool apart = true;
      for (const auto& g : gt)
        apart = apart && (g.pose.t - p.t).norm() > 0.5 * (info.diameter + lookup(src.models, g.obj_id, "the models_info entry of object").diameter);
      if (!apart) continue;
      gt.push_back(GtInstance{id, p});
      break;
    }
  }
  return gt;
}

std::array<std::uint8_t, 3> random_color(std::mt19937& rng) {
  std::uniform_int_distribution<int> c(40, 230);
  return {static_cast<std::uint8_t>(c(rng)), static_cast<std::uint8_t>(c(rng)), static_cast<std::uint8_t>(c(rng))};
}

/// A tile of a desk's clutter: any colour, or (one in four) near black or near white, as prints and boards are.
std::array<std::uint8_t, 3> tile_color(std::mt19937& rng) {
  const unsigned kind = rng() % 8;
  if (kind == 0) return {20, 20, 20};
  if (kind == 1) return {235, 235, 235};
  std::uniform_int_distribution<int> c(0, 255);
  return {static_cast<std::uint8_t>(c(rng)), static_cast<std::uint8_t>(c(rng)), static_cast<std::uint8_t>(c(rng))};
}

/// What a colour camera does to a render: exposure (gain 0.75 to 1.25), white balance (+-10 % per channel), offset (-15 to
/// 15) and sensor noise (sigma 4 levels), so that the forest learns no render's exact colours.
void camera_colour(RgbImage& rgb, std::mt19937& rng) {
  std::uniform_real_distribution<float> gain(0.75f, 1.25f), offset(-15.0f, 15.0f);
  std::normal_distribution<float> noise(0.0f, 4.0f);
  const float exposure = gain(rng);
  float g[3], o[3];
  for (int c = 0; c < 3; ++c) {
    g[c] = exposure * (0.9f + 0.2f * (gain(rng) - 0.75f) / 0.5f);
    o[c] = offset(rng);
  }
  for (Rgb& p : rgb.pixels) {
    std::uint8_t* v[3] = {&p.r, &p.g, &p.b};
    for (int c = 0; c < 3; ++c)
      *v[c] = static_cast<std::uint8_t>(std::clamp(std::lround(g[c] * *v[c] + o[c] + noise(rng)), 0L, 255L));
  }
}

void write_json(const std::string& path, const json& j) {
  std::ofstream out(path);
  if (!out) throw DataError(path, "cannot open for writing");
  out << j.dump(1) << "\n";
}

void write_coords_png(const std::string& path, const Image<Eigen::Vector3f>& coords, const Image<std::uint8_t>& mask,
                      const Eigen::Vector3d& min) {
  // The three coordinates of pixel (x, y) are pixels (3x + k, y) of a 16-bit grey image 3 W wide.
  DepthImage img;
  img.width = coords.width * 3;
  img.height = coords.height;
  img.pixels.assign(static_cast<std::size_t>(img.width) * img.height, 0);
  for (int y = 0; y < coords.height; ++y)
    for (int x = 0; x < coords.width; ++x) {
      if (!mask.at(x, y)) continue;
      for (int k = 0; k < 3; ++k) {
        const double v = (coords.at(x, y)[k] - min[k]) * 10.0;
        img.at(3 * x + k, y) = static_cast<std::uint16_t>(std::clamp(std::lround(v) + 1, 1L, 65535L));  // 0 = none
      }
    }
  write_depth_png(path, img);
}

/// One ground-truth instance of a synthetic frame, as the writer needs it.
struct WrittenInstance {
  int obj_id = 0;
  Pose pose;
  const Image<std::uint8_t>* silhouette = nullptr;      ///< the object alone (non-zero = covered)
  Image<std::uint8_t> visible;                          ///< where it is the nearest surface
  const Image<Eigen::Vector3f>* coordinates = nullptr;  ///< at the silhouette
};

/// The BOP files of one synthetic test scene: the source's models and camera, then per frame rgb/, depth/,
/// mask_visib/, coords/ and the entries of scene_camera.json, scene_gt.json and scene_gt_info.json.
class SceneWriter {
 public:
  SceneWriter(const Dataset& src, const std::string& out, int scene_id)
      : src_(src), out_(out), dir_(out + "/test/" + pad6(scene_id)) {
    fs::create_directories(out);
    for (const char* sub : {"models", "models_eval"})
      if (fs::exists(src.root + "/" + sub))
        fs::copy(src.root + "/" + sub, out + "/" + sub, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
    fs::copy_file(src.root + "/camera.json", out + "/camera.json", fs::copy_options::overwrite_existing);
    for (const char* sub : {"rgb", "depth", "mask_visib", "coords"}) fs::create_directories(dir_ + "/" + sub);
    // The objects keep their names under the new dataset's name: written into its models_info.json.
    json info = json::object();
    for (const auto& [id, m] : src.models) {
      info[std::to_string(id)] = {{"diameter", m.diameter}, {"min_x", m.min.x()}, {"min_y", m.min.y()}, {"min_z", m.min.z()},
                                  {"size_x", m.size.x()}, {"size_y", m.size.y()}, {"size_z", m.size.z()},
                                  {"name", src.object_name(id)}};
    }
    const json original = detail::read_json(src.root + "/models/models_info.json");
    for (auto& [key, v] : info.items())  // symmetries and anything else as the source has them
      if (original.contains(key))
        for (const auto& [field, value] : original[key].items())
          if (!v.contains(field)) v[field] = value;
    fs::create_directories(out + "/models");
    write_json(out + "/models/models_info.json", info);
  }

  void add(int im, const RgbImage& rgb, const DepthImage& raw, const Camera& cam, const std::vector<WrittenInstance>& gt) {
    write_rgb_png(dir_ + "/rgb/" + pad6(im) + ".png", rgb);
    write_depth_png(dir_ + "/depth/" + pad6(im) + ".png", raw);
    scene_camera_[std::to_string(im)] = {{"cam_K", {cam.fx, 0.0, cam.cx, 0.0, cam.fy, cam.cy, 0.0, 0.0, 1.0}},
                                         {"depth_scale", cam.depth_scale}};
    json gts = json::array(), infos = json::array();
    for (std::size_t i = 0; i < gt.size(); ++i) {
      const Pose& p = gt[i].pose;
      gts.push_back({{"obj_id", gt[i].obj_id},
                     {"cam_R_m2c", {p.R(0, 0), p.R(0, 1), p.R(0, 2), p.R(1, 0), p.R(1, 1), p.R(1, 2), p.R(2, 0), p.R(2, 1), p.R(2, 2)}},
                     {"cam_t_m2c", {p.t.x(), p.t.y(), p.t.z()}}});
      infos.push_back(gt_info(gt[i], raw));
      const std::string stem = pad6(im) + "_" + pad6(static_cast<int>(i));
      RgbImage mask_img = filled_image(raw.width, raw.height, Rgb{});
      for (std::size_t k = 0; k < mask_img.pixels.size(); ++k)
        if (gt[i].visible.pixels[k]) mask_img.pixels[k] = Rgb{255, 255, 255};
      write_rgb_png(dir_ + "/mask_visib/" + stem + ".png", mask_img);
      write_coords_png(dir_ + "/coords/" + stem + ".png", *gt[i].coordinates, gt[i].visible, lookup(src_.models, gt[i].obj_id, "the models_info entry of object").min);
    }
    scene_gt_[std::to_string(im)] = gts;
    scene_gt_info_[std::to_string(im)] = infos;
  }

  void finish() {
    write_json(dir_ + "/scene_camera.json", scene_camera_);
    write_json(dir_ + "/scene_gt.json", scene_gt_);
    write_json(dir_ + "/scene_gt_info.json", scene_gt_info_);
  }

 private:
  /// The scene_gt_info.json entry: boxes of the silhouette and of the visible part, pixel counts, visible share.
  static json gt_info(const WrittenInstance& g, const DepthImage& raw) {
    int all = 0, visible = 0, valid = 0;
    int bx0 = raw.width, by0 = raw.height, bx1 = -1, by1 = -1, vx0 = raw.width, vy0 = raw.height, vx1 = -1, vy1 = -1;
    for (int y = 0; y < raw.height; ++y)
      for (int x = 0; x < raw.width; ++x) {
        const std::size_t k = static_cast<std::size_t>(y) * raw.width + x;
        if (!g.silhouette->pixels[k]) continue;
        ++all;
        valid += raw.pixels[k] != 0;
        bx0 = std::min(bx0, x), by0 = std::min(by0, y), bx1 = std::max(bx1, x), by1 = std::max(by1, y);
        if (g.visible.pixels[k]) {
          ++visible;
          vx0 = std::min(vx0, x), vy0 = std::min(vy0, y), vx1 = std::max(vx1, x), vy1 = std::max(vy1, y);
        }
      }
    auto box = [](int x0, int y0, int x1, int y1) { return x1 < 0 ? json({-1, -1, -1, -1}) : json({x0, y0, x1 - x0 + 1, y1 - y0 + 1}); };
    return {{"bbox_obj", box(bx0, by0, bx1, by1)}, {"bbox_visib", box(vx0, vy0, vx1, vy1)}, {"px_count_all", all},
            {"px_count_valid", valid}, {"px_count_visib", visible}, {"visib_fract", all ? double(visible) / all : 0.0}};
  }

  const Dataset& src_;
  std::string out_, dir_;
  json scene_camera_ = json::object(), scene_gt_ = json::object(), scene_gt_info_ = json::object();
};

/// The frames of a scene kind: per frame its image id, the objects' poses and (tabletop) the table.
struct FrameLayout {
  int im = 0;
  std::vector<GtInstance> gt;
  std::optional<Eigen::Vector3d> table_up;  ///< camera frame, towards the camera
  Eigen::Vector3d table_point = Eigen::Vector3d::Zero();
};

std::vector<FrameLayout> frame_layouts(const Dataset& src, const SynthParams& params, std::mt19937& rng) {
  std::vector<FrameLayout> frames;
  const int n = params.frames > 0 ? params.frames : 50;
  if (params.kind == "lmo-poses") {
    const Scene scene = load_scene(src, 2);
    for (const auto& [im, f] : scene.frames) {
      if (params.frames > 0 && static_cast<int>(frames.size()) >= params.frames) break;
      if (!f.gt.empty()) frames.push_back({im, f.gt, std::nullopt, Eigen::Vector3d::Zero()});
    }
  } else if (params.kind == "tabletop") {
    // How the objects stand: upright when asked or when the dataset says its views come from above, else in
    // resting poses from their meshes (as composite scenes decide it).
    std::string how = params.composite.orientation;
    if (how == "auto") {
      const auto range = stated_elevation_range(src);
      how = range && range->first >= -20 ? "upright" : "resting";
    }
    std::map<int, std::vector<RestingPose>> rests;
    if (how == "resting")
      for (const auto& [id, m] : src.models) rests[id] = resting_poses(read_ply(src.model_path(id)));
    for (int im = 0; im < n; ++im) {
      FrameLayout f;
      f.im = im;
      Eigen::Vector3d up;
      f.gt = tabletop_instances(src, rests, rng, up, f.table_point);
      f.table_up = up;
      frames.push_back(std::move(f));
    }
  } else {
    std::vector<int> ids;
    for (const auto& [id, m] : src.models) ids.push_back(id);
    std::uniform_real_distribution<double> depth(650, 1150), lateral(-0.25, 0.25);
    for (int im = 0; im < n; ++im) {
      std::vector<GtInstance> gt;
      std::shuffle(ids.begin(), ids.end(), rng);
      const int count = 1 + static_cast<int>(rng() % 3);
      for (int k = 0; k < count && k < static_cast<int>(ids.size()); ++k) {
        const double z = depth(rng);
        gt.push_back(GtInstance{ids[static_cast<std::size_t>(k)], look_pose({lateral(rng) * z, lateral(rng) * z * 0.75, z}, rng)});
      }
      frames.push_back({im, std::move(gt), std::nullopt, Eigen::Vector3d::Zero()});
    }
  }
  return frames;
}

/// The plane the objects stand on, in the camera frame.
struct Plane {
  Eigen::Vector3d point, normal, e1, e2;
};

/// Tabletop: the table through the objects' bases (all at one height along its normal), 50 mm below; otherwise a
/// plane through the objects' centres (least squares with three or more), moved 50 mm away from the camera.
Plane supporting_plane(const FrameLayout& f) {
  const std::vector<GtInstance>& gt = f.gt;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& g : gt) centroid += g.pose.t;
  centroid /= static_cast<double>(gt.size());
  Eigen::Vector3d normal(0, -0.5, 1);
  if (f.table_up) {
    const Eigen::Vector3d up = *f.table_up;
    centroid = f.table_point + 50 * up;
    normal = -up;
  } else if (gt.size() >= 3) {
    Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
    for (const auto& g : gt) C += (g.pose.t - centroid) * (g.pose.t - centroid).transpose();
    normal = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(C).eigenvectors().col(0);
  }
  normal.normalize();
  if (!f.table_up && normal.dot(centroid) < 0) normal = -normal;
  Plane p;
  p.point = centroid + 50 * normal;
  p.normal = normal;
  p.e1 = normal.unitOrthogonal();
  p.e2 = normal.cross(p.e1);
  return p;
}

/// The plane as a mesh facing the camera: plain, or (tabletop) a desk of 50 mm tiles, half the desk's colour, half
/// paper, print or board of any colour.
Mesh plane_mesh(const Plane& pl, bool desk, std::mt19937& rng, std::uniform_real_distribution<double>& unit) {
  Mesh plane;
  const auto c = [&](double a, double b) { return (pl.point + a * pl.e1 + b * pl.e2).cast<float>().eval(); };
  if (!desk) {
    add_quad(plane, c(-1500, -1500), c(-1500, 1500), c(1500, 1500), c(1500, -1500), {150, 140, 130});
  } else {
    const auto desk_colour = random_color(rng);
    for (int i = -30; i < 30; ++i)
      for (int j = -30; j < 30; ++j) {
        const double a = 50.0 * i, b = 50.0 * j;
        add_quad(plane, c(a, b), c(a, b + 50), c(a + 50, b + 50), c(a + 50, b), unit(rng) < 0.5 ? desk_colour : tile_color(rng));
      }
  }
  if (plane.normals[0].cast<double>().dot(pl.normal) > 0)
    for (auto& n : plane.normals) n = -n;  // facing the camera
  return plane;
}

/// The frame as a z-buffer: each mesh rendered once and merged (nearest wins, ties keep the earlier mesh), so an
/// occluder added later is merged on top without rendering the scene again. Instances first (their index is the
/// owner), then the plane and the clutter (owner -1).
struct Composite {
  Image<float> depth;
  RgbImage rgb;
  Image<int> owner;  ///< -2 nothing, -1 plane or clutter, else the instance

  explicit Composite(const Camera& cam)
      : depth(filled_image(cam.width, cam.height, 0.0f)), rgb(filled_image(cam.width, cam.height, Rgb{})),
        owner(filled_image(cam.width, cam.height, -2)) {}

  void merge(const Rendering& r, int instance) {
    for (std::size_t i = 0; i < depth.pixels.size(); ++i) {
      if (!r.mask.pixels[i]) continue;
      if (depth.pixels[i] == 0 || r.depth.pixels[i] < depth.pixels[i]) {
        depth.pixels[i] = r.depth.pixels[i];
        rgb.pixels[i] = r.color.pixels[i];
        owner.pixels[i] = instance;
      }
    }
  }
};

/// Random and tabletop: occluders between the camera and each object until roughly the requested share is hidden.
void occlude(Composite& comp, const Dataset& src, const std::vector<GtInstance>& gt, const std::vector<Rendering>& alone,
             const SynthParams& params, const Camera& cam, const RenderOptions& ro, std::mt19937& rng,
             std::uniform_real_distribution<double>& unit) {
  for (std::size_t i = 0; i < gt.size(); ++i) {
    for (int tries = 0; tries < 6; ++tries) {
      std::size_t all = 0, vis = 0;
      for (std::size_t p = 0; p < comp.owner.pixels.size(); ++p) {
        all += alone[i].mask.pixels[p];
        vis += comp.owner.pixels[p] == static_cast<int>(i);
      }
      if (all == 0 || static_cast<double>(vis) / static_cast<double>(all) <= 1 - params.occlusion) break;
      const double radius = lookup(src.models, gt[i].obj_id, "the models_info entry of object").diameter / 2;
      const Eigen::Vector3d toward = gt[i].pose.t * (0.6 + 0.2 * unit(rng));
      const Eigen::Vector3d side = gt[i].pose.t.unitOrthogonal();
      const Eigen::Vector3d up = gt[i].pose.t.normalized().cross(side);
      const double shift = radius * 0.6 * (0.4 + params.occlusion);
      const Mesh box = make_box(Eigen::Vector3f(float(radius * 0.35), float(radius * 0.35), 10.0f), random_color(rng));
      Pose p;
      p.t = toward + shift * (unit(rng) - 0.5) * 2 * side + shift * (unit(rng) - 0.5) * 2 * up;
      comp.merge(render(box, p, cam, RenderOptions{false, true, ro.light_direction, ro.ambient, ro.diffuse}), -1);
    }
  }
}

/// Sensor-like depth: noise growing with z^2, 1 mm quantisation (in the camera's depth units), holes at depth edges
/// (70 % of the pixels with a 4-neighbour missing or more than 15 mm away) and at grazing angles (|cos| < 0.15).
DepthImage structured_light_depth(const Image<float>& depth, const Camera& cam, double noise_k, std::mt19937& rng,
                                  std::uniform_real_distribution<double>& unit, std::normal_distribution<double>& gauss) {
  DepthImage raw = filled_image(depth.width, depth.height, std::uint16_t{0});
  Image<Eigen::Vector3f> clean_points;
  clean_points.width = depth.width;
  clean_points.height = depth.height;
  clean_points.pixels.resize(depth.pixels.size());
  for (int y = 0; y < depth.height; ++y)
    for (int x = 0; x < depth.width; ++x) {
      const float z = depth.at(x, y);
      const float nan = std::numeric_limits<float>::quiet_NaN();
      clean_points.at(x, y) = z > 0 ? Eigen::Vector3f(float((x - cam.cx) * z / cam.fx), float((y - cam.cy) * z / cam.fy), z)
                                    : Eigen::Vector3f(nan, nan, nan);
    }
  const Image<Eigen::Vector3f> normals = depth_normals(clean_points, 1e9f);
  for (int y = 0; y < depth.height; ++y)
    for (int x = 0; x < depth.width; ++x) {
      const float z = depth.at(x, y);
      if (z <= 0) continue;
      bool edge = false;
      for (auto [dx, dy] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
        const int xx = x + dx, yy = y + dy;
        if (xx < 0 || yy < 0 || xx >= depth.width || yy >= depth.height) continue;
        const float zz = depth.at(xx, yy);
        if (zz <= 0 || std::abs(zz - z) > 15) edge = true;
      }
      if (edge && unit(rng) < 0.7) continue;
      const Eigen::Vector3f& n = normals.at(x, y);
      if (n.allFinite() && std::abs(n.dot(clean_points.at(x, y).normalized())) < 0.15f) continue;
      const double noisy = z + noise_k * double(z) * z * gauss(rng);
      raw.at(x, y) = static_cast<std::uint16_t>(std::clamp(std::lround(noisy / cam.depth_scale), 0L, 65535L));
    }
  return raw;
}

/// The ground truth of instance i as the writer takes it: its silhouette alone, where it is seen, its coordinates.
WrittenInstance written(const GtInstance& g, const Rendering& alone, const Image<int>& owner, int i) {
  WrittenInstance w{g.obj_id, g.pose, &alone.mask, filled_image(owner.width, owner.height, std::uint8_t{0}), &alone.coordinates};
  for (std::size_t k = 0; k < owner.pixels.size(); ++k) w.visible.pixels[k] = owner.pixels[k] == i;
  return w;
}

/// One frame of the rendered kinds (lmo-poses, random, tabletop), written.
void synthesize_frame(const Dataset& src, const std::map<int, Mesh>& meshes, const SynthParams& params,
                      const FrameLayout& f, std::mt19937& rng, std::uniform_real_distribution<double>& unit,
                      std::normal_distribution<double>& gauss, SceneWriter& writer) {
  const Camera& cam = src.camera;
  const Plane pl = supporting_plane(f);
  const Mesh plane = plane_mesh(pl, f.table_up.has_value(), rng, unit);
  std::vector<Mesh> clutter;
  std::vector<Pose> clutter_pose;
  const int n_clutter = f.table_up ? 8 + static_cast<int>(rng() % 8) : 3 + static_cast<int>(rng() % 4);
  const double clutter_spread = f.table_up ? 900 : 500;
  for (int k = 0; k < n_clutter; ++k) {
    const float s = static_cast<float>(20 + 40 * unit(rng));
    clutter.push_back(rng() % 2 ? make_box(Eigen::Vector3f(s, s * float(0.5 + unit(rng)), s * float(0.5 + unit(rng))), random_color(rng))
                                : make_cylinder(s * 0.6f, s, random_color(rng)));
    clutter_pose.push_back(look_pose(pl.point + (unit(rng) - 0.5) * clutter_spread * pl.e1 +
                                         (unit(rng) - 0.5) * clutter_spread * pl.e2 - 30 * pl.normal, rng));
  }
  RenderOptions ro;
  ro.light_direction = Eigen::Vector3f(float(unit(rng) - 0.5), float(unit(rng) - 0.5), -1.0f).normalized();
  ro.ambient = static_cast<float>(0.3 + 0.2 * unit(rng));
  ro.diffuse = static_cast<float>(0.5 + 0.3 * unit(rng));
  // The objects alone (for px_count_all and the coordinates), then the z-buffer of everything.
  std::vector<Rendering> alone;
  for (const GtInstance& g : f.gt) alone.push_back(render(lookup(meshes, g.obj_id, "the mesh of object"), g.pose, cam, ro));
  Composite comp(cam);
  for (std::size_t i = 0; i < alone.size(); ++i) comp.merge(alone[i], static_cast<int>(i));
  const RenderOptions scenery{false, true, ro.light_direction, ro.ambient, ro.diffuse};
  comp.merge(render(plane, Pose{}, cam, scenery), -1);
  for (std::size_t k = 0; k < clutter.size(); ++k) comp.merge(render(clutter[k], clutter_pose[k], cam, scenery), -1);
  if (params.kind != "lmo-poses") occlude(comp, src, f.gt, alone, params, cam, ro, rng, unit);
  const DepthImage raw = structured_light_depth(comp.depth, cam, params.noise_k, rng, unit, gauss);
  if (f.table_up) camera_colour(comp.rgb, rng);
  std::vector<WrittenInstance> gt;
  for (std::size_t i = 0; i < f.gt.size(); ++i) gt.push_back(written(f.gt[i], alone[i], comp.owner, static_cast<int>(i)));
  writer.add(f.im, comp.rgb, raw, cam, gt);
}

/// Composite scenes (pose/composite.hpp), written as a BOP test scene 1.
int synthesize_composite(const Dataset& src, const SynthParams& params, const std::function<void(int, int)>& progress) {
  if (params.backgrounds.empty()) throw std::invalid_argument("synth --kind composite needs --backgrounds DIR");
  const BackgroundSet backgrounds = load_backgrounds(params.backgrounds, params.exclude_backgrounds);
  const CompositeScenes scenes(src, backgrounds, params.composite);
  SceneWriter writer(src, params.out, 1);
  const int n = params.frames > 0 ? params.frames : 50;
  for (int im = 0; im < n; ++im) {
    const CompositeScene c = scenes.make(composite_seed(params.seed, static_cast<unsigned>(im)));
    std::vector<WrittenInstance> gt;
    for (const CompositeInstance& in : c.instances)
      gt.push_back(WrittenInstance{in.obj_id, in.pose, &in.silhouette, in.visible, &in.coordinates});
    writer.add(im, c.rgb, c.depth, c.camera, gt);
    if (progress) progress(im + 1, n);
  }
  writer.finish();
  return n;
}

}  // namespace

unsigned composite_seed(unsigned seed, unsigned index) { return seed * 1000003u + index * 7919u + 17u; }

Image<Eigen::Vector3f> read_coords_png(const std::string& path, const Eigen::Vector3d& min, Image<std::uint8_t>* mask) {
  const DepthImage img = read_depth_png(path);
  if (img.width % 3 != 0) throw DataError(path, "a coordinates image must be 3 x W pixels wide");
  Image<Eigen::Vector3f> out;
  out.width = img.width / 3;
  out.height = img.height;
  out.pixels.assign(static_cast<std::size_t>(out.width) * out.height, Eigen::Vector3f::Zero());
  if (mask) {
    mask->width = out.width;
    mask->height = out.height;
    mask->pixels.assign(out.pixels.size(), 0);
  }
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) {
      if (img.at(3 * x, y) == 0) continue;
      for (int k = 0; k < 3; ++k) out.at(x, y)[k] = static_cast<float>((img.at(3 * x + k, y) - 1) / 10.0 + min[k]);
      if (mask) mask->at(x, y) = 1;
    }
  return out;
}

int synthesize(const SynthParams& params, const std::function<void(int, int)>& progress) {
  const Dataset src = load_dataset(params.source);
  if (params.kind == "composite") return synthesize_composite(src, params, progress);
  if (params.kind != "lmo-poses" && params.kind != "random" && params.kind != "tabletop")
    throw DataError(params.source, "unknown synthetic scene kind '" + params.kind + "' (lmo-poses, random, tabletop or composite)");
  std::map<int, Mesh> meshes;
  for (const auto& [id, info] : src.models) meshes[id] = read_ply(src.model_path(id));
  std::mt19937 rng(params.seed);
  const std::vector<FrameLayout> frames = frame_layouts(src, params, rng);
  SceneWriter writer(src, params.out, params.kind == "lmo-poses" ? 2 : 1);
  std::uniform_real_distribution<double> unit(0, 1);
  std::normal_distribution<double> gauss(0, 1);
  int done = 0;
  for (const FrameLayout& f : frames) {
    synthesize_frame(src, meshes, params, f, rng, unit, gauss, writer);
    ++done;
    if (progress) progress(done, static_cast<int>(frames.size()));
  }
  writer.finish();
  return done;
}

}  // namespace pose
