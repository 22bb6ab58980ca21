// The forest: its file, dense prediction, and the quality of a prediction where the truth is known.

#include "pose/forest.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <mutex>
#include <random>
#include <stdexcept>
#include <thread>
#include <unordered_map>

#include <gmopt/graph/grid.hpp>

#include "data/file_bytes.hpp"
#include "learning/forest_features.hpp"
#include "pose/error.hpp"

namespace pose {
namespace {

using namespace detail;

// ---- File format.

constexpr char kMagic[8] = {'G', 'M', 'F', 'O', 'R', 'E', 'S', 'T'};
constexpr std::uint32_t kVersion = 3;  ///< 3: auto-context trees; 2: a role per tree; 1 is read as every tree "both"

class Writer {
 public:
  template <class T>
  void put(const T& v) {
    bytes.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  std::string bytes;
};

class Reader {
 public:
  Reader(const std::string& bytes, const std::string& path) : b_(bytes), path_(path) {}
  template <class T>
  T get(const char* what) {
    if (pos_ + sizeof(T) > b_.size()) throw DataError(path_, std::string("truncated: file ends in ") + what);
    T v;
    std::memcpy(&v, b_.data() + pos_, sizeof v);
    pos_ += sizeof v;
    return v;
  }
  float finite(const char* what) {
    const float v = get<float>(what);
    if (!std::isfinite(v)) throw DataError(path_, std::string("non-finite value in ") + what);
    return v;
  }
  std::size_t remaining() const { return b_.size() - pos_; }
  const std::string& path() const { return path_; }

