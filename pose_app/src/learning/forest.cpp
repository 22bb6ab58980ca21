#include "pose/forest.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <random>
#include <thread>
#include <unordered_map>

#include <gmopt/graph/grid.hpp>

#include "pose/error.hpp"
#include "pose/synth.hpp"
#include "data/file_bytes.hpp"

namespace pose {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
static_assert(sizeof(Rgb) == 3, "response_both reads a pixel's channels as three bytes");
constexpr float kFarMm = 10000.0f;  ///< what a depth probe reads outside the image or where depth is missing
/// Largest probe offset a file may hold (pixel x metres): x 1000 / depth_mm keeps probe positions far inside int.
constexpr float kMaxOffset = 1000.0f;

int thread_count(int requested) {
  if (requested > 0) return requested;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw ? static_cast<int>(hw) : 1;
}

/// The images a feature reads: raw depth (mm) and colour, both W x H.
struct FeatureImage {
  int width = 0, height = 0;
  const std::uint16_t* depth = nullptr;
  const Rgb* rgb = nullptr;  ///< may be null (no colour): colour probes read 0
  float depth_scale = 1;

  float depth_at(int x, int y) const {
    if (x < 0 || y < 0 || x >= width || y >= height) return kFarMm;
    const std::uint16_t d = depth[static_cast<std::size_t>(y) * width + x];
    return d ? static_cast<float>(d) * depth_scale : kFarMm;
  }
  float colour_at(int x, int y, int c) const {
    if (!rgb || x < 0 || y < 0 || x >= width || y >= height) return 0.0f;
    const Rgb& p = rgb[static_cast<std::size_t>(y) * width + x];
    return static_cast<float>(c == 0 ? p.r : c == 1 ? p.g : p.b);
  }
};

/// Rounds half away from zero, inline (std::lround is a library call on the per-pixel path).
inline int round_offset(float v) { return static_cast<int>(v + std::copysign(0.5f, v)); }

/// The feature response of a split node at pixel (x, y); inv_d = 1 / depth in metres.
inline float response(const Forest::Node& n, const FeatureImage& im, int x, int y, float inv_d) {
  const int x1 = x + round_offset(n.o1x * inv_d), y1 = y + round_offset(n.o1y * inv_d);
  const int x2 = x + round_offset(n.o2x * inv_d), y2 = y + round_offset(n.o2y * inv_d);
  if (n.kind == 1) return im.depth_at(x1, y1) - im.depth_at(x2, y2);
  return im.colour_at(x1, y1, n.c1) - im.colour_at(x2, y2, n.c2);
}

/// The same response without a branch on the feature kind (half the nodes are each kind, so that branch is a coin
/// toss for the predictor): both differences are read, one is kept. Requires a colour image.
inline float response_both(const Forest::Node& n, const FeatureImage& im, int x, int y, float inv_d) {
  const int x1 = x + round_offset(n.o1x * inv_d), y1 = y + round_offset(n.o1y * inv_d);
  const int x2 = x + round_offset(n.o2x * inv_d), y2 = y + round_offset(n.o2y * inv_d);
  const bool in1 = static_cast<unsigned>(x1) < static_cast<unsigned>(im.width) && static_cast<unsigned>(y1) < static_cast<unsigned>(im.height);
  const bool in2 = static_cast<unsigned>(x2) < static_cast<unsigned>(im.width) && static_cast<unsigned>(y2) < static_cast<unsigned>(im.height);
  const std::size_t i1 = in1 ? static_cast<std::size_t>(y1) * static_cast<std::size_t>(im.width) + static_cast<std::size_t>(x1) : 0;
  const std::size_t i2 = in2 ? static_cast<std::size_t>(y2) * static_cast<std::size_t>(im.width) + static_cast<std::size_t>(x2) : 0;
  const std::uint16_t r1 = im.depth[i1], r2 = im.depth[i2];
  const float d1 = in1 && r1 ? static_cast<float>(r1) * im.depth_scale : kFarMm;
  const float d2 = in2 && r2 ? static_cast<float>(r2) * im.depth_scale : kFarMm;
  const auto* p1 = reinterpret_cast<const std::uint8_t*>(&im.rgb[i1]);
  const auto* p2 = reinterpret_cast<const std::uint8_t*>(&im.rgb[i2]);
  const float c1 = in1 ? static_cast<float>(p1[n.c1]) : 0.0f, c2 = in2 ? static_cast<float>(p2[n.c2]) : 0.0f;
  return n.kind == 1 ? d1 - d2 : c1 - c2;
}

/// The leaf a pixel reaches in a tree.
inline std::int32_t leaf_of(const Forest::Tree& t, const FeatureImage& im, int x, int y, float inv_d) {
  std::int32_t k = 0;
  for (;;) {
    const Forest::Node& n = t.nodes[static_cast<std::size_t>(k)];
    if (n.kind == 2) return n.child;
    k = n.child + (response(n, im, x, y, inv_d) < n.threshold ? 0 : 1);
  }
}

// ---- Training.

struct TrainImage {
  DepthImage depth;
  RgbImage rgb;
  float depth_scale = 1;
  FeatureImage view() const {
    return FeatureImage{depth.width, depth.height, depth.pixels.data(), rgb.pixels.empty() ? nullptr : rgb.pixels.data(),
                        depth_scale};
  }
};

struct Sample {
  std::uint32_t image = 0;
  std::uint16_t x = 0, y = 0;
  std::uint32_t label = 0;  ///< 0 background, else 1 + object index x cells^3 + cell
  std::uint16_t cls = 0;    ///< 0 background, else 1 + object index
  Eigen::Vector3f coord = Eigen::Vector3f::Zero();
  float inv_depth = 1;      ///< 1 / depth in metres
};

double entropy(const std::vector<double>& counts, double total) {
  if (total <= 0) return 0;
  double h = 0;
  for (double c : counts)
    if (c > 0) h -= c / total * std::log(c / total);
  return h;
}

/// Main mode of points by mean-shift with a Gaussian kernel: started from up to 20 of the points, the mode that
/// ends with the most points within one bandwidth wins.
Eigen::Vector3f mean_shift_mode(std::vector<Eigen::Vector3f> pts, float bandwidth, std::mt19937& rng) {
  if (pts.size() > 400) {
    std::shuffle(pts.begin(), pts.end(), rng);
    pts.resize(400);
  }
  const float inv2h2 = 1.0f / (2 * bandwidth * bandwidth);
  Eigen::Vector3f best = pts[0];
  std::size_t best_support = 0;
  const std::size_t starts = std::min<std::size_t>(20, pts.size());
  for (std::size_t s = 0; s < starts; ++s) {
    Eigen::Vector3f m = pts[s * pts.size() / starts];
    for (int it = 0; it < 20; ++it) {
      Eigen::Vector3f sum = Eigen::Vector3f::Zero();
      float w = 0;
      for (const auto& p : pts) {
        const float k = std::exp(-(p - m).squaredNorm() * inv2h2);
        sum += k * p;
        w += k;
      }
      if (w <= 0) break;
      const Eigen::Vector3f next = sum / w;
      const bool done = (next - m).squaredNorm() < 0.01f;
      m = next;
      if (done) break;
    }
    std::size_t support = 0;
    for (const auto& p : pts) support += (p - m).squaredNorm() <= bandwidth * bandwidth;
    if (support > best_support) {
      best_support = support;
      best = m;
    }
  }
  return best;
}

class TreeTrainer {
 public:
  TreeTrainer(const std::vector<TrainImage>& images, std::vector<Sample> samples, std::size_t num_objects,
              const ForestParams& p, unsigned seed, std::atomic<std::size_t>& settled)
      : images_(images), samples_(std::move(samples)), num_objects_(num_objects), p_(p), rng_(seed), settled_(settled) {}

