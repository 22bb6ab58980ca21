#include "pose/predictor.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include "pose/error.hpp"
#include "pose/render.hpp"
#include "pose/synth.hpp"
#include "data/file_bytes.hpp"

namespace pose {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

Candidates no_candidates() {
  Candidates c;
  c.fill(Eigen::Vector3f::Constant(kNaN));
  return c;
}

/// Index of the ground-truth instance of obj_id in the frame (the first if there are several), or -1.
int instance_of(const SceneFrame& sf, int obj_id) {
  for (std::size_t k = 0; k < sf.gt.size(); ++k)
    if (sf.gt[k].obj_id == obj_id) return static_cast<int>(k);
  return -1;
}

}  // namespace

OraclePredictor::OraclePredictor(const Dataset& dataset, OracleParams params) : dataset_(&dataset), params_(params) {
  set_inlier_ratio(params_.inlier_ratio);
  if (params_.patch_pixels < 1) throw DataError("oracle", "patch size must be at least one pixel");
}

void OraclePredictor::set_inlier_ratio(double inlier_ratio) {
  if (!(inlier_ratio >= 0 && inlier_ratio <= 1)) throw DataError("oracle", "the inlier ratio must lie in [0, 1]");
  params_.inlier_ratio = inlier_ratio;
}

OraclePredictor::Truth OraclePredictor::truth(const Frame& frame, int obj_id) {
  Truth t;
  t.mask = filled_image<std::uint8_t>(frame.depth.width, frame.depth.height, 0);
  t.coordinates = filled_image<Eigen::Vector3f>(frame.depth.width, frame.depth.height, Eigen::Vector3f::Zero());
  auto sit = scenes_.find(frame.scene_id);
  if (sit == scenes_.end()) sit = scenes_.emplace(frame.scene_id, load_scene(*dataset_, frame.scene_id)).first;
  const auto fit = sit->second.frames.find(frame.im_id);
  if (fit == sit->second.frames.end()) return t;
  const int k = instance_of(fit->second, obj_id);
  if (k < 0) return t;  // the object is not in the image
  const auto info = dataset_->models.find(obj_id);
  if (info == dataset_->models.end()) throw DataError(dataset_->root, "no model for object " + std::to_string(obj_id));
  const std::string coords = dataset_->scene_dir(frame.scene_id) + "/coords/" + pad6(frame.im_id) + "_" + pad6(k) + ".png";
  if (std::filesystem::exists(coords)) {
    t.coordinates = read_coords_png(coords, info->second.min, &t.mask);
    if (t.mask.width != frame.depth.width || t.mask.height != frame.depth.height)
      throw DataError(coords, "size differs from the frame's");
  } else {
    // A real frame: render the ground-truth pose; visible where the sensor sees the rendered surface (within 15 mm).
    auto mit = meshes_.find(obj_id);
    if (mit == meshes_.end()) mit = meshes_.emplace(obj_id, read_ply(dataset_->model_path(obj_id))).first;
    RenderOptions opt;
    opt.color = false;
    const Rendering r = render(mit->second, fit->second.gt[static_cast<std::size_t>(k)].pose, frame.camera, opt);
    for (std::size_t i = 0; i < r.mask.pixels.size(); ++i) {
      const float z = static_cast<float>(frame.depth.pixels[i] * frame.camera.depth_scale);
      if (r.mask.pixels[i] && frame.depth.pixels[i] != 0 && std::abs(z - r.depth.pixels[i]) < 15.0f) {
        t.mask.pixels[i] = 1;
        t.coordinates.pixels[i] = r.coordinates.pixels[i];
      }
    }
  }
  for (std::size_t i = 0; i < t.mask.pixels.size(); ++i)
    if (frame.depth.pixels[i] == 0) t.mask.pixels[i] = 0;
  return t;
}

