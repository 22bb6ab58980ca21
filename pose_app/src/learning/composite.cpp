// Composite training scenes: rendered objects in real RGB-D frames (pose/composite.hpp).

#include "pose/composite.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <set>
#include <stdexcept>

#include "geometry/primitives.hpp"
#include "pose/depth.hpp"
#include "pose/error.hpp"
#include "pose/render.hpp"
#include "pose/sensor.hpp"

namespace pose {
namespace {

double uniform(std::mt19937& rng, double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); }

/// The scene as it is built: clean depth (mm, 0 = none), colour, and per pixel the instance seen there (-1: a real
/// frame's pixel).
struct Canvas {
  Image<float> depth;
  RgbImage rgb;
  Image<int> owner;
};

/// A rendered instance, before the sensor.
struct Rendered {
  int obj_id = 0;  ///< 0: a distractor (background)
  Pose pose;
  Rendering r;        ///< alone: depth, mask, coordinates
  RgbImage albedo;    ///< the surface's colour before lighting, at r.mask
  std::size_t silhouette = 0;
};

/// A place to stand an object: a point of the frame and its surface normal towards the camera.
struct Support {
  Eigen::Vector3d point, normal;
};

/// A plane of the frame at a pixel: the point and the normal towards the camera. The normal is fitted (least
/// squares) to the points within 50 mm of the pixel's neighbourhood, and the place is taken only where they are
/// planar (RMS distance under max(2 mm, 0.3 % of z)): a sensor's noise tilts normals from nearby points by tens of
/// degrees, and an object must stand as it would on a real table.
bool support_at(const Image<float>& depth, const Camera& cam, int x, int y, Support& s) {
  const double z0 = depth.at(x, y);
  if (z0 <= 0) return false;
  const int r = std::clamp(static_cast<int>(50.0 * cam.fx / z0), 4, 40), step = std::max(1, r / 5);
  if (x < r || y < r || x + r >= depth.width || y + r >= depth.height) return false;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
  int n = 0, all = 0;
  for (int v = y - r; v <= y + r; v += step)
    for (int u = x - r; u <= x + r; u += step) {
      ++all;
      const double z = depth.at(u, v);
      if (z <= 0 || std::abs(z - z0) > 0.1 * z0) continue;
      const Eigen::Vector3d p((u - cam.cx) * z / cam.fx, (v - cam.cy) * z / cam.fy, z);
      sum += p;
      outer += p * p.transpose();
      ++n;
    }
  if (n < 0.8 * all || n < 12) return false;
  const Eigen::Vector3d mean = sum / n;
  const Eigen::Matrix3d cov = outer / n - mean * mean.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  if (std::sqrt(std::max(0.0, eig.eigenvalues()(0))) > std::max(2.0, 0.003 * z0)) return false;
  Eigen::Vector3d nrm = eig.eigenvectors().col(0);
  const Eigen::Vector3d c((x - cam.cx) * z0 / cam.fx, (y - cam.cy) * z0 / cam.fy, z0);
  if (nrm.dot(c) > 0) nrm = -nrm;
  if (nrm.dot(-c.normalized()) < 0.35) return false;  // seen at a grazing angle: no place to stand an object
  s.point = c - (c - mean).dot(nrm) * nrm;  // on the fitted plane
  s.normal = nrm;
  return true;
}

/// Most frames are taken with the camera upright, so a surface whose normal points up the image (a table, a
/// shelf, the floor) or straight at the camera (a desk or a bin seen from above) is where objects stand; walls seen
/// at an angle are taken only now and then.
bool level(const Support& s) { return s.normal.y() < -0.25 || s.normal.z() < -0.85; }

/// A random turn of the camera that keeps the target view inside the frame (the identity when none does), and a
/// mirror at random.
BackgroundView random_view(const BackgroundFrame& frame, const Camera& cam, std::mt19937& rng) {
  BackgroundView v;
  v.mirror = rng() % 2 == 1;
  for (double limit : {20.0, 10.0, 5.0, 2.0}) {
    for (int tries = 0; tries < 4; ++tries) {
      const double a = limit * M_PI / 180;
      BackgroundView t = v;
      t.rotation = (Eigen::AngleAxisd(uniform(rng, -a, a), Eigen::Vector3d::UnitY()) *
                    Eigen::AngleAxisd(uniform(rng, -a, a), Eigen::Vector3d::UnitX()) *
                    Eigen::AngleAxisd(uniform(rng, -a, a), Eigen::Vector3d::UnitZ()))
                       .toRotationMatrix();
      if (view_inside(frame, cam, t)) return t;
    }
  }
  return v;
}

Eigen::Matrix3d random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> g(0, 1);
  return Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized().toRotationMatrix();
}