  Forest::Tree train() {
    struct Job {
      std::int32_t node;
      std::size_t begin, end;
      int depth;
    };
    tree_.nodes.emplace_back();
    std::vector<Job> stack{{0, 0, samples_.size(), 0}};
    while (!stack.empty()) {
      const Job j = stack.back();
      stack.pop_back();
      Forest::Node split;
      std::size_t middle = 0;
      if (!choose_split(j.begin, j.end, j.depth, split, middle)) {
        make_leaf(j.node, j.begin, j.end);
        continue;
      }
      const auto left = static_cast<std::int32_t>(tree_.nodes.size());
      split.child = left;
      tree_.nodes[static_cast<std::size_t>(j.node)] = split;
      tree_.nodes.emplace_back();
      tree_.nodes.emplace_back();
      stack.push_back({left + 1, middle, j.end, j.depth + 1});
      stack.push_back({left, j.begin, middle, j.depth + 1});
    }
    return std::move(tree_);
  }

 private:
  Forest::Node random_feature() {
    std::uniform_real_distribution<float> off(-p_.max_offset, p_.max_offset);
    Forest::Node n;
    n.kind = static_cast<std::uint8_t>(rng_() % 2);
    n.o1x = off(rng_);
    n.o1y = off(rng_);
    n.o2x = off(rng_);
    n.o2y = off(rng_);
    n.c1 = static_cast<std::uint8_t>(rng_() % 3);
    n.c2 = static_cast<std::uint8_t>(rng_() % 3);
    return n;
  }

