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
#include <random>

#include "pose/bop.hpp"
#include "pose/depth.hpp"
#include "pose/error.hpp"
#include "pose/image.hpp"
#include "pose/mesh.hpp"
#include "pose/render.hpp"
#include "pose/synth.hpp"

namespace pose {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;


void add_quad(Mesh& m, const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c,
              const Eigen::Vector3f& d, const std::array<std::uint8_t, 3>& color) {
  const Eigen::Vector3f n = (b - a).cross(c - a).normalized();
  const auto base = static_cast<std::uint32_t>(m.vertices.size());
  for (const auto& p : {a, b, c, d}) {
    m.vertices.push_back(p);
    m.normals.push_back(n);
    m.colors.push_back(color);
  }
  m.faces.push_back({base, base + 1, base + 2});
  m.faces.push_back({base, base + 2, base + 3});
}

/// An axis-aligned box centred at the origin (model frame), flat-shaded.
Mesh make_box(const Eigen::Vector3f& half, const std::array<std::uint8_t, 3>& color) {
  Mesh m;
  const float x = half.x(), y = half.y(), z = half.z();
  const Eigen::Vector3f p[8] = {{-x, -y, -z}, {x, -y, -z}, {x, y, -z}, {-x, y, -z},
                                {-x, -y, z},  {x, -y, z},  {x, y, z},  {-x, y, z}};
  add_quad(m, p[0], p[3], p[2], p[1], color);
  add_quad(m, p[4], p[5], p[6], p[7], color);
  add_quad(m, p[0], p[1], p[5], p[4], color);
  add_quad(m, p[2], p[3], p[7], p[6], color);
  add_quad(m, p[1], p[2], p[6], p[5], color);
  add_quad(m, p[0], p[4], p[7], p[3], color);
  return m;
}

/// A cylinder along z centred at the origin.
Mesh make_cylinder(float radius, float half_height, const std::array<std::uint8_t, 3>& color, int segments = 24) {
  Mesh m;
  for (int i = 0; i < segments; ++i) {
    const float a0 = 2 * float(M_PI) * i / segments, a1 = 2 * float(M_PI) * (i + 1) / segments;
    const Eigen::Vector3f b0(radius * std::cos(a0), radius * std::sin(a0), -half_height);
    const Eigen::Vector3f b1(radius * std::cos(a1), radius * std::sin(a1), -half_height);
    const Eigen::Vector3f t0 = b0 + Eigen::Vector3f(0, 0, 2 * half_height), t1 = b1 + Eigen::Vector3f(0, 0, 2 * half_height);
    add_quad(m, b0, b1, t1, t0, color);
    const auto base = static_cast<std::uint32_t>(m.vertices.size());
    for (const auto& p : {Eigen::Vector3f(0, 0, half_height), t0, t1, Eigen::Vector3f(0, 0, -half_height), b1, b0}) {
      m.vertices.push_back(p);
      m.normals.push_back(Eigen::Vector3f(0, 0, p.z() > 0 ? 1.0f : -1.0f));
      m.colors.push_back(color);
    }
    m.faces.push_back({base, base + 1, base + 2});
    m.faces.push_back({base + 3, base + 4, base + 5});
  }
  return m;
}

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

/// One tabletop scene: one to three objects standing upright (model z axis along the table's normal, as LINEMOD's
/// models stand on their base) at random azimuths on a table seen from a random point of the upper hemisphere
/// (elevation 10 to 80 degrees, camera roll within +-30 degrees), 650 to 1150 mm away, not intersecting one another.
/// `up` gets the table's normal towards the camera, in camera coordinates.
std::vector<GtInstance> tabletop_instances(const Dataset& src, std::mt19937& rng, Eigen::Vector3d& up) {
  std::uniform_real_distribution<double> unit(0, 1), depth(650, 1150), lateral(-0.2, 0.2);
  const double elevation = (10 + 70 * unit(rng)) * M_PI / 180, roll = (unit(rng) - 0.5) * M_PI / 3;
  // Roll 0: the table's normal points up in the image (-y) and towards the camera (-z).
  up = Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()) *
       Eigen::Vector3d(0, -std::cos(elevation), -std::sin(elevation));
  std::vector<int> ids;
  for (const auto& [id, m] : src.models) ids.push_back(id);
  std::shuffle(ids.begin(), ids.end(), rng);
  const int count = 1 + static_cast<int>(rng() % 3);
  Eigen::Matrix3d align;  // a rotation taking the model's z axis to the table's normal
  align.col(0) = up.unitOrthogonal();
  align.col(1) = up.cross(align.col(0));
  align.col(2) = up;
  std::vector<GtInstance> gt;
  Eigen::Vector3d table_point = Eigen::Vector3d::Zero();  // a point of the table, set by the first object
  for (int k = 0; k < count && k < static_cast<int>(ids.size()); ++k) {
    const ModelInfo& info = src.models.at(ids[static_cast<std::size_t>(k)]);
    for (int tries = 0; tries < 20; ++tries) {
      const double z = depth(rng);
      Eigen::Vector3d q(lateral(rng) * z, lateral(rng) * z * 0.75, z);
      if (gt.empty()) table_point = q;
      q -= up.dot(q - table_point) * up;  // onto the table
      Pose p;
      p.R = align * Eigen::AngleAxisd(2 * M_PI * unit(rng), Eigen::Vector3d::UnitZ()).toRotationMatrix();
      p.t = q - info.min.z() * up;  // the model's base (z = min.z) on the table
      bool apart = true;
      for (const auto& g : gt)
        apart = apart && (g.pose.t - p.t).norm() > 0.5 * (info.diameter + src.models.at(g.obj_id).diameter);
      if (!apart) continue;
      gt.push_back(GtInstance{ids[static_cast<std::size_t>(k)], p});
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

}  // namespace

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
  if (params.kind != "lmo-poses" && params.kind != "random" && params.kind != "tabletop")
    throw DataError(params.source, "unknown synthetic scene kind '" + params.kind + "' (lmo-poses, random or tabletop)");
  std::map<int, Mesh> meshes;
  for (const auto& [id, info] : src.models) meshes[id] = read_ply(src.model_path(id));

  fs::create_directories(params.out);
  for (const char* sub : {"models", "models_eval"})
    if (fs::exists(src.root + "/" + sub))
      fs::copy(src.root + "/" + sub, params.out + "/" + sub, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  fs::copy_file(src.root + "/camera.json", params.out + "/camera.json", fs::copy_options::overwrite_existing);

  std::mt19937 rng(params.seed);
  // The frames: lists of (object, pose).
  std::vector<std::pair<int, std::vector<GtInstance>>> frames;
  std::vector<Eigen::Vector3d> table_up;  // tabletop: per frame the table's normal towards the camera (camera frame)
  int scene_id = 1;
  if (params.kind == "lmo-poses") {
    scene_id = 2;
    const Scene scene = load_scene(src, 2);
    for (const auto& [im, f] : scene.frames) {
      if (params.frames > 0 && static_cast<int>(frames.size()) >= params.frames) break;
      if (!f.gt.empty()) frames.emplace_back(im, f.gt);
    }
  } else if (params.kind == "tabletop") {
    const int n = params.frames > 0 ? params.frames : 50;
    for (int im = 0; im < n; ++im) {
      frames.emplace_back(im, tabletop_instances(src, rng, table_up.emplace_back()));
    }
  } else {
    const int n = params.frames > 0 ? params.frames : 50;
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
      frames.emplace_back(im, gt);
    }
  }

  const std::string dir = params.out + "/test/" + pad6(scene_id);
  for (const char* sub : {"rgb", "depth", "mask_visib", "coords"}) fs::create_directories(dir + "/" + sub);
  json scene_camera = json::object(), scene_gt = json::object(), scene_gt_info = json::object();
  Camera cam = src.camera;
  std::normal_distribution<double> gauss(0, 1);
  std::uniform_real_distribution<double> unit(0, 1);
  int done = 0;
  for (const auto& frame : frames) {
    // Plain names, not a structured binding: the lambdas below capture them (C++17 cannot capture bindings).
    const int im = frame.first;
    const std::vector<GtInstance>& gt = frame.second;
    // Supporting plane below the objects: through their centres (least squares when there are three or more),
    // moved 50 mm away from the camera along its normal.
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const auto& g : gt) centroid += g.pose.t;
    centroid /= static_cast<double>(gt.size());
    Eigen::Vector3d normal(0, -0.5, 1);
    if (!table_up.empty()) {
      // The table the objects stand on: through their bases (all at the same height along its normal).
      const Eigen::Vector3d up = table_up[static_cast<std::size_t>(done)];
      const auto& first = gt.front();
      centroid = first.pose.t + src.models.at(first.obj_id).min.z() * up + 50 * up;
      normal = -up;
    } else if (gt.size() >= 3) {
      Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
      for (const auto& g : gt) C += (g.pose.t - centroid) * (g.pose.t - centroid).transpose();
      normal = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(C).eigenvectors().col(0);
    }
    normal.normalize();
    if (table_up.empty() && normal.dot(centroid) < 0) normal = -normal;
    const Eigen::Vector3d on_plane = centroid + 50 * normal;
    const Eigen::Vector3d e1 = normal.unitOrthogonal(), e2 = normal.cross(e1);
    Mesh plane;
    {
      const auto c = [&](double a, double b) { return (on_plane + a * e1 + b * e2).cast<float>().eval(); };
      if (table_up.empty()) {
        add_quad(plane, c(-1500, -1500), c(-1500, 1500), c(1500, 1500), c(1500, -1500), {150, 140, 130});
      } else {
        // A cluttered desk: 50 mm tiles, half of them the desk's colour, half paper, print or board of any colour.
        const auto desk = random_color(rng);
        for (int i = -30; i < 30; ++i)
          for (int j = -30; j < 30; ++j) {
            const double a = 50.0 * i, b = 50.0 * j;
            add_quad(plane, c(a, b), c(a, b + 50), c(a + 50, b + 50), c(a + 50, b), unit(rng) < 0.5 ? desk : tile_color(rng));
          }
      }
      if (plane.normals[0].cast<double>().dot(normal) > 0)
        for (auto& n : plane.normals) n = -n;  // facing the camera
    }
    std::vector<Mesh> clutter;
    std::vector<Pose> clutter_pose;
    const int n_clutter = table_up.empty() ? 3 + static_cast<int>(rng() % 4) : 8 + static_cast<int>(rng() % 8);
    const double clutter_spread = table_up.empty() ? 500 : 900;
    for (int k = 0; k < n_clutter; ++k) {
      const float s = static_cast<float>(20 + 40 * unit(rng));
      clutter.push_back(rng() % 2 ? make_box(Eigen::Vector3f(s, s * float(0.5 + unit(rng)), s * float(0.5 + unit(rng))), random_color(rng))
                                  : make_cylinder(s * 0.6f, s, random_color(rng)));
      Pose p = look_pose(on_plane + (unit(rng) - 0.5) * clutter_spread * e1 + (unit(rng) - 0.5) * clutter_spread * e2 - 30 * normal, rng);
      clutter_pose.push_back(p);
    }
    // Objects first (their index is the instance), then the plane and the clutter.
    auto scene_meshes = [&] {
      std::vector<Placed> all;
      for (std::size_t i = 0; i < gt.size(); ++i) all.push_back({&meshes.at(gt[i].obj_id), gt[i].pose, static_cast<int>(i)});
      all.push_back({&plane, Pose{}, -1});
      for (std::size_t k = 0; k < clutter.size(); ++k) all.push_back({&clutter[k], clutter_pose[k], -1});
      return all;
    };
    std::vector<Placed> placed = scene_meshes();

    RenderOptions ro;
    ro.light_direction = Eigen::Vector3f(float(unit(rng) - 0.5), float(unit(rng) - 0.5), -1.0f).normalized();
    ro.ambient = static_cast<float>(0.3 + 0.2 * unit(rng));
    ro.diffuse = static_cast<float>(0.5 + 0.3 * unit(rng));
    // Alone renderings of the objects (for px_count_all, coordinates), then the composite z-buffer.
    std::vector<Rendering> alone;
    for (std::size_t i = 0; i < gt.size(); ++i) alone.push_back(render(*placed[i].mesh, placed[i].pose, cam, ro));
    // The composite z-buffer: each mesh rendered once and merged (nearest wins, ties keep the earlier mesh), so an
    // occluder added later is merged on top without rendering the scene again.
    const std::size_t npx = static_cast<std::size_t>(cam.width) * cam.height;
    Image<float> depth;
    RgbImage rgb;
    Image<int> owner;
    depth.width = rgb.width = owner.width = cam.width;
    depth.height = rgb.height = owner.height = cam.height;
    depth.pixels.assign(npx, 0.0f);
    rgb.pixels.assign(npx, Rgb{});
    owner.pixels.assign(npx, -2);
    auto merge = [&](const Placed& m, std::size_t k) {
      const Rendering r = k < gt.size() ? alone[k] : render(*m.mesh, m.pose, cam, RenderOptions{false, true, ro.light_direction, ro.ambient, ro.diffuse});
      for (std::size_t i = 0; i < npx; ++i) {
        if (!r.mask.pixels[i]) continue;
        if (depth.pixels[i] == 0 || r.depth.pixels[i] < depth.pixels[i]) {
          depth.pixels[i] = r.depth.pixels[i];
          rgb.pixels[i] = r.color.pixels[i];
          owner.pixels[i] = m.instance;
        }
      }
    };
    for (std::size_t k = 0; k < placed.size(); ++k) merge(placed[k], k);
    if (params.kind != "lmo-poses") {
      // Occluders between the camera and each object until roughly the requested share is hidden.
      for (std::size_t i = 0; i < gt.size(); ++i) {
        for (int tries = 0; tries < 6; ++tries) {
          std::size_t all = 0, vis = 0;
          for (std::size_t p = 0; p < owner.pixels.size(); ++p) {
            all += alone[i].mask.pixels[p];
            vis += owner.pixels[p] == static_cast<int>(i);
          }
          if (all == 0 || static_cast<double>(vis) / static_cast<double>(all) <= 1 - params.occlusion) break;
          const double radius = src.models.at(gt[i].obj_id).diameter / 2;
          const Eigen::Vector3d toward = gt[i].pose.t * (0.6 + 0.2 * unit(rng));
          const Eigen::Vector3d side = gt[i].pose.t.unitOrthogonal();
          const Eigen::Vector3d up = gt[i].pose.t.normalized().cross(side);
          const double shift = radius * 0.6 * (0.4 + params.occlusion);
          clutter.push_back(make_box(Eigen::Vector3f(float(radius * 0.35), float(radius * 0.35), 10.0f), random_color(rng)));
          Pose p;
          p.t = toward + shift * (unit(rng) - 0.5) * 2 * side + shift * (unit(rng) - 0.5) * 2 * up;
          clutter_pose.push_back(p);
          placed = scene_meshes();
          merge(placed.back(), placed.size() - 1);
        }
      }
    }

    // Sensor-like depth: noise growing with z^2, 1 mm quantisation, holes at depth edges and grazing angles.
    DepthImage raw;
    raw.width = depth.width;
    raw.height = depth.height;
    raw.pixels.assign(depth.pixels.size(), 0);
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
        const double noisy = z + params.noise_k * double(z) * z * gauss(rng);
        raw.at(x, y) = static_cast<std::uint16_t>(std::clamp(std::lround(noisy / cam.depth_scale), 0L, 65535L));
      }