void OraclePredictor::predict_into(const Frame& frame, const std::vector<int>& obj_ids, std::vector<ObjectPrediction>& out) {
  out.clear();
  const int w = frame.depth.width, h = frame.depth.height;
  for (int obj_id : obj_ids) {
    auto sit = surface_.find(obj_id);
    if (sit == surface_.end()) sit = surface_.emplace(obj_id, read_ply(dataset_->model_path(obj_id, true)).vertices).first;
    const std::vector<Eigen::Vector3f>& surface = sit->second;
    if (surface.empty()) throw DataError(dataset_->model_path(obj_id, true), "model has no vertices");
    const Truth t = truth(frame, obj_id);

    std::seed_seq seq{params_.seed, static_cast<unsigned>(frame.scene_id), static_cast<unsigned>(frame.im_id),
                      static_cast<unsigned>(obj_id)};
    std::mt19937 rng(seq);
    std::uniform_int_distribution<std::size_t> any_vertex(0, surface.size() - 1);
    std::uniform_int_distribution<int> any_slot(0, kCandidates - 1);
    std::normal_distribution<float> p_on(0.7f, 0.15f), p_off(0.1f, 0.1f), noise(0.0f, static_cast<float>(params_.inlier_noise_mm));

    // Inlier pixels: discs around random visible pixels until the share is reached.
    std::vector<std::size_t> visible;
    for (std::size_t i = 0; i < t.mask.pixels.size(); ++i)
      if (t.mask.pixels[i]) visible.push_back(i);
    std::vector<std::uint8_t> inlier(t.mask.pixels.size(), 0);
    auto remaining = static_cast<std::size_t>(std::llround(params_.inlier_ratio * static_cast<double>(visible.size())));
    std::shuffle(visible.begin(), visible.end(), rng);
    for (std::size_t s = 0; s < visible.size() && remaining > 0; ++s) {
      const std::size_t centre = visible[s];
      if (inlier[centre]) continue;
      const std::size_t area = std::min<std::size_t>(remaining, static_cast<std::size_t>(params_.patch_pixels));
      const int r = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(area) / M_PI)));
      const int cx = static_cast<int>(centre % static_cast<std::size_t>(w)), cy = static_cast<int>(centre / static_cast<std::size_t>(w));
      // Fill the disc ring by ring outwards until it holds `area` pixels, so that a partial patch stays compact; the
      // two rings beyond the disc's radius make up for pixels that are not visible or already taken. The count is
      // the disc's own: counting only the total still to place would grow every disc to its radius + 2 rings.
      std::size_t taken = 0;
      for (int rr = 0; rr <= r + 2 && taken < area; ++rr)
        for (int y = std::max(0, cy - rr); y <= std::min(h - 1, cy + rr) && taken < area; ++y)
          for (int x = std::max(0, cx - rr); x <= std::min(w - 1, cx + rr) && taken < area; ++x) {
            const int d2 = (x - cx) * (x - cx) + (y - cy) * (y - cy);
            const int inner = rr > 0 ? (rr - 1) * (rr - 1) : -1;
            if (d2 > rr * rr || d2 <= inner) continue;
            const std::size_t i = static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x);
            if (t.mask.pixels[i] && !inlier[i]) {
              inlier[i] = 1;
              ++taken;
            }
          }
      remaining -= taken;
    }

    const auto min2 = static_cast<float>(params_.min_wrong_mm * params_.min_wrong_mm);
    ObjectPrediction p;
    p.obj_id = obj_id;
    p.probability = filled_image<float>(w, h, 0.0f);
    p.coordinates = filled_image<Candidates>(w, h, no_candidates());
    for (std::size_t i = 0; i < p.probability.pixels.size(); ++i) {
      if (frame.depth.pixels[i] == 0) continue;
      const float prob = t.mask.pixels[i] ? p_on(rng) : p_off(rng);
      p.probability.pixels[i] = std::clamp(prob, 0.0f, 1.0f);
      Candidates& c = p.coordinates.pixels[i];
      for (auto& v : c) v = surface[any_vertex(rng)];
      if (params_.min_wrong_mm > 0 && t.mask.pixels[i]) {
        // The variant without chance near-inliers: redraw what lies too close to the truth (a few per cent).
        for (auto& v : c)
          for (int tries = 0; tries < 1000 && (v - t.coordinates.pixels[i]).squaredNorm() < min2; ++tries)
            v = surface[any_vertex(rng)];
      }
      if (inlier[i]) {
        Eigen::Vector3f e(noise(rng), noise(rng), noise(rng));
        if (e.norm() > 4.9f) e *= 4.9f / e.norm();  // within 5 mm, the oracle's definition of an inlier
        c[static_cast<std::size_t>(any_slot(rng))] = t.coordinates.pixels[i] + e;
      }
    }
    out.push_back(std::move(p));
  }
}

std::string prediction_path(const std::string& dir, int scene_id, int im_id, int obj_id) {
  return dir + "/" + pad6(scene_id) + "_" + pad6(im_id) + "_" + pad6(obj_id) + ".pred";
}