  float response_of(const Forest::Node& n, const Sample& s) const {
    return response(n, images_[s.image].view(), s.x, s.y, s.inv_depth);
  }

  /// The best split of samples [begin, end), or false for a leaf. On success the samples are partitioned, left
  /// side first, and `middle` is where the right side starts.
  bool choose_split(std::size_t begin, std::size_t end, int depth, Forest::Node& best, std::size_t& middle) {
    const std::size_t n = end - begin;
    if (depth >= p_.max_depth || n < 2 * static_cast<std::size_t>(p_.min_samples_leaf)) return false;
    // The labels present, compactly numbered.
    std::unordered_map<std::uint32_t, std::uint32_t> index;
    for (std::size_t i = begin; i < end; ++i) index.emplace(samples_[i].label, static_cast<std::uint32_t>(index.size()));
    if (index.size() < 2) return false;
    // The samples that choose the split.
    std::vector<std::size_t> sub;
    if (n <= static_cast<std::size_t>(p_.split_samples)) {
      for (std::size_t i = begin; i < end; ++i) sub.push_back(i);
    } else {
      std::uniform_int_distribution<std::size_t> pick(begin, end - 1);
      for (int k = 0; k < p_.split_samples; ++k) sub.push_back(pick(rng_));
    }
    const std::size_t L = index.size();
    std::vector<std::uint32_t> lab(sub.size());
    std::vector<double> parent(L, 0);
    for (std::size_t k = 0; k < sub.size(); ++k) {
      lab[k] = index[samples_[sub[k]].label];
      parent[lab[k]] += 1;
    }
    const double total = static_cast<double>(sub.size());
    const double h_parent = entropy(parent, total);
    const std::size_t T = static_cast<std::size_t>(std::max(1, p_.thresholds_per_feature));
    std::vector<float> resp(sub.size()), thr(T);
    std::vector<double> hist((T + 1) * L), left(L), right(L);
    double best_gain = 1e-9;
    bool found = false;
    const double min_side = static_cast<double>(p_.min_samples_leaf) * total / static_cast<double>(n);
    for (int f = 0; f < p_.features_per_node; ++f) {
      Forest::Node cand = random_feature();
      for (std::size_t k = 0; k < sub.size(); ++k) resp[k] = response_of(cand, samples_[sub[k]]);
      std::uniform_int_distribution<std::size_t> pick(0, sub.size() - 1);
      for (auto& t : thr) t = resp[pick(rng_)];
      std::sort(thr.begin(), thr.end());
      std::fill(hist.begin(), hist.end(), 0.0);
      for (std::size_t k = 0; k < sub.size(); ++k) {
        const std::size_t bin = static_cast<std::size_t>(std::upper_bound(thr.begin(), thr.end(), resp[k]) - thr.begin());
        hist[bin * L + lab[k]] += 1;  // bin b: thr[b-1] <= r < thr[b]
      }
      std::fill(left.begin(), left.end(), 0.0);
      double nl = 0;
      for (std::size_t t = 0; t < T; ++t) {
        // left of thr[t]: bins 0..t
        for (std::size_t l = 0; l < L; ++l) {
          left[l] += hist[t * L + l];
          nl += hist[t * L + l];
        }
        const double nr = total - nl;
        if (nl < min_side || nr < min_side) continue;
        for (std::size_t l = 0; l < L; ++l) right[l] = parent[l] - left[l];
        const double gain = h_parent - (nl / total) * entropy(left, nl) - (nr / total) * entropy(right, nr);
        if (gain > best_gain) {
          best_gain = gain;
          best = cand;
          best.threshold = thr[t];
          found = true;
        }
      }
    }
    if (!found) return false;
    const auto mid = std::partition(samples_.begin() + static_cast<std::ptrdiff_t>(begin),
                                    samples_.begin() + static_cast<std::ptrdiff_t>(end),
                                    [&](const Sample& s) { return response_of(best, s) < best.threshold; });
    middle = static_cast<std::size_t>(mid - samples_.begin());
    if (middle == begin || middle == end) return false;  // the subset's split does not split the whole
    return true;
  }