/// A pose of the object standing on `s`: a resting pose chosen by probability, model +z up, or a random rotation
/// touching the plane; turned about the normal at random.
Pose stand_on(const Mesh& mesh, const std::vector<RestingPose>& rests, const std::string& orientation,
              double random_rotation_share, const Support& s, std::mt19937& rng) {
  const double azimuth = uniform(rng, 0, 2 * M_PI);
  const bool random = orientation == "any" || uniform(rng, 0, 1) < random_rotation_share;
  RestingPose rest;
  if (random) {
    const Eigen::Matrix3d R = random_rotation(rng);
    rest.down = R.transpose() * -s.normal;
  } else if (orientation == "upright") {
    rest.down = -Eigen::Vector3d::UnitZ();
  } else {
    double u = uniform(rng, 0, 1);
    rest = rests.back();
    for (const RestingPose& r : rests)
      if ((u -= r.placement) <= 0) {
        rest = r;
        break;
      }
  }
  rest.support = -INFINITY;
  for (const auto& v : mesh.vertices) rest.support = std::max(rest.support, v.cast<double>().dot(rest.down));
  return rest_on_plane(rest, s.point, s.normal, azimuth);
}

/// Merges a rendering into the canvas (nearer wins) as instance `k`.
void merge_instance(Canvas& c, const Rendered& inst, int k) {
  for (std::size_t i = 0; i < c.depth.pixels.size(); ++i) {
    if (!inst.r.mask.pixels[i]) continue;
    const float z = inst.r.depth.pixels[i];
    if (c.depth.pixels[i] <= 0 || z < c.depth.pixels[i]) {
      c.depth.pixels[i] = z;
      c.owner.pixels[i] = k;
    }
  }
}

/// Whether every instance keeps enough of its silhouette visible.
bool all_visible(const Canvas& c, const std::vector<Rendered>& insts, const CompositeParams& p) {
  std::vector<std::size_t> seen(insts.size(), 0);
  for (int o : c.owner.pixels)
    if (o >= 0) ++seen[static_cast<std::size_t>(o)];
  for (std::size_t k = 0; k < insts.size(); ++k)
    if (insts[k].obj_id == 0) continue;  // a distractor may be hidden
    else if (static_cast<double>(seen[k]) < p.min_visible * static_cast<double>(insts[k].silhouette) ||
        seen[k] < static_cast<std::size_t>(p.min_visible_pixels))
      return false;
  return true;
}

/// A depth-continuous region of `depth` grown from `seed` (4-neighbours within max(8 mm, 1.5 % of z)) up to `cap`
/// pixels; `complete` tells whether it ended before the cap (then it is a whole surface bounded by depth edges, the
/// outline of a real thing).
std::vector<std::size_t> grow_region(const Image<float>& depth, std::size_t seed, std::size_t cap, bool& complete) {
  const int W = depth.width, H = depth.height;
  std::vector<std::uint8_t> seen(depth.pixels.size(), 0);
  std::vector<std::size_t> region{seed};
  seen[seed] = 1;
  for (std::size_t head = 0; head < region.size() && region.size() < cap; ++head) {
    const std::size_t i = region[head];
    const int x = static_cast<int>(i % static_cast<std::size_t>(W)), y = static_cast<int>(i / static_cast<std::size_t>(W));
    const float z = depth.pixels[i];
    for (auto [dx, dy] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
      const int xx = x + dx, yy = y + dy;
      if (xx < 0 || yy < 0 || xx >= W || yy >= H) continue;
      const std::size_t j = static_cast<std::size_t>(yy) * W + xx;
      const float zz = depth.pixels[j];
      if (seen[j] || zz <= 0 || std::abs(zz - z) > std::max(8.0f, 0.015f * z)) continue;
      seen[j] = 1;
      region.push_back(j);
    }
  }
  complete = region.size() < cap;
  if (region.size() > cap) region.resize(cap);
  return region;
}