    if (!table_up.empty()) camera_colour(rgb, rng);
    write_rgb_png(dir + "/rgb/" + pad6(im) + ".png", rgb);
    write_depth_png(dir + "/depth/" + pad6(im) + ".png", raw);
    scene_camera[std::to_string(im)] = {{"cam_K", {cam.fx, 0.0, cam.cx, 0.0, cam.fy, cam.cy, 0.0, 0.0, 1.0}},
                                        {"depth_scale", cam.depth_scale}};
    json gts = json::array(), infos = json::array();
    for (std::size_t i = 0; i < gt.size(); ++i) {
      const Pose& p = gt[i].pose;
      gts.push_back({{"obj_id", gt[i].obj_id},
                     {"cam_R_m2c", {p.R(0, 0), p.R(0, 1), p.R(0, 2), p.R(1, 0), p.R(1, 1), p.R(1, 2), p.R(2, 0), p.R(2, 1), p.R(2, 2)}},
                     {"cam_t_m2c", {p.t.x(), p.t.y(), p.t.z()}}});
      Image<std::uint8_t> vis;
      vis.width = depth.width;
      vis.height = depth.height;
      vis.pixels.assign(depth.pixels.size(), 0);
      int all = 0, visible = 0, valid = 0;
      int bx0 = depth.width, by0 = depth.height, bx1 = -1, by1 = -1, vx0 = depth.width, vy0 = depth.height, vx1 = -1, vy1 = -1;
      for (int y = 0; y < depth.height; ++y)
        for (int x = 0; x < depth.width; ++x) {
          const std::size_t k = static_cast<std::size_t>(y) * depth.width + x;
          if (!alone[i].mask.pixels[k]) continue;
          ++all;
          valid += raw.pixels[k] != 0;
          bx0 = std::min(bx0, x), by0 = std::min(by0, y), bx1 = std::max(bx1, x), by1 = std::max(by1, y);
          if (owner.pixels[k] == static_cast<int>(i)) {
            ++visible;
            vis.pixels[k] = 255;
            vx0 = std::min(vx0, x), vy0 = std::min(vy0, y), vx1 = std::max(vx1, x), vy1 = std::max(vy1, y);
          }
        }
      auto box = [](int x0, int y0, int x1, int y1) { return x1 < 0 ? json({-1, -1, -1, -1}) : json({x0, y0, x1 - x0 + 1, y1 - y0 + 1}); };
      infos.push_back({{"bbox_obj", box(bx0, by0, bx1, by1)}, {"bbox_visib", box(vx0, vy0, vx1, vy1)},
                       {"px_count_all", all}, {"px_count_valid", valid}, {"px_count_visib", visible},
                       {"visib_fract", all ? double(visible) / all : 0.0}});
      const std::string stem = pad6(im) + "_" + pad6(static_cast<int>(i));
      RgbImage mask_img;
      mask_img.width = vis.width;
      mask_img.height = vis.height;
      mask_img.pixels.resize(vis.pixels.size());
      for (std::size_t k = 0; k < vis.pixels.size(); ++k) mask_img.pixels[k] = Rgb{vis.pixels[k], vis.pixels[k], vis.pixels[k]};
      write_rgb_png(dir + "/mask_visib/" + stem + ".png", mask_img);
      write_coords_png(dir + "/coords/" + stem + ".png", alone[i].coordinates, vis, src.models.at(gt[i].obj_id).min);
    }
    scene_gt[std::to_string(im)] = gts;
    scene_gt_info[std::to_string(im)] = infos;
    ++done;
    if (progress) progress(done, static_cast<int>(frames.size()));
  }
  write_json(dir + "/scene_camera.json", scene_camera);
  write_json(dir + "/scene_gt.json", scene_gt);
  write_json(dir + "/scene_gt_info.json", scene_gt_info);
  // Models info with the source's values.
  {
    std::ifstream in(src.root + "/models/models_info.json");
    if (!fs::exists(params.out + "/models/models_info.json")) {
      std::ofstream out(params.out + "/models/models_info.json");
      out << in.rdbuf();
    }
  }
  return done;
}

}  // namespace pose
