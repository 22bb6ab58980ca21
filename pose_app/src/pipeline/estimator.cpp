#include "pose/estimator.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "pose/error.hpp"
#include "pose/render.hpp"
#include "pose/shape_symmetry.hpp"

namespace pose {

namespace {

double surface_area(const Mesh& mesh) {
  double area = 0;
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3d a = mesh.vertices[f[0]].cast<double>(), b = mesh.vertices[f[1]].cast<double>(),
                          c = mesh.vertices[f[2]].cast<double>();
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

}  // namespace

namespace {

/// Per face, its unit normal (zero for a degenerate face).
std::vector<Eigen::Vector3f> unit_face_normals(const Mesh& mesh) {
  std::vector<Eigen::Vector3f> normals;
  normals.reserve(mesh.faces.size());
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3f& a = mesh.vertices[f[0]];
    const Eigen::Vector3f n = (mesh.vertices[f[1]] - a).cross(mesh.vertices[f[2]] - a);
    const float len = n.norm();
    normals.push_back(len > 0 ? Eigen::Vector3f(n / len) : Eigen::Vector3f::Zero());
  }
  return normals;
}

}  // namespace

ObjectModel load_object_model(const Dataset& dataset, int obj_id, std::size_t max_points) {
  ObjectModel m;
  m.obj_id = obj_id;
  const auto it = dataset.models.find(obj_id);
  if (it == dataset.models.end())
    throw DataError(dataset.root + "/models/models_info.json", "no object " + std::to_string(obj_id));
  m.info = it->second;
  m.mesh = read_ply(dataset.model_path(obj_id));
  if (surface_area(m.mesh) <= 0)
    throw DataError(dataset.model_path(obj_id), m.mesh.faces.empty() ? "the mesh has no faces (pose_app renders it)"
                                                                      : "the mesh is degenerate: its faces have no area");
  m.mesh_orientation = closed_surface_orientation(m.mesh);
  if (has_vertex_colours(m.mesh)) {
    m.face_colours.reserve(m.mesh.faces.size());
    for (const auto& f : m.mesh.faces) {
      int sum[3] = {0, 0, 0};
      for (int k = 0; k < 3; ++k)
        for (int ch = 0; ch < 3; ++ch) sum[ch] += m.mesh.colors[f[static_cast<std::size_t>(k)]][static_cast<std::size_t>(ch)];
      m.face_colours.push_back(Rgb{static_cast<std::uint8_t>((sum[0] + 1) / 3), static_cast<std::uint8_t>((sum[1] + 1) / 3),
                                   static_cast<std::uint8_t>((sum[2] + 1) / 3)});
    }
  }
  m.face_normals = unit_face_normals(m.mesh);
  const Mesh eval = read_ply(dataset.model_path(obj_id, true));
  const std::vector<Eigen::Vector3f>& v = eval.vertices.empty() ? m.mesh.vertices : eval.vertices;
  if (v.empty()) throw DataError(dataset.model_path(obj_id), "model has no vertices");
  const std::size_t step = std::max<std::size_t>(1, (v.size() + max_points - 1) / std::max<std::size_t>(1, max_points));
  std::vector<Eigen::Vector3f> points;
  for (std::size_t i = 0; i < v.size(); i += step) points.push_back(v[i]);
  m.surface = IcpModel(std::move(points));
  m.shape_symmetries = object_shape_symmetries(m.info, m.mesh);
  return m;
}

namespace {

/// Whether the silhouette also covers the pixels `margin` to the left, right, above and below pixel i.
bool inside_by(const Image<std::uint8_t>& mask, std::size_t i, int margin) {
  if (margin <= 0) return true;
  const auto W = static_cast<std::size_t>(mask.width), m = static_cast<std::size_t>(margin);
  const std::size_t x = i % W, y = i / W;
  if (x < m || y < m || x + m >= W || y + m >= static_cast<std::size_t>(mask.height)) return false;
  return mask.pixels[i - m] && mask.pixels[i + m] && mask.pixels[i - m * W] && mask.pixels[i + m * W];
}

/// The outline check of ScoreParams for silhouette pixel (x, y) with depth (`observed`, mm): counts it in
/// s.outline_known and s.outline_edge when it is an outline pixel whose probe is known.
void add_outline_pixel(const Frame& frame, const Rendering& r, int x, int y, float observed, float scale, float tol,
                       int probe_px, PoseScore& s) {
  const int W = r.mask.width, H = r.mask.height;
  static constexpr int dx[4] = {-1, 1, 0, 0}, dy[4] = {0, 0, -1, 1};
  int d = 0;
  for (; d < 4; ++d) {
    const int nx = x + dx[d], ny = y + dy[d];
    if (nx >= 0 && ny >= 0 && nx < W && ny < H && !r.mask.at(nx, ny)) break;
  }
  if (d == 4) return;  // inside the silhouette (or beside the image's border)
  const float rendered = r.depth.at(x, y);
  if (observed < rendered - tol) return;  // occluded here
  const int px = x + probe_px * dx[d], py = y + probe_px * dy[d];
  if (px < 0 || py < 0 || px >= W || py >= H || r.mask.at(px, py)) return;
  const std::uint16_t raw = frame.depth.at(px, py);
  if (raw == 0) return;
  const float beyond = static_cast<float>(raw) * scale;
  if (beyond < rendered - tol) return;  // something nearer beside the object: an occluder's edge
  ++s.outline_known;
  if (beyond > rendered + tol) ++s.outline_edge;
}

}  // namespace

bool uses_colour(const Frame& frame, const ObjectModel& model, const ScoreParams& params) {
  return params.color_weight > 0 && !model.face_colours.empty() && model.face_colours.size() == model.mesh.faces.size() &&
         !frame.rgb.pixels.empty() && frame.rgb.width == frame.depth.width && frame.rgb.height == frame.depth.height;
}

ColourChance colour_chance_for(const Frame& frame, const ObjectModel& model, const ScoreParams& params) {
  return uses_colour(frame, model, params) ? ColourChance(frame.rgb, params.color_match) : ColourChance();
}

PoseScore score_pose(const Frame& frame, const ObjectPrediction& prediction, const ObjectModel& model, const Pose& pose,
                     const ScoreParams& params, std::vector<Eigen::Vector3f>* support, const ColourChance* chance) {
  const bool use_color = uses_colour(frame, model, params);
  static const ColourChance no_chance;
  RenderOptions opt;
  opt.coordinates = false;
  opt.color = false;
  const bool check_normals = params.normal_tolerance_deg > 0 && frame.normals.pixels.size() == frame.depth.pixels.size() &&
                             model.face_normals.size() == model.mesh.faces.size();
  // The colour and the normal by face (ObjectModel::face_colours, face_normals), on the fast depth-only path.
  opt.face_ids = use_color || check_normals;
  opt.closed_orientation = model.mesh_orientation;
  // One buffer per thread, reused: stage three scores dozens of poses per object, each covering a small part of
  // the image, and only the silhouette's box is cleared and scanned.
  thread_local Rendering r;
  render_into(model.mesh, pose, frame.camera, opt, r);
  const auto tol = static_cast<float>(params.tolerance_mm);
  const auto scale = static_cast<float>(frame.camera.depth_scale);
  PoseScore s;
  if (r.covered.empty()) return s;
  const Eigen::Matrix3f R = pose.R.cast<float>();
  const Eigen::Vector3f t = pose.t.cast<float>();
  const bool check_coordinates = params.coordinate_tolerance_mm > 0;
  const auto tol2 = static_cast<float>(params.coordinate_tolerance_mm * params.coordinate_tolerance_mm);
  const auto unexplained = static_cast<float>(params.unexplained_weight);
  const auto cw = use_color ? static_cast<float>(params.color_weight) : 0.0f;
  const ColourChance& colour_chance = chance ? *chance : no_chance;
  const auto min_cos = static_cast<float>(std::cos(params.normal_tolerance_deg * 3.14159265358979323846 / 180.0));
  const auto W = static_cast<std::size_t>(r.mask.width);
  const bool check_outline = params.min_outline_support > 0;
  for (int y = r.covered.y0; y <= r.covered.y1; ++y) {
    const std::size_t row = static_cast<std::size_t>(y) * W, first = row + static_cast<std::size_t>(r.covered.x0),
                      last = row + static_cast<std::size_t>(r.covered.x1);
    for (std::size_t i = first; i <= last; ++i) {
      if (!r.mask.pixels[i] || frame.depth.pixels[i] == 0) continue;
      const float observed = static_cast<float>(frame.depth.pixels[i]) * scale;
      if (check_outline)
        add_outline_pixel(frame, r, static_cast<int>(i - row), y, observed, scale, tol, params.outline_probe_px, s);
      ++s.rendered;
      if (support && std::abs(frame.points.pixels[i].z() - r.depth.pixels[i]) <= tol)
        support->push_back(frame.points.pixels[i]);
      const float diff = observed - r.depth.pixels[i];
      if (std::abs(diff) <= tol) {
        float w = 1.0f;
        if (check_normals) {
          const Eigen::Vector3f& n = frame.normals.pixels[i];
          if (n.allFinite() && std::abs(n.dot(R * model.face_normals[r.face.pixels[i]])) < min_cos) continue;
        }
        if (check_coordinates) {
          w = unexplained;
          for (const Eigen::Vector3f& c : prediction.coordinates.pixels[i])
            if (c.allFinite() && (R * c + t - frame.points.pixels[i]).squaredNorm() <= tol2) w = 1.0f;
        }
        float support_i = prediction.probability.pixels[i];
        if (use_color) {
          const float c = colour_evidence(frame.rgb.pixels[i], model.face_colours[r.face.pixels[i]], colour_chance,
                                          params.color_match);
          support_i = (1.0f - cw) * support_i + cw * c;
        }
        s.evidence += w * support_i;
      }
      else if (diff > tol && inside_by(r.mask, i, params.edge_margin_px))
        s.evidence -= params.free_space_penalty;
      else
        ++s.occluded;
    }
  }
  return s;
}

std::optional<Pose> kabsch_of(const std::vector<Correspondence>& c) {
  std::vector<Eigen::Vector3d> a, b;
  a.reserve(c.size());
  b.reserve(c.size());
  for (const auto& x : c) {
    a.push_back(x.coordinate.cast<double>());
    b.push_back(x.point.cast<double>());
  }
  return kabsch(a, b);
}

std::optional<Hypothesis> refine_and_score(std::vector<Correspondence> pixels, const Frame& frame,
                                           const ObjectPrediction& prediction, const ObjectModel& model,
                                           const StageThreeParams& params, const ColourChance* chance) {
  std::vector<Eigen::Vector3f> scene;
  scene.reserve(pixels.size());
  for (const Correspondence& c : pixels) scene.push_back(c.point);
  const auto k = kabsch_of(pixels);
  if (!k) return std::nullopt;
  Hypothesis h;
  h.initial = *k;
  h.pose = icp(model.surface, scene, *k, params.icp).pose;
  h.score = score_pose(frame, prediction, model, h.pose, params.score, &h.support, chance);
  h.pixels = std::move(pixels);
  return h;
}

namespace {

/// At most `limit` of the points, evenly picked (all if limit is 0).
std::vector<Eigen::Vector3f> evenly_picked(const std::vector<Eigen::Vector3f>& pts, std::size_t limit) {
  if (limit == 0 || pts.size() <= limit) return pts;
  std::vector<Eigen::Vector3f> picked;
  const double step = static_cast<double>(pts.size()) / static_cast<double>(limit);
  for (std::size_t k = 0; k < limit; ++k) picked.push_back(pts[static_cast<std::size_t>(k * step)]);
  return picked;
}

/// h.pose refined by ICP on the scene points that support it (at most support_points), when that raises the
/// evidence.
void refine_on_support(Hypothesis& h, const Frame& frame, const ObjectPrediction& prediction, const ObjectModel& model,
                       const StageThreeParams& params, const ColourChance* chance) {
  const auto pts = evenly_picked(h.support, params.support_points);
  if (pts.size() < 3) return;
  const Pose refined = icp(model.surface, pts, h.pose, params.icp).pose;
  const PoseScore s = score_pose(frame, prediction, model, refined, params.score, nullptr, chance);
  if (s.evidence > h.score.evidence) {
    h.pose = refined;
    h.score = s;
  }
}

/// StageThreeParams::shape_copies: the best copy of each of the first hypotheses, when it has more evidence.
void add_shape_copies(std::vector<Hypothesis>& hyps, const Frame& frame, const ObjectPrediction& prediction,
                      const ObjectModel& model, const StageThreeParams& params, const ColourChance* chance) {
  const std::size_t n = std::min(params.shape_copies, hyps.size());
  if (model.shape_symmetries.empty()) return;
  std::vector<Eigen::Vector3f> support;  // one buffer for every copy's support, swapped with the best one's
  for (std::size_t k = 0; k < n; ++k) {
    Hypothesis copy;
    copy.score.evidence = hyps[k].score.evidence;
    bool better = false;
    for (const Pose& s : model.shape_symmetries) {
      const Pose turned = compose(hyps[k].pose, s);
      support.clear();
      const PoseScore score = score_pose(frame, prediction, model, turned, params.score, &support, chance);
      if (score.evidence > copy.score.evidence) {
        copy.pose = turned;
        copy.score = score;
        std::swap(copy.support, support);
        better = true;
      }
    }
    if (!better) continue;
    copy.initial = hyps[k].initial;
    copy.pixels = hyps[k].pixels;
    if (params.refine_on_support) refine_on_support(copy, frame, prediction, model, params, chance);
    hyps.push_back(std::move(copy));
  }
}

/// StageThreeParams::instances: after the answer `best`, the accepted hypotheses of most evidence that lie apart
/// from every answer (separate_instances).
void add_further_instances(const std::vector<Hypothesis>& hyps, const Hypothesis& best, const ObjectModel& model,
                           const StageThreeParams& params, PoseEstimate& est) {
  if (params.instances <= 1) return;
  std::vector<const Hypothesis*> order;
  for (const Hypothesis& h : hyps)
    if (&h != &best && h.score.accepted(params.score)) order.push_back(&h);
  std::stable_sort(order.begin(), order.end(),
                   [](const Hypothesis* a, const Hypothesis* b) { return a->score.evidence > b->score.evidence; });
  std::vector<Pose> answered{best.pose};
  for (const Hypothesis* h : order) {
    if (answered.size() >= params.instances) break;
    if (!std::all_of(answered.begin(), answered.end(), [&](const Pose& a) { return separate_instances(a, h->pose, model); }))
      continue;
    answered.push_back(h->pose);
    est.further.push_back({h->pose, h->score.score()});
  }
}

}  // namespace

bool separate_instances(const Pose& a, const Pose& b, const ObjectModel& model) {
  const Eigen::Vector3d centre = model.info.min + 0.5 * model.info.size;
  const double smallest = model.info.size.minCoeff();
  const double apart = smallest > 0 ? 0.5 * smallest : 0.25 * model.info.diameter;
  return (a.apply(centre) - b.apply(centre)).norm() >= apart;
}

void choose_pose(std::vector<Hypothesis> hyps, const Frame& frame, const ObjectPrediction& prediction,
                 const ObjectModel& model, const StageThreeParams& params, PoseEstimate& est,
                 const ColourChance* chance) {
  std::stable_sort(hyps.begin(), hyps.end(),
                   [](const Hypothesis& a, const Hypothesis& b) { return a.score.evidence > b.score.evidence; });
  if (params.refine_on_support)
    for (std::size_t k = 0; k < std::min(params.refine_top, hyps.size()); ++k)
      refine_on_support(hyps[k], frame, prediction, model, params, chance);
  add_shape_copies(hyps, frame, prediction, model, params, chance);
  // The most evidence among the hypotheses whose outline passes; without one, the most evidence (and no pose).
  const auto rank = [&](const Hypothesis& h) { return std::pair(h.score.outline_passes(params.score), h.score.evidence); };
  const Hypothesis* best = nullptr;
  for (const Hypothesis& h : hyps)
    if (!best || rank(h) > rank(*best)) best = &h;
  est.refined.clear();
  for (const Hypothesis& h : hyps) est.refined.emplace_back(h.pose, h.score);
  std::stable_sort(est.refined.begin(), est.refined.end(),
                   [](const auto& a, const auto& b) { return a.second.evidence > b.second.evidence; });
  if (!best) {
    est.reason = "no hypothesis (every pose-consistent pixel set was degenerate)";
  } else if (!best->score.accepted(params.score)) {
    char buf[240];
    if (!best->score.outline_passes(params.score))
      std::snprintf(buf, sizeof buf, "every one of %zu hypotheses has its outline inside a surface (the best: %.0f %% of %zu "
                    "known outline pixels on a depth edge; accepted from %.0f %%)", hyps.size(),
                    100 * best->score.outline_support(), best->score.outline_known, 100 * params.score.min_outline_support);
    else
      std::snprintf(buf, sizeof buf, "the best of %zu hypotheses explains too little of the depth (score %.3f over %zu seen "
                    "pixels; accepted from %.3f over %zu)", hyps.size(), best->score.score(), best->score.seen(),
                    params.score.min_score, params.score.min_seen_pixels);
    est.reason = buf;
    est.score = best->score.score();
  } else {
    est.pose = best->pose;
    est.score = best->score.score();
    est.pixels = best->pixels;
    add_further_instances(hyps, *best, model, params, est);
  }
}

}  // namespace pose