/// A piece of a real frame (`src_depth`, `src_rgb`, in the target camera) moved in front of the instance so that it
/// covers part of it: a depth-continuous region, preferably a whole surface of a real thing, translated along the
/// optical axis to 50 to 90 % of the instance's nearest depth, its image scaled by the depth ratio as the move
/// scales it (regions 0.6 to 1.6 times as far are taken, so that the scaling stays mild), placed over a random pixel
/// of the instance's silhouette.
void add_occluder(Canvas& c, const Image<float>& src_depth, const RgbImage& src_rgb, const Rendered& inst,
                  std::mt19937& rng) {
  const int W = c.depth.width, H = c.depth.height;
  std::vector<std::size_t> sil;
  float nearest = INFINITY;
  for (std::size_t i = 0; i < inst.r.mask.pixels.size(); ++i)
    if (inst.r.mask.pixels[i]) {
      sil.push_back(i);
      nearest = std::min(nearest, inst.r.depth.pixels[i]);
    }
  if (sil.empty()) return;
  const double z_new = nearest * uniform(rng, 0.5, 0.9);
  const double area = uniform(rng, 0.2, 0.9) * static_cast<double>(sil.size());  // target pixels to cover
  std::uniform_int_distribution<std::size_t> any(0, src_depth.pixels.size() - 1);
  std::vector<std::size_t> region;
  std::size_t seed = 0;
  for (int tries = 0; tries < 60; ++tries) {
    const std::size_t s = any(rng);
    const double z = src_depth.pixels[s];
    if (!(z >= 0.6 * z_new && z <= 1.6 * z_new)) continue;
    const double zoom = z / z_new;
    bool complete = false;
    std::vector<std::size_t> r = grow_region(src_depth, s, static_cast<std::size_t>(std::max(30.0, area / (zoom * zoom))), complete);
    if (r.size() < 30) continue;
    region = std::move(r);
    seed = s;
    if (complete) break;  // a whole thing: take it; otherwise keep looking, with this one in hand
  }
  if (region.empty()) return;
  const double zoom = src_depth.pixels[seed] / z_new;  // target pixels per source pixel
  std::vector<std::uint8_t> in(src_depth.pixels.size(), 0);
  int x0 = W, y0 = H, x1 = -1, y1 = -1;
  for (std::size_t i : region) {
    in[i] = 1;
    const int x = static_cast<int>(i % static_cast<std::size_t>(W)), y = static_cast<int>(i / static_cast<std::size_t>(W));
    x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x), y1 = std::max(y1, y);
  }
  const std::size_t at = sil[std::uniform_int_distribution<std::size_t>(0, sil.size() - 1)(rng)];
  const int sx = static_cast<int>(seed % static_cast<std::size_t>(W)), sy = static_cast<int>(seed / static_cast<std::size_t>(W));
  const int tx = static_cast<int>(at % static_cast<std::size_t>(W)), ty = static_cast<int>(at / static_cast<std::size_t>(W));
  const int bx0 = std::max(0, static_cast<int>(std::floor(tx + (x0 - sx) * zoom))), bx1 = std::min(W - 1, static_cast<int>(std::ceil(tx + (x1 - sx) * zoom)));
  const int by0 = std::max(0, static_cast<int>(std::floor(ty + (y0 - sy) * zoom))), by1 = std::min(H - 1, static_cast<int>(std::ceil(ty + (y1 - sy) * zoom)));
  const float dz = static_cast<float>(z_new - src_depth.pixels[seed]);
  for (int y = by0; y <= by1; ++y)
    for (int x = bx0; x <= bx1; ++x) {
      const int u = sx + static_cast<int>(std::lround((x - tx) / zoom)), v = sy + static_cast<int>(std::lround((y - ty) / zoom));
      if (u < 0 || v < 0 || u >= W || v >= H) continue;
      const std::size_t s = static_cast<std::size_t>(v) * W + u;
      if (!in[s]) continue;
      const float z = src_depth.pixels[s] + dz;
      const std::size_t t = static_cast<std::size_t>(y) * W + x;
      if (z <= 0 || (c.depth.pixels[t] > 0 && c.depth.pixels[t] <= z)) continue;
      c.depth.pixels[t] = z;
      c.rgb.pixels[t] = src_rgb.pixels[s];
      c.owner.pixels[t] = -1;
    }
}