namespace {
constexpr char kMagic[8] = {'P', 'O', 'S', 'E', 'P', 'R', 'E', 'D'};
constexpr std::uint32_t kVersion = 1;

template <class T>
void put(std::string& s, const T& v) {
  s.append(reinterpret_cast<const char*>(&v), sizeof v);
}
}  // namespace

void write_prediction_file(const std::string& path, const ObjectPrediction& p) {
  std::string s(kMagic, sizeof kMagic);
  put(s, kVersion);
  put(s, static_cast<std::uint32_t>(p.probability.width));
  put(s, static_cast<std::uint32_t>(p.probability.height));
  put(s, static_cast<std::uint32_t>(kCandidates));
  s.append(reinterpret_cast<const char*>(p.probability.pixels.data()), p.probability.pixels.size() * sizeof(float));
  for (const Candidates& c : p.coordinates.pixels)
    for (const auto& v : c) s.append(reinterpret_cast<const char*>(v.data()), 3 * sizeof(float));
  std::ofstream out(path, std::ios::binary);
  out.write(s.data(), static_cast<std::streamsize>(s.size()));
  if (!out) throw DataError(path, "cannot write");
}

ObjectPrediction read_prediction_file(const std::string& path, int obj_id) {
  const std::string bytes = detail::read_file_bytes(path);
  constexpr std::size_t header = sizeof kMagic + 4 * sizeof(std::uint32_t);
  if (bytes.size() < header || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0)
    throw DataError(path, "not a prediction file (no POSEPRED header)");
  std::uint32_t fields[4];
  std::memcpy(fields, bytes.data() + sizeof kMagic, sizeof fields);
  if (fields[0] != kVersion) throw DataError(path, "prediction file version " + std::to_string(fields[0]) + ", expected 1");
  if (fields[3] != kCandidates) throw DataError(path, "expected 3 candidates per pixel, the file has " + std::to_string(fields[3]));
  if (fields[1] == 0 || fields[2] == 0 || fields[1] > 16384 || fields[2] > 16384)
    throw DataError(path, "implausible image size " + std::to_string(fields[1]) + " x " + std::to_string(fields[2]));
  const std::size_t n = static_cast<std::size_t>(fields[1]) * fields[2];
  const std::size_t expected = header + n * sizeof(float) * (1 + 9);
  if (bytes.size() != expected)
    throw DataError(path, "file has " + std::to_string(bytes.size()) + " bytes, a " + std::to_string(fields[1]) + " x " +
                              std::to_string(fields[2]) + " prediction needs " + std::to_string(expected) + " (truncated?)");
  ObjectPrediction p;
  p.obj_id = obj_id;
  p.probability = filled_image<float>(static_cast<int>(fields[1]), static_cast<int>(fields[2]), 0.0f);
  p.coordinates = filled_image<Candidates>(p.probability.width, p.probability.height, no_candidates());
  std::memcpy(p.probability.pixels.data(), bytes.data() + header, n * sizeof(float));
  for (std::size_t i = 0; i < n; ++i)
    if (!(p.probability.pixels[i] >= 0.0f && p.probability.pixels[i] <= 1.0f))
      throw DataError(path, "probability at pixel " + std::to_string(i) + " is outside [0, 1]");
  const char* c = bytes.data() + header + n * sizeof(float);
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < kCandidates; ++k, c += 3 * sizeof(float))
      std::memcpy(p.coordinates.pixels[i][static_cast<std::size_t>(k)].data(), c, 3 * sizeof(float));
  return p;
}

void FilePredictor::predict_into(const Frame& frame, const std::vector<int>& obj_ids, std::vector<ObjectPrediction>& out) {
  out.clear();
  for (int obj_id : obj_ids) {
    const std::string path = prediction_path(dir_, frame.scene_id, frame.im_id, obj_id);
    ObjectPrediction p = read_prediction_file(path, obj_id);
    if (p.probability.width != frame.depth.width || p.probability.height != frame.depth.height)
      throw DataError(path, "prediction is " + std::to_string(p.probability.width) + " x " +
                                std::to_string(p.probability.height) + ", the frame " + std::to_string(frame.depth.width) +
                                " x " + std::to_string(frame.depth.height));
    out.push_back(std::move(p));
  }
}

}  // namespace pose