 private:
  const std::string& b_;
  std::string path_;
  std::size_t pos_ = 0;
};

/// The leaves of the trees `walked` at pixel (x, y), into leaf[t]: three trees at a time in lockstep, unrolled, so
/// that their node loads and probes overlap instead of waiting on each other; the rest one by one. Needs colour.
template <bool kContext>
void lockstep_leaves(const std::vector<Forest::Tree>& trees, const std::vector<std::size_t>& walked, const FeatureImage& im,
                     int x, int y, float inv_d, std::vector<std::int32_t>& leaf) {
  std::size_t k = 0;
  for (; k + 3 <= walked.size(); k += 3) {
    std::int32_t k0 = 0, k1 = 0, k2 = 0;
    const Forest::Node* n0 = trees[walked[k]].nodes.data();
    const Forest::Node* n1 = trees[walked[k + 1]].nodes.data();
    const Forest::Node* n2 = trees[walked[k + 2]].nodes.data();
    for (;;) {
      const Forest::Node& a = n0[k0];
      const Forest::Node& b = n1[k1];
      const Forest::Node& c = n2[k2];
      const bool sa = a.kind != 2, sb = b.kind != 2, sc = c.kind != 2;
      if (!(sa || sb || sc)) break;
      if (sa) k0 = a.child + (response_fast<kContext>(a, im, x, y, inv_d) < a.threshold ? 0 : 1);
      if (sb) k1 = b.child + (response_fast<kContext>(b, im, x, y, inv_d) < b.threshold ? 0 : 1);
      if (sc) k2 = c.child + (response_fast<kContext>(c, im, x, y, inv_d) < c.threshold ? 0 : 1);
    }
    leaf[walked[k]] = n0[k0].child;
    leaf[walked[k + 1]] = n1[k1].child;
    leaf[walked[k + 2]] = n2[k2].child;
  }
  for (; k < walked.size(); ++k) leaf[walked[k]] = leaf_of(trees[walked[k]], im, x, y, inv_d);
}

}  // namespace
void Forest::save(const std::string& path) const {
  Writer w;
  w.bytes.append(kMagic, sizeof kMagic);
  w.put(kVersion);
  w.put(focal_length);
  w.put(colour_sigma);
  w.put(static_cast<std::uint32_t>(objects.size()));
  for (std::size_t o = 0; o < objects.size(); ++o) {
    w.put(static_cast<std::int32_t>(objects[o]));
    for (int k = 0; k < 3; ++k) w.put(box_min[o][k]);
    for (int k = 0; k < 3; ++k) w.put(box_size[o][k]);
  }
  w.put(static_cast<std::uint32_t>(trees.size()));
  for (const Tree& t : trees) {
    w.put(static_cast<std::uint32_t>(t.nodes.size()));
    w.put(static_cast<std::uint32_t>(t.distribution.size() / num_classes()));
    w.put(static_cast<std::uint8_t>(t.role));
    for (const Node& n : t.nodes) {
      w.put(n.kind);
      w.put(n.c1);
      w.put(n.c2);
      w.put(n.child);
      w.put(n.threshold);
      w.put(n.o1x);
      w.put(n.o1y);
      w.put(n.o2x);
      w.put(n.o2y);
    }
    for (float v : t.distribution) w.put(v);
    for (const auto& m : t.modes)
      for (int k = 0; k < 3; ++k) w.put(m[k]);
  }
  std::ofstream out(path, std::ios::binary);
  out.write(w.bytes.data(), static_cast<std::streamsize>(w.bytes.size()));
  if (!out) throw DataError(path, "cannot write");
}

Forest Forest::load(const std::string& path) {
  const std::string bytes = detail::read_file_bytes(path);
  if (bytes.size() < sizeof kMagic || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0)
    throw DataError(path, "not a forest file (no GMFOREST header)");
  Reader r(bytes, path);
  for (std::size_t i = 0; i < sizeof kMagic; ++i) r.get<char>("the header");
  const auto version = r.get<std::uint32_t>("the header");
  if (version < 1 || version > kVersion)
    throw DataError(path, "forest file version " + std::to_string(version) + ", this build reads 1 to 3");
  Forest f;
  if (version >= 2) {
    f.focal_length = r.finite("the focal length");
    if (f.focal_length != 0 && !(f.focal_length >= 1 && f.focal_length <= 1e5f))
      throw DataError(path, "focal length " + std::to_string(f.focal_length) + " px outside [1, 100000] (0: none)");
    f.colour_sigma = r.finite("the colour smoothing");
    if (f.colour_sigma < 0 || f.colour_sigma > 20) throw DataError(path, "colour smoothing outside [0, 20] pixels");
  }
  const auto n_obj = r.get<std::uint32_t>("the object count");
  if (n_obj == 0 || n_obj > 1000) throw DataError(path, "implausible object count " + std::to_string(n_obj));
  for (std::uint32_t o = 0; o < n_obj; ++o) {
    f.objects.push_back(r.get<std::int32_t>("the object list"));
    Eigen::Vector3f mn, sz;
    for (int k = 0; k < 3; ++k) mn[k] = r.finite("an object's box");
    for (int k = 0; k < 3; ++k) sz[k] = r.finite("an object's box");
    f.box_min.push_back(mn);
    f.box_size.push_back(sz);
  }
  const auto n_trees = r.get<std::uint32_t>("the tree count");
  if (n_trees == 0 || n_trees > 64) throw DataError(path, "implausible tree count " + std::to_string(n_trees));
  const std::size_t C = f.num_classes();
  for (std::uint32_t t = 0; t < n_trees; ++t) {
    Tree tree;
    const auto n_nodes = r.get<std::uint32_t>("a tree header");
    const auto n_leaves = r.get<std::uint32_t>("a tree header");
    const std::string where = "tree " + std::to_string(t);
    if (version >= 2) {
      const auto role = r.get<std::uint8_t>("a tree header");
      if (role > (version >= 3 ? 3 : 2)) throw DataError(path, where + ": unknown role " + std::to_string(role));
      tree.role = static_cast<Role>(role);
    }
    constexpr std::size_t kNodeBytes = 3 + 4 + 5 * 4;
    if (n_nodes == 0 || n_leaves == 0 || n_leaves > n_nodes ||
        static_cast<double>(n_nodes) * kNodeBytes + static_cast<double>(n_leaves) * 4.0 * (C + 3 * (C - 1)) >
            static_cast<double>(r.remaining()))
      throw DataError(path, where + ": " + std::to_string(n_nodes) + " nodes and " + std::to_string(n_leaves) +
                                " leaves do not fit in the file (truncated?)");
    std::vector<std::uint8_t> leaf_seen(n_leaves, 0);
    for (std::uint32_t k = 0; k < n_nodes; ++k) {
      Node n;
      n.kind = r.get<std::uint8_t>("a node");
      n.c1 = r.get<std::uint8_t>("a node");
      n.c2 = r.get<std::uint8_t>("a node");
      n.child = r.get<std::int32_t>("a node");
      n.threshold = r.finite("a node");
      n.o1x = r.finite("a node");
      n.o1y = r.finite("a node");
      n.o2x = r.finite("a node");
      n.o2y = r.finite("a node");
      const std::string node = where + ", node " + std::to_string(k);
      if (n.kind > 3) throw DataError(path, node + ": unknown kind " + std::to_string(n.kind));
      if (n.kind == 3) {
        if (tree.role != Role::context) throw DataError(path, node + ": a context feature outside an auto-context tree");
        if (n.c1 >= C || n.c2 != 0) throw DataError(path, node + ": context class out of range");
      } else if (n.c1 > 2 || n.c2 > 2) {
        throw DataError(path, node + ": colour channel out of range");
      }
      for (float o : {n.o1x, n.o1y, n.o2x, n.o2y})
        if (std::abs(o) > kMaxOffset) throw DataError(path, node + ": probe offset " + std::to_string(o) + " out of range");
      if (n.kind == 2) {
        if (n.child < 0 || static_cast<std::uint32_t>(n.child) >= n_leaves || leaf_seen[static_cast<std::size_t>(n.child)]++)
          throw DataError(path, node + ": leaf index " + std::to_string(n.child) + " out of range or repeated");
      } else if (n.child <= static_cast<std::int32_t>(k) || static_cast<std::uint32_t>(n.child) + 1 >= n_nodes) {
        // Children after their parent: traversal always ends.
        throw DataError(path, node + ": child " + std::to_string(n.child) + " is not after the node inside the tree");
      }
      tree.nodes.push_back(n);
    }
    for (std::size_t k = 0; k < static_cast<std::size_t>(n_leaves) * C; ++k) {
      const float v = r.finite("a leaf distribution");
      if (v < 0 || v > 1) throw DataError(path, where + ": leaf probability outside [0, 1]");
      tree.distribution.push_back(v);
    }
    for (std::size_t k = 0; k < static_cast<std::size_t>(n_leaves) * (C - 1); ++k) {
      Eigen::Vector3f m;
      for (int a = 0; a < 3; ++a) m[a] = r.get<float>("a leaf mode");  // NaN: no mode
      if (!m.allFinite() && !m.array().isNaN().all()) throw DataError(path, where + ": a leaf mode is neither finite nor empty");
      tree.modes.push_back(m);
    }
    f.trees.push_back(std::move(tree));
  }
  if (r.remaining() != 0) throw DataError(path, std::to_string(r.remaining()) + " bytes after the last tree");
  const auto any = [&](auto&& pred) { return std::any_of(f.trees.begin(), f.trees.end(), pred); };
  const bool first_layer = any([](const Tree& t) { return t.first_layer(); });
  const bool context = any([](const Tree& t) { return t.role == Role::context; });
  if (!(first_layer || context) || !any([](const Tree& t) { return t.gives_coordinates(); }))
    throw DataError(path, "no tree gives probabilities, or none gives coordinates");
  if (context && !first_layer) throw DataError(path, "auto-context trees without the probability trees they read");
  return f;
}

bool Forest::reads_colour() const {
  for (const Tree& t : trees)
    for (const Node& n : t.nodes)
      if (n.kind == 0) return true;
  return false;
}

void ForestPredictor::predict_into(const Frame& frame, const std::vector<int>& obj_ids, std::vector<ObjectPrediction>& out) {
  if (frame.rgb.pixels.empty() && !told_no_colour_ && forest_.reads_colour()) {
    told_no_colour_ = true;
    std::cerr << "note: frame " << frame.scene_id << "/" << frame.im_id
              << " has no colour image: the forest's colour features read 0 there, so its object "
                 "probabilities say little on such frames\n";
  }
  forest_.predict(frame, obj_ids, out, threads_, consensus_mm_);
}

std::size_t Forest::coordinate_tree_count() const {
  return static_cast<std::size_t>(std::count_if(trees.begin(), trees.end(), [](const Tree& t) { return t.gives_coordinates(); }));
}

Candidates consensus_candidates(const Eigen::Vector3f* modes, std::size_t n, float radius_mm) {
  constexpr int kNone = -1, kTaken = -2;
  thread_local std::vector<int> votes;
  votes.assign(n, kNone);
  const float r2 = radius_mm * radius_mm;
  for (std::size_t j = 0; j < n; ++j) {
    if (!modes[j].allFinite()) continue;
    votes[j] = 0;
    for (std::size_t q = 0; q < n; ++q)
      if (q != j && modes[q].allFinite() && (modes[q] - modes[j]).squaredNorm() < r2) ++votes[j];
  }
  Candidates c;
  for (auto& slot : c) {
    std::ptrdiff_t best = -1;
    for (std::size_t j = 0; j < n; ++j)
      if (votes[j] >= 0 && (best < 0 || votes[j] > votes[static_cast<std::size_t>(best)])) best = static_cast<std::ptrdiff_t>(j);
    if (best < 0) {
      slot = Eigen::Vector3f::Constant(kNaN);
      continue;
    }
    slot = modes[best];
    votes[static_cast<std::size_t>(best)] = kTaken;
  }
  return c;
}

void Forest::predict(const Frame& frame, const std::vector<int>& obj_ids, std::vector<ObjectPrediction>& out, int threads,
                     float candidate_consensus_mm) const {
  const int W = frame.depth.width, H = frame.depth.height;
  std::vector<std::size_t> which;
  for (int id : obj_ids) {
    const auto it = std::find(objects.begin(), objects.end(), id);
    if (it == objects.end()) throw std::invalid_argument("the forest was not trained for object " + std::to_string(id));
    which.push_back(static_cast<std::size_t>(it - objects.begin()));
  }
  out.resize(obj_ids.size());
  for (std::size_t k = 0; k < out.size(); ++k) {
    out[k].obj_id = obj_ids[k];
    out[k].probability.width = out[k].coordinates.width = W;
    out[k].probability.height = out[k].coordinates.height = H;
    out[k].probability.pixels.resize(static_cast<std::size_t>(W) * H);  // no fill: the loop writes every pixel
    out[k].coordinates.pixels.resize(static_cast<std::size_t>(W) * H);
  }
  Candidates none;
  none.fill(Eigen::Vector3f::Constant(kNaN));
  // The colour as the trees were trained to read it: blurred over the same length on the surface as in training.
  thread_local RgbImage smoothed;
  const RgbImage* rgb = &frame.rgb;
  const float focal_ratio = focal_length > 0 ? static_cast<float>(frame.camera.fx) / focal_length : 1.0f;
  if (colour_sigma > 0 && !frame.rgb.pixels.empty()) {
    smooth_colour(frame.rgb, colour_sigma * focal_ratio, smoothed);
    rgb = &smoothed;
  }
  FeatureImage im{W, H, frame.depth.pixels.data(), rgb->pixels.empty() ? nullptr : rgb->pixels.data(),
                  static_cast<float>(frame.camera.depth_scale)};
  const std::size_t C = num_classes(), O = objects.size();
  // Offsets are pixel x metres at the training camera's focal length: 1000 / depth_mm, times f / f_train.
  const float offset_scale = 1000.0f * focal_ratio;
  std::vector<std::size_t> prob_trees, coord_trees, context_trees;
  for (std::size_t t = 0; t < trees.size(); ++t) {
    if (trees[t].first_layer()) prob_trees.push_back(t);
    if (trees[t].role == Role::context) context_trees.push_back(t);
    if (trees[t].gives_coordinates()) coord_trees.push_back(t);
  }
  // Without consensus, the first kCandidates coordinate trees give the candidates, one each.
  const bool consensus = candidate_consensus_mm > 0 && coord_trees.size() > static_cast<std::size_t>(kCandidates);
  if (!consensus && coord_trees.size() > static_cast<std::size_t>(kCandidates)) coord_trees.resize(kCandidates);
  // Auto-context: the first layer's class probabilities, which the second layer's trees read and whose p_c they give.
  const bool auto_context = !context_trees.empty();
  thread_local std::vector<std::uint8_t> layer_one;
  if (auto_context) {
    context_map(*this, prob_trees, im, offset_scale, layer_one, threads);
    im.context = layer_one.data();
    im.classes = static_cast<int>(C);
  }
  const std::vector<std::size_t>& final_prob = auto_context ? context_trees : prob_trees;
  std::vector<std::size_t> walked = final_prob;  // each tree whose leaf is used, once
  for (std::size_t t : coord_trees)
    if (std::find(walked.begin(), walked.end(), t) == walked.end()) walked.push_back(t);
  auto rows = [&](int y0, int y1) {
    std::vector<double> prod(C);
    std::vector<std::int32_t> leaf(trees.size());
    std::vector<Eigen::Vector3f> modes(coord_trees.size());
    for (int y = y0; y < y1; ++y)
      for (int x = 0; x < W; ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * W + x;
        const std::uint16_t d = frame.depth.pixels[i];
        if (d == 0) {
          for (auto& o : out) {
            o.probability.pixels[i] = 0.0f;
            o.coordinates.pixels[i] = none;
          }
          continue;
        }
        const float inv_d = offset_scale / (static_cast<float>(d) * im.depth_scale);
        if (im.rgb) {
          if (auto_context)
            lockstep_leaves<true>(trees, walked, im, x, y, inv_d, leaf);
          else
            lockstep_leaves<false>(trees, walked, im, x, y, inv_d, leaf);
        } else {
          for (std::size_t t : walked) leaf[t] = leaf_of(trees[t], im, x, y, inv_d);
        }
        const double z = leaf_product(*this, final_prob, leaf.data(), prod);
        for (std::size_t k = 0; k < which.size(); ++k) {
          const std::size_t o = which[k];
          out[k].probability.pixels[i] = z > 0 ? static_cast<float>(prod[o + 1] / z) : 0.0f;
          Candidates& c = out[k].coordinates.pixels[i];
          if (consensus) {
            for (std::size_t j = 0; j < coord_trees.size(); ++j)
              modes[j] = trees[coord_trees[j]].modes[static_cast<std::size_t>(leaf[coord_trees[j]]) * O + o];
            c = consensus_candidates(modes.data(), coord_trees.size(), candidate_consensus_mm);
            continue;
          }
          for (std::size_t k = 0; k < coord_trees.size(); ++k)
            c[k] = trees[coord_trees[k]].modes[static_cast<std::size_t>(leaf[coord_trees[k]]) * O + o];
          for (std::size_t k = coord_trees.size(); k < static_cast<std::size_t>(kCandidates); ++k) c[k] = none[k];
        }
      }
  };
  const int n = std::min(thread_count(threads), std::max(1, H));
  if (n == 1) {
    rows(0, H);
  } else {
    std::vector<std::thread> pool;
    for (int k = 0; k < n; ++k) pool.emplace_back(rows, H * k / n, H * (k + 1) / n);
    for (auto& t : pool) t.join();
  }
}

PredictionQuality prediction_quality(const ObjectPrediction& p, const Image<std::uint8_t>& visible,
                                     const Image<Eigen::Vector3f>& truth, float inlier_mm, const Symmetries* symmetries,
                                     const Image<std::uint8_t>* other_objects) {
  PredictionQuality q;
  const int w = p.probability.width, h = p.probability.height;
  if (visible.pixels.size() != p.probability.pixels.size() || truth.pixels.size() != p.probability.pixels.size() ||
      p.coordinates.pixels.size() != p.probability.pixels.size() ||
      (other_objects && other_objects->pixels.size() != p.probability.pixels.size()))
    throw std::invalid_argument("prediction_quality: the prediction, the masks and the true coordinates differ in size");
  std::vector<std::uint8_t> is_true(p.probability.pixels.size(), 0);  // a candidate within 5 mm
  for (std::size_t i = 0; i < p.probability.pixels.size(); ++i) {
    const bool on = p.probability.pixels[i] > 0.5f, vis = visible.pixels[i] != 0;
    q.predicted += on;
    q.visible += vis;
    q.true_positive += on && vis;
    if (!vis) {
      q.on_other_object += on && other_objects && other_objects->pixels[i];
      continue;
    }
    float nearest = std::numeric_limits<float>::infinity(), nearest_image = nearest;
    for (const auto& c : p.coordinates.pixels[i]) {
      if (!c.allFinite()) continue;
      const float d = (c - truth.pixels[i]).norm();
      nearest = std::min(nearest, d);
      nearest_image = std::min(nearest_image, symmetries ? static_cast<float>(symmetric_distance(*symmetries, c.cast<double>(),
                                                                                                   truth.pixels[i].cast<double>()))
                                                         : d);
    }
    q.with_inlier += nearest <= inlier_mm;
    is_true[i] = nearest <= 5.0f;
    q.with_true += is_true[i];
    q.with_true_image += nearest_image <= 5.0f;
  }
  // 8-connected patches of the 5 mm inliers, by flood fill.
  std::vector<std::uint8_t> seen(is_true.size(), 0);
  std::vector<std::size_t> stack;
  for (std::size_t start = 0; start < is_true.size(); ++start) {
    if (!is_true[start] || seen[start]) continue;
    ++q.true_patches;
    seen[start] = 1;
    stack.assign(1, start);
    while (!stack.empty()) {
      const std::size_t i = stack.back();
      stack.pop_back();
      const int x = static_cast<int>(i % static_cast<std::size_t>(w)), y = static_cast<int>(i / static_cast<std::size_t>(w));
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int nx = x + dx, ny = y + dy;
          if (nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
          const std::size_t k = static_cast<std::size_t>(ny) * static_cast<std::size_t>(w) + static_cast<std::size_t>(nx);
          if (is_true[k] && !seen[k]) {
            seen[k] = 1;
            stack.push_back(k);
          }
        }
    }
  }
  // Stage one's nodes (2 x 2 pixels, as crf.hpp builds them) holding a 5 mm inlier, and their ring partners that do.
  const int nw = w / 2, nh = h / 2;
  std::vector<std::uint8_t> node(static_cast<std::size_t>(nw) * static_cast<std::size_t>(nh), 0);
  for (int y = 0; y < 2 * nh; ++y)
    for (int x = 0; x < 2 * nw; ++x)
      if (is_true[static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x)])
        node[static_cast<std::size_t>(y / 2) * static_cast<std::size_t>(nw) + static_cast<std::size_t>(x / 2)] = 1;
  static const gmopt::Stencil ring = gmopt::Stencil::nearest_ring(8, 48);
  for (int y = 0; y < nh; ++y)
    for (int x = 0; x < nw; ++x) {
      if (!node[static_cast<std::size_t>(y) * static_cast<std::size_t>(nw) + static_cast<std::size_t>(x)]) continue;
      ++q.true_nodes;
      for (const gmopt::GridOffset& o : ring.forward_offsets()) {  // each pair once, counted for both nodes
        const int nx = x + o.dx, ny = y + o.dy;
        if (nx >= 0 && nx < nw && ny < nh && node[static_cast<std::size_t>(ny) * static_cast<std::size_t>(nw) + static_cast<std::size_t>(nx)])
          q.ring_partners += 2;
      }
    }
  return q;
}

}  // namespace pose