/// `d` rendered at d.pose in its plain vertex colours (the sensor model shades them): the rendering, the silhouette's
/// size and the albedo.
void render_plain(const Mesh& mesh, const Camera& cam, bool coordinates, Rendered& d) {
  RenderOptions ro;
  ro.coordinates = coordinates;
  ro.ambient = 1.0f;
  ro.diffuse = 0.0f;
  d.r = render(mesh, d.pose, cam, ro);
  d.silhouette = 0;
  for (std::uint8_t x : d.r.mask.pixels) d.silhouette += x;
  d.albedo = d.r.color;
}

/// `d`'s albedo one colour wherever it is seen: a mesh without vertex colours.
void paint(Rendered& d, const Rgb& colour) {
  for (std::size_t i = 0; i < d.albedo.pixels.size(); ++i)
    if (d.r.mask.pixels[i]) d.albedo.pixels[i] = colour;
}

/// A distractor: a box, cylinder or ellipsoid about the size of the dataset's objects, in colours of the objects'
/// own surfaces (`palette`), standing on `s`. It is background: the forest must tell an object from a thing of its
/// colour by its shape.
Rendered distractor(const std::vector<Rgb>& palette, double size_mm, const Support& s, const Camera& cam, std::mt19937& rng) {
  std::uniform_real_distribution<float> extent(0.12f, 0.5f);
  const float sz = static_cast<float>(size_mm);
  const Eigen::Vector3f half(sz * extent(rng), sz * extent(rng), sz * extent(rng));
  const Rgb base = palette[std::uniform_int_distribution<std::size_t>(0, palette.size() - 1)(rng)];
  const std::array<std::uint8_t, 3> colour{base.r, base.g, base.b};
  const unsigned kind = rng() % 3;
  Mesh m = kind == 0 ? detail::make_box(half, colour)
                     : kind == 1 ? detail::make_cylinder(std::min(half.x(), half.y()), half.z(), colour)
                                 : detail::make_ellipsoid(half, colour);
  if (rng() % 3 == 0)  // some in patches of several of the objects' colours, as prints and labels are
    for (std::size_t v = 0; v < m.colors.size(); v += 4) {
      const Rgb c = palette[std::uniform_int_distribution<std::size_t>(0, palette.size() - 1)(rng)];
      for (std::size_t k = v; k < std::min(v + 4, m.colors.size()); ++k) m.colors[k] = {c.r, c.g, c.b};
    }
  RestingPose rest;
  rest.down = rng() % 4 == 0 ? random_rotation(rng).col(0) : Eigen::Vector3d(0, 0, -1);
  rest.support = -INFINITY;
  for (const auto& v : m.vertices) rest.support = std::max(rest.support, v.cast<double>().dot(rest.down));
  Rendered d;
  d.pose = rest_on_plane(rest, s.point, s.normal, uniform(rng, 0, 2 * M_PI));
  render_plain(m, cam, false, d);
  return d;
}

/// A distractor of another object's mesh standing on `s` in one of its resting poses (whatever the dataset's
/// orientation: its axes are its own dataset's), in its own vertex colours or, without any, in one of the objects'.
Rendered mesh_distractor(const Mesh& mesh, const std::vector<RestingPose>& rests, const std::vector<Rgb>& palette,
                         double random_rotation_share, const Support& s, const Camera& cam, std::mt19937& rng) {
  Rendered d;
  d.pose = stand_on(mesh, rests, "resting", random_rotation_share, s, rng);
  render_plain(mesh, cam, false, d);
  if (!has_vertex_colours(mesh)) paint(d, palette[std::uniform_int_distribution<std::size_t>(0, palette.size() - 1)(rng)]);
  return d;
}