  void make_leaf(std::int32_t node, std::size_t begin, std::size_t end) {
    const std::size_t C = num_objects_ + 1;
    Forest::Node& n = tree_.nodes[static_cast<std::size_t>(node)];
    n = Forest::Node{};
    n.kind = 2;
    n.child = static_cast<std::int32_t>(tree_.distribution.size() / C);
    std::vector<double> count(C, 1.0);  // +1 pseudo-count: no class is impossible in a leaf
    std::vector<std::vector<Eigen::Vector3f>> coords(num_objects_);
    for (std::size_t i = begin; i < end; ++i) {
      count[samples_[i].cls] += 1;
      if (samples_[i].cls > 0) coords[samples_[i].cls - 1u].push_back(samples_[i].coord);
    }
    double sum = 0;
    for (double c : count) sum += c;
    for (double c : count) tree_.distribution.push_back(static_cast<float>(c / sum));
    for (std::size_t o = 0; o < num_objects_; ++o)
      tree_.modes.push_back(coords[o].empty() ? Eigen::Vector3f::Constant(kNaN)
                                              : mean_shift_mode(coords[o], p_.meanshift_bandwidth_mm, rng_));
    settled_ += end - begin;
  }

  const std::vector<TrainImage>& images_;
  std::vector<Sample> samples_;
  std::size_t num_objects_;
  const ForestParams& p_;
  std::mt19937 rng_;
  std::atomic<std::size_t>& settled_;
  Forest::Tree tree_;
};

// ---- File format.

constexpr char kMagic[8] = {'G', 'M', 'F', 'O', 'R', 'E', 'S', 'T'};
constexpr std::uint32_t kVersion = 1;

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

}  // namespace

void Forest::save(const std::string& path) const {
  Writer w;
  w.bytes.append(kMagic, sizeof kMagic);
  w.put(kVersion);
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
  if (version != kVersion) throw DataError(path, "forest file version " + std::to_string(version) + ", this build reads 1");
  Forest f;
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
      if (n.kind > 2) throw DataError(path, node + ": unknown kind " + std::to_string(n.kind));
      if (n.c1 > 2 || n.c2 > 2) throw DataError(path, node + ": colour channel out of range");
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
  return f;
}