/// The renderings' pixels through the sensor model: shaded colour with the camera's response composed onto the
/// canvas, and the depth as the sensor measures it.
void apply_sensor(Canvas& c, const std::vector<Rendered>& insts, const Camera& cam, std::mt19937& rng) {
  const int W = c.depth.width, H = c.depth.height;
  Image<std::uint8_t> rendered = filled_image(W, H, std::uint8_t{0});
  RgbImage albedo = filled_image(W, H, Rgb{}), layer = albedo;
  Image<float> highlight = filled_image(W, H, 0.0f);
  const LightModel light = random_light(rng);
  for (std::size_t k = 0; k < insts.size(); ++k) {
    const Rendered& in = insts[k];
    // Normals and points of the instance's own clean surface.
    Image<Eigen::Vector3f> pts = filled_image(W, H, Eigen::Vector3f(Eigen::Vector3f::Constant(NAN)));
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const float z = in.r.depth.at(x, y);
        if (in.r.mask.at(x, y) && z > 0)
          pts.at(x, y) = Eigen::Vector3f(static_cast<float>((x - cam.cx) * z / cam.fx), static_cast<float>((y - cam.cy) * z / cam.fy), z);
      }
    RgbImage shaded;
    Image<float> spec;
    shade(in.albedo, depth_normals(pts, 20.0f), pts, in.r.mask, light, shaded, spec);
    for (std::size_t i = 0; i < c.owner.pixels.size(); ++i)
      if (c.owner.pixels[i] == static_cast<int>(k)) {
        rendered.pixels[i] = 1;
        albedo.pixels[i] = in.albedo.pixels[i];
        layer.pixels[i] = shaded.pixels[i];
        highlight.pixels[i] = spec.pixels[i];
      }
  }
  simulate_depth_sensor(c.depth, rendered, albedo, highlight, cam, random_depth_sensor(rng), rng);
  compose_rendered_layer(c.rgb, layer, rendered, random_colour_camera(rng), rng);
  // The whole image through one more white balance and exposure, so that no background keeps its camera's colours.
  float gain[3];
  const double exposure = uniform(rng, 0.8, 1.2);
  for (float& g : gain) g = static_cast<float>(exposure * uniform(rng, 0.93, 1.07));
  for (Rgb& p : c.rgb.pixels) {
    std::uint8_t* ch[3] = {&p.r, &p.g, &p.b};
    for (int k = 0; k < 3; ++k) *ch[k] = static_cast<std::uint8_t>(std::clamp(std::lround(gain[k] * *ch[k]), 0L, 255L));
  }
}

}  // namespace

CompositeScenes::CompositeScenes(const Dataset& dataset, const BackgroundSet& backgrounds, CompositeParams params)
    : backgrounds_(&backgrounds), camera_(dataset.camera), params_(std::move(params)) {
  if (backgrounds.frames.empty()) throw DataError(backgrounds.root + "/frames.json", "no background frames to composite into");
  if (dataset.models.empty()) throw DataError(dataset.root + "/models/models_info.json", "the dataset has no models");
  if (params_.orientation == "auto") {
    const auto range = stated_elevation_range(dataset);
    char buf[200];
    if (range && range->first >= -20) {
      params_.orientation = "upright";
      std::snprintf(buf, sizeof buf, "dataset_info.md gives test views from %.0f to %.0f degrees of elevation: objects stand "
                    "with the model's z axis up", range->first, range->second);
    } else {
      params_.orientation = "resting";
      std::snprintf(buf, sizeof buf, "the dataset says nothing of which model axis is up%s: objects stand in resting "
                    "poses computed from their meshes", range ? " (its views come from all around)" : "");
    }
    orientation_reason_ = buf;
  }
  if (params_.orientation != "resting" && params_.orientation != "upright" && params_.orientation != "any")
    throw std::invalid_argument("orientation '" + params_.orientation + "' is not auto, resting, upright or any");
  if (!(params_.min_distance_mm > 0 && params_.max_distance_mm > params_.min_distance_mm) || params_.max_objects < 1 ||
      params_.max_instances_per_object < 1 ||
      !(params_.max_world_scale >= 1))
    throw std::invalid_argument("composite scenes: distances must satisfy 0 < min < max, objects and instances per object >= 1, scale >= 1");
  camera_.depth_scale = 1.0;
  for (const auto& [id, info] : dataset.models) {
    Object o;
    o.mesh = read_ply(dataset.model_path(id));
    o.info = info;
    o.rests = resting_poses(o.mesh);
    o.coloured = has_vertex_colours(o.mesh);
    if (o.coloured)  // up to 500 of its vertex colours for the distractors
      for (std::size_t v = 0; v < o.mesh.colors.size(); v += std::max<std::size_t>(1, o.mesh.colors.size() / 500))
        palette_.push_back(Rgb{o.mesh.colors[v][0], o.mesh.colors[v][1], o.mesh.colors[v][2]});
    mean_diameter_ += info.diameter / static_cast<double>(dataset.models.size());
    objects_.emplace(id, std::move(o));
  }
  if (!(params_.distractor_mesh_share >= 0 && params_.distractor_mesh_share <= 1))
    throw std::invalid_argument("composite scenes: the share of mesh distractors must lie in [0, 1]");
  std::set<std::filesystem::path> own;
  for (const auto& [id, info] : dataset.models) own.insert(std::filesystem::weakly_canonical(dataset.model_path(id)));
  for (const std::string& path : params_.distractor_meshes) {
    if (own.count(std::filesystem::weakly_canonical(path)))
      throw std::invalid_argument(path + " is a model of the dataset itself: it cannot also be a distractor (background)");
    DistractorMesh d;
    d.mesh = read_ply(path);
    if (d.mesh.faces.empty()) throw DataError(path, "a distractor mesh needs faces");
    d.rests = resting_poses(d.mesh);
    distractor_meshes_.push_back(std::move(d));
  }
  if (palette_.empty()) {  // no mesh has colour: distractors in any colour (they still teach shape)
    std::mt19937 rng(1);
    std::uniform_int_distribution<int> ch(20, 235);
    for (int k = 0; k < 64; ++k)
      palette_.push_back(Rgb{static_cast<std::uint8_t>(ch(rng)), static_cast<std::uint8_t>(ch(rng)), static_cast<std::uint8_t>(ch(rng))});
  }
  // Frames weighted 1 / sqrt(frames of their source): a recording of many frames does not crowd out the others.
  std::map<std::string, int> per_source;
  for (const BackgroundFrame& f : backgrounds.frames) ++per_source[f.source];
  double sum = 0;
  for (const BackgroundFrame& f : backgrounds.frames) frame_weight_.push_back(sum += 1.0 / std::sqrt(per_source[f.source]));
}

bool CompositeScenes::all_coloured() const {
  return std::all_of(objects_.begin(), objects_.end(), [](const auto& o) { return o.second.coloured; });
}
bool CompositeScenes::any_coloured() const {
  return std::any_of(objects_.begin(), objects_.end(), [](const auto& o) { return o.second.coloured; });
}

CompositeScene CompositeScenes::make(unsigned seed) const {
  std::mt19937 rng(seed);
  const Camera& cam = camera_;
  const int W = cam.width, H = cam.height;
  const auto pick_frame = [&]() -> const BackgroundFrame& {
    const double u = uniform(rng, 0, frame_weight_.back());
    const auto k = static_cast<std::size_t>(std::lower_bound(frame_weight_.begin(), frame_weight_.end(), u) - frame_weight_.begin());
    return backgrounds_->frames[std::min(k, frame_weight_.size() - 1)];
  };
  std::vector<int> ids;
  for (const auto& [id, o] : objects_) ids.push_back(id);
  for (int attempt = 0;; ++attempt) {
    const BackgroundFrame& frame = pick_frame();
    Canvas c;
    view_background(frame, cam, random_view(frame, cam, rng), c.depth, c.rgb);
    c.owner = filled_image(W, H, -1);
    // Candidate places: pixels of the frame's surfaces facing the camera.
    std::vector<Support> places;
    std::uniform_int_distribution<int> px(0, W - 1), py(0, H - 1);
    for (int k = 0; k < 600 && places.size() < 120; ++k) {
      Support s;
      if (support_at(c.depth, cam, px(rng), py(rng), s) && (level(s) || uniform(rng, 0, 1) < params_.wall_share)) places.push_back(s);
    }
    if (places.empty()) {
      if (attempt > 50) throw DataError(backgrounds_->root, "no background frame has a surface to stand objects on");
      continue;
    }
    // The world's scale: the first place lands at a random distance in the range.
    const Support& first = places[std::uniform_int_distribution<std::size_t>(0, places.size() - 1)(rng)];
    const double target = uniform(rng, params_.min_distance_mm, params_.max_distance_mm);
    const double scale = std::clamp(target / first.point.z(), 1.0 / params_.max_world_scale, params_.max_world_scale);
    for (float& z : c.depth.pixels) z *= static_cast<float>(scale);
    for (Support& s : places) s.point *= scale;
    std::shuffle(ids.begin(), ids.end(), rng);
    const int want = 1 + static_cast<int>(rng() % static_cast<unsigned>(params_.max_objects));
    std::vector<int> picks = ids;  // the objects to place, in order, each as often as it is to stand
    if (params_.max_instances_per_object > 1) {
      picks.clear();
      for (int id : ids)
        picks.insert(picks.end(), 1 + rng() % static_cast<unsigned>(params_.max_instances_per_object), id);
    }
    std::vector<Rendered> insts;
    for (std::size_t k = 0; k < picks.size() && static_cast<int>(insts.size()) < want; ++k) {
      const Object& o = lookup(objects_, picks[k], "the composite object");
      for (int tries = 0; tries < 12; ++tries) {
        const Support& s = places[std::uniform_int_distribution<std::size_t>(0, places.size() - 1)(rng)];
        if (s.point.z() < params_.min_distance_mm * 0.8 || s.point.z() > params_.max_distance_mm * 1.2) continue;
        Rendered in;
        in.obj_id = picks[k];
        in.pose = stand_on(o.mesh, o.rests, params_.orientation, params_.random_rotation_share, s, rng);
        bool apart = true;
        for (const Rendered& e : insts)
          apart = apart && (e.pose.t - in.pose.t).norm() > 0.45 * (o.info.diameter + lookup(objects_, e.obj_id, "the composite object").info.diameter);
        if (!apart) continue;
        render_plain(o.mesh, cam, true, in);
        if (in.silhouette < static_cast<std::size_t>(params_.min_visible_pixels)) continue;
        if (!o.coloured) {  // no colour to learn: a random one, so colour features learn nothing from it
          std::uniform_int_distribution<int> ch(30, 230);
          paint(in, Rgb{static_cast<std::uint8_t>(ch(rng)), static_cast<std::uint8_t>(ch(rng)), static_cast<std::uint8_t>(ch(rng))});
        }
        Canvas trial = c;
        merge_instance(trial, in, static_cast<int>(insts.size()));
        insts.push_back(std::move(in));
        if (all_visible(trial, insts, params_)) {
          c = std::move(trial);
          break;
        }
        insts.pop_back();
      }
    }
    if (insts.empty()) continue;
    const std::size_t objects = insts.size();
    // Distractors: primitives in the objects' colours, and other objects' meshes where given.
    const int distractors = static_cast<int>(rng() % static_cast<unsigned>(params_.max_distractors + 1));
    for (int k = 0; k < distractors && !palette_.empty(); ++k) {
      const Support& s = places[std::uniform_int_distribution<std::size_t>(0, places.size() - 1)(rng)];
      const bool of_mesh = !distractor_meshes_.empty() && uniform(rng, 0, 1) < params_.distractor_mesh_share;
      Rendered d;
      if (of_mesh) {
        const DistractorMesh& m = distractor_meshes_[std::uniform_int_distribution<std::size_t>(0, distractor_meshes_.size() - 1)(rng)];
        d = mesh_distractor(m.mesh, m.rests, palette_, params_.random_rotation_share, s, cam, rng);
      } else {
        d = distractor(palette_, mean_diameter_, s, cam, rng);
      }
      if (d.silhouette == 0) continue;
      Canvas trial = c;
      merge_instance(trial, d, static_cast<int>(insts.size()));
      insts.push_back(std::move(d));
      if (all_visible(trial, insts, params_))
        c = std::move(trial);
      else
        insts.pop_back();
    }
    // Real occluders.
    for (std::size_t k = 0; k < objects; ++k) {
      if (uniform(rng, 0, 1) >= params_.occluder_probability) continue;
      const BackgroundFrame& other = pick_frame();
      Image<float> od;
      RgbImage orgb;
      view_background(other, cam, random_view(other, cam, rng), od, orgb);
      Canvas trial = c;
      add_occluder(trial, od, orgb, insts[k], rng);
      if (all_visible(trial, insts, params_)) c = std::move(trial);
    }
    apply_sensor(c, insts, cam, rng);
    CompositeScene scene;
    scene.camera = cam;
    scene.background = frame.name;
    scene.rgb = std::move(c.rgb);
    scene.depth = filled_image(W, H, std::uint16_t{0});
    for (std::size_t i = 0; i < c.depth.pixels.size(); ++i)
      scene.depth.pixels[i] = static_cast<std::uint16_t>(std::clamp(std::lround(c.depth.pixels[i]), 0L, 65534L));
    for (std::size_t k = 0; k < objects; ++k) {
      CompositeInstance ci;
      ci.obj_id = insts[k].obj_id;
      ci.pose = insts[k].pose;
      ci.silhouette = std::move(insts[k].r.mask);
      ci.coordinates = std::move(insts[k].r.coordinates);
      ci.visible = filled_image(W, H, std::uint8_t{0});
      for (std::size_t i = 0; i < c.owner.pixels.size(); ++i) ci.visible.pixels[i] = c.owner.pixels[i] == static_cast<int>(k);
      scene.instances.push_back(std::move(ci));
    }
    return scene;
  }
}

}  // namespace pose