void Forest::predict(const Frame& frame, const std::vector<int>& obj_ids, std::vector<ObjectPrediction>& out, int threads) const {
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
  const FeatureImage im{W, H, frame.depth.pixels.data(), frame.rgb.pixels.empty() ? nullptr : frame.rgb.pixels.data(),
                        static_cast<float>(frame.camera.depth_scale)};
  const std::size_t C = num_classes(), O = objects.size();
  auto rows = [&](int y0, int y1) {
    std::vector<double> prod(C);
    std::vector<std::int32_t> leaf(trees.size());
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
        const float inv_d = 1000.0f / (static_cast<float>(d) * im.depth_scale);
        if (im.rgb && trees.size() == 3) {
          // The default forest, its three trees unrolled: the same lockstep walk with the trip count known.
          std::int32_t k0 = 0, k1 = 0, k2 = 0;
          const Forest::Node* n0 = trees[0].nodes.data();
          const Forest::Node* n1 = trees[1].nodes.data();
          const Forest::Node* n2 = trees[2].nodes.data();
          for (;;) {
            const Forest::Node& a = n0[k0];
            const Forest::Node& b = n1[k1];
            const Forest::Node& c = n2[k2];
            const bool sa = a.kind != 2, sb = b.kind != 2, sc = c.kind != 2;
            if (!(sa || sb || sc)) break;
            if (sa) k0 = a.child + (response_both(a, im, x, y, inv_d) < a.threshold ? 0 : 1);
            if (sb) k1 = b.child + (response_both(b, im, x, y, inv_d) < b.threshold ? 0 : 1);
            if (sc) k2 = c.child + (response_both(c, im, x, y, inv_d) < c.threshold ? 0 : 1);
          }
          leaf[0] = n0[k0].child;
          leaf[1] = n1[k1].child;
          leaf[2] = n2[k2].child;
        } else if (im.rgb) {
          // All trees in lockstep: their node loads and probes overlap instead of waiting on each other.
          for (std::size_t t = 0; t < trees.size(); ++t) leaf[t] = 0;
          for (bool any = true; any;) {
            any = false;
            for (std::size_t t = 0; t < trees.size(); ++t) {
              const Forest::Node& n = trees[t].nodes[static_cast<std::size_t>(leaf[t])];
              if (n.kind == 2) continue;
              any = true;
              leaf[t] = n.child + (response_both(n, im, x, y, inv_d) < n.threshold ? 0 : 1);
            }
          }
          for (std::size_t t = 0; t < trees.size(); ++t) leaf[t] = trees[t].nodes[static_cast<std::size_t>(leaf[t])].child;
        } else {
          for (std::size_t t = 0; t < trees.size(); ++t) leaf[t] = leaf_of(trees[t], im, x, y, inv_d);
        }
        std::fill(prod.begin(), prod.end(), 1.0);
        for (std::size_t t = 0; t < trees.size(); ++t) {
          const float* dist = &trees[t].distribution[static_cast<std::size_t>(leaf[t]) * C];
          for (std::size_t c = 0; c < C; ++c) prod[c] *= dist[c];
        }
        double z = 0;
        for (double v : prod) z += v;
        for (std::size_t k = 0; k < which.size(); ++k) {
          const std::size_t o = which[k];
          out[k].probability.pixels[i] = z > 0 ? static_cast<float>(prod[o + 1] / z) : 0.0f;
          Candidates& c = out[k].coordinates.pixels[i];
          for (std::size_t t = 0; t < trees.size() && t < static_cast<std::size_t>(kCandidates); ++t)
            c[t] = trees[t].modes[static_cast<std::size_t>(leaf[t]) * O + o];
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

Forest train_forest(const Dataset& dataset, const ForestParams& params,
                    const std::function<void(std::size_t, std::size_t)>& progress) {
  if (dataset.models.empty()) throw DataError(dataset.root, "the dataset has no models to train on");
  if (params.trees < 1 || params.max_depth < 1 || params.min_samples_leaf < 1 || params.features_per_node < 1 ||
      params.train_frames < 1 || params.cells < 1)
    throw std::invalid_argument("forest parameters must be positive");
  if (!(params.max_offset > 0 && params.max_offset <= kMaxOffset))
    throw std::invalid_argument("max_offset must lie in (0, " + std::to_string(kMaxOffset) + "]");
  Forest f;
  for (const auto& [id, info] : dataset.models) {
    f.objects.push_back(id);
    f.box_min.push_back(info.min.cast<float>());
    f.box_size.push_back(info.size.cast<float>());
  }
  // 1. Training scenes.
  const std::string work = params.work_dir.empty()
                               ? (std::filesystem::temp_directory_path() / ("pose_forest_train_" + std::to_string(params.seed))).string()
                               : params.work_dir;
  std::filesystem::remove_all(work);
  SynthParams sp;
  sp.source = dataset.root;
  sp.out = work;
  sp.kind = params.scene_kind;
  sp.frames = params.train_frames;
  sp.occlusion = params.occlusion;
  sp.seed = params.seed;
  const std::size_t frames = static_cast<std::size_t>(params.train_frames);
  const std::size_t per_tree_guess = frames * static_cast<std::size_t>(2 * params.pixels_per_instance + params.background_pixels);
  std::size_t total = frames + per_tree_guess * static_cast<std::size_t>(params.trees);
  std::mutex progress_mutex;
  auto report = [&](std::size_t done) {
    if (!progress) return;
    std::lock_guard<std::mutex> lock(progress_mutex);
    progress(std::min(done, total), total);
  };
  synthesize(sp, [&](int done, int) { report(static_cast<std::size_t>(done)); });
  const Dataset train = load_dataset(work);
  const Scene scene = load_scene(train, 1);

  // 2. Images, and per tree its samples.
  std::vector<TrainImage> images;
  struct Truth {
    std::size_t image;
    std::size_t object;                          ///< index into f.objects
    std::vector<std::uint32_t> pixels;           ///< visible pixels with depth
    std::vector<Eigen::Vector3f> coordinates;    ///< their object coordinates
  };
  std::vector<Truth> truths;
  std::vector<Image<std::uint8_t>> any_object;  // per image: pixels of any object (not background)
  for (const auto& [im, sf] : scene.frames) {
    TrainImage t;
    t.depth = read_depth_png(train.depth_path(1, im));
    t.rgb = read_rgb_png(train.rgb_path(1, im));
    t.depth_scale = static_cast<float>(sf.camera.depth_scale);
    Image<std::uint8_t> objmask;
    objmask.width = t.depth.width;
    objmask.height = t.depth.height;
    objmask.pixels.assign(t.depth.pixels.size(), 0);
    for (std::size_t k = 0; k < sf.gt.size(); ++k) {
      Truth tr;
      tr.image = images.size();
      tr.object = static_cast<std::size_t>(std::find(f.objects.begin(), f.objects.end(), sf.gt[k].obj_id) - f.objects.begin());
      Image<std::uint8_t> mask;
      const Image<Eigen::Vector3f> coords = read_coords_png(
          train.scene_dir(1) + "/coords/" + pad6(im) + "_" + pad6(static_cast<int>(k)) + ".png",
          train.models.at(sf.gt[k].obj_id).min, &mask);
      if (mask.pixels.size() != t.depth.pixels.size())
        throw DataError(train.scene_dir(1), "coordinate image of image " + std::to_string(im) + " has the wrong size");
      for (std::size_t i = 0; i < mask.pixels.size(); ++i) {
        if (!mask.pixels[i]) continue;
        objmask.pixels[i] = 1;  // visible object pixels are never background samples
        if (!t.depth.pixels[i]) continue;
        tr.pixels.push_back(static_cast<std::uint32_t>(i));
        tr.coordinates.push_back(coords.pixels[i]);
      }
      truths.push_back(std::move(tr));
    }
    images.push_back(std::move(t));
    any_object.push_back(std::move(objmask));
  }
  const int cells = params.cells;
  auto make_samples = [&](unsigned seed) {
    std::mt19937 rng(seed);
    std::vector<Sample> s;
    for (const Truth& tr : truths) {
      std::vector<std::size_t> px(tr.pixels.size());
      for (std::size_t k = 0; k < px.size(); ++k) px[k] = k;
      std::shuffle(px.begin(), px.end(), rng);
      px.resize(std::min(px.size(), static_cast<std::size_t>(params.pixels_per_instance)));
      const auto width = static_cast<std::size_t>(images[tr.image].depth.width);
      for (std::size_t k : px) {
        const std::size_t i = tr.pixels[k];
        Sample a;
        a.image = static_cast<std::uint32_t>(tr.image);
        a.x = static_cast<std::uint16_t>(i % width);
        a.y = static_cast<std::uint16_t>(i / width);
        a.cls = static_cast<std::uint16_t>(tr.object + 1);
        a.coord = tr.coordinates[k];
        int cell = 0;
        for (int k = 0; k < 3; ++k) {
          const float u = (a.coord[k] - f.box_min[tr.object][k]) / std::max(1e-3f, f.box_size[tr.object][k]);
          cell = cell * cells + std::clamp(static_cast<int>(u * static_cast<float>(cells)), 0, cells - 1);
        }
        a.label = static_cast<std::uint32_t>(1 + tr.object * static_cast<std::size_t>(cells * cells * cells) + static_cast<std::size_t>(cell));
        a.inv_depth = 1000.0f / (static_cast<float>(images[tr.image].depth.pixels[i]) * images[tr.image].depth_scale);
        s.push_back(a);
      }
    }
    for (std::size_t im = 0; im < images.size(); ++im) {
      const auto& d = images[im].depth;
      std::uniform_int_distribution<std::size_t> any(0, d.pixels.size() - 1);
      for (int k = 0, tries = 0; k < params.background_pixels && tries < 20 * params.background_pixels; ++tries) {
        const std::size_t i = any(rng);
        if (!d.pixels[i] || any_object[im].pixels[i]) continue;
        Sample a;
        a.image = static_cast<std::uint32_t>(im);
        a.x = static_cast<std::uint16_t>(i % static_cast<std::size_t>(d.width));
        a.y = static_cast<std::uint16_t>(i / static_cast<std::size_t>(d.width));
        a.inv_depth = 1000.0f / (static_cast<float>(d.pixels[i]) * images[im].depth_scale);
        s.push_back(a);
        ++k;
      }
    }
    return s;
  };
  std::vector<std::vector<Sample>> samples;
  std::size_t all = 0;
  for (int t = 0; t < params.trees; ++t) {
    samples.push_back(make_samples(params.seed * 7919u + static_cast<unsigned>(t)));
    all += samples.back().size();
  }
  total = frames + all;

  // 3. Trees, in parallel.
  std::atomic<std::size_t> settled{0};
  f.trees.resize(static_cast<std::size_t>(params.trees));
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&] {
    for (int t; (t = next++) < params.trees;) {
      try {
        TreeTrainer trainer(images, std::move(samples[static_cast<std::size_t>(t)]), f.objects.size(), params,
                            params.seed * 104729u + static_cast<unsigned>(t), settled);
        f.trees[static_cast<std::size_t>(t)] = trainer.train();
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        error = std::current_exception();
      }
    }
  };
  const int n = std::min(thread_count(params.threads), params.trees);
  std::vector<std::thread> pool;
  for (int k = 0; k < n; ++k) pool.emplace_back(worker);
  while (true) {
    bool running = false;
    for (int k = 0; k < n; ++k) running = running || next.load() <= params.trees;
    report(frames + settled.load());
    if (settled.load() >= all) break;
    if (error) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    (void)running;
  }
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  report(total);
  std::filesystem::remove_all(work);
  return f;
}

PredictionQuality prediction_quality(const ObjectPrediction& p, const Image<std::uint8_t>& visible,
                                     const Image<Eigen::Vector3f>& truth, float inlier_mm) {
  PredictionQuality q;
  const int w = p.probability.width, h = p.probability.height;
  std::vector<std::uint8_t> is_true(p.probability.pixels.size(), 0);  // a candidate within 5 mm
  for (std::size_t i = 0; i < p.probability.pixels.size(); ++i) {
    const bool on = p.probability.pixels[i] > 0.5f, vis = visible.pixels[i] != 0;
    q.predicted += on;
    q.visible += vis;
    q.true_positive += on && vis;
    if (!vis) continue;
    float nearest = std::numeric_limits<float>::infinity();
    for (const auto& c : p.coordinates.pixels[i])
      if (c.allFinite()) nearest = std::min(nearest, (c - truth.pixels[i]).norm());
    q.with_inlier += nearest <= inlier_mm;
    is_true[i] = nearest <= 5.0f;
    q.with_true += is_true[i];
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
