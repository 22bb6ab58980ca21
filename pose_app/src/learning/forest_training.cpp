// Training the forest: the training scenes (composite by default), the samples per tree, the trees in parallel.

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <optional>
#include <random>
#include <thread>
#include <unordered_map>

#include "learning/forest_features.hpp"
#include "pose/backgrounds.hpp"
#include "pose/composite.hpp"
#include "pose/error.hpp"
#include "pose/forest.hpp"
#include "pose/shape_symmetry.hpp"
#include "pose/symmetry.hpp"
#include "pose/synth.hpp"

namespace pose {
namespace {

using namespace detail;

struct TrainImage {
  DepthImage depth;
  RgbImage rgb;
  float depth_scale = 1;
  std::vector<std::uint8_t> context;  ///< the first layer's class probabilities (context_map), for auto-context trees
  int classes = 0;
  FeatureImage view() const {
    return FeatureImage{depth.width,  depth.height, depth.pixels.data(), rgb.pixels.empty() ? nullptr : rgb.pixels.data(),
                        depth_scale,  context.empty() ? nullptr : context.data(), classes};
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

/// How one tree is trained.
struct TreeSpec {
  Forest::Role role = Forest::Role::both;
  int kinds = 2;          ///< features: 0 colour only, 1 depth only, 2 both
  int class_levels = 0;   ///< levels from the root that split on the class alone
  float max_offset = 0;   ///< pixel x metres at the training camera
  float octaves = 0;      ///< each feature's reach drawn log-uniform over this many octaves below max_offset
  /// An auto-context tree: a third of its candidate features read the first layer's probability of one of
  /// `classes` classes, up to context_offset away.
  bool context = false;
  float context_offset = 0;
  int classes = 0;
  unsigned seed = 0;
};

class TreeTrainer {
 public:
  TreeTrainer(const std::vector<TrainImage>& images, std::vector<Sample> samples, std::size_t num_objects,
              const ForestParams& p, const TreeSpec& spec, std::atomic<std::size_t>& settled)
      : images_(images), samples_(std::move(samples)), num_objects_(num_objects), p_(p), spec_(spec),
        max_offset_(spec.max_offset), kinds_(spec.kinds), rng_(spec.seed), settled_(settled) {}

  Forest::Tree train() {
    struct Job {
      std::int32_t node;
      std::size_t begin, end;
      int depth;
    };
    tree_.role = spec_.role;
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
    float reach = max_offset_;
    if (spec_.octaves > 0) reach *= std::exp2(-spec_.octaves * std::uniform_real_distribution<float>(0.0f, 1.0f)(rng_));
    std::uniform_real_distribution<float> off(-reach, reach);
    Forest::Node n;
    if (spec_.context && rng_() % 3 == 0) {
      std::uniform_real_distribution<float> context_reach(-spec_.context_offset, spec_.context_offset);
      n.kind = 3;
      n.o1x = context_reach(rng_);
      n.o1y = context_reach(rng_);
      n.c1 = static_cast<std::uint8_t>(rng_() % static_cast<unsigned>(spec_.classes));
      return n;
    }
    n.kind = kinds_ == 2 ? static_cast<std::uint8_t>(rng_() % 2) : static_cast<std::uint8_t>(kinds_);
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
    // The upper levels split on the class alone (object or background), the rest on the joint label.
    // A node of one class goes on with the joint label.
    bool by_class = depth < spec_.class_levels;
    const auto label_of = [&](const Sample& s) { return by_class ? static_cast<std::uint32_t>(s.cls) : s.label; };
    for (std::size_t i = begin; i < end; ++i) index.emplace(label_of(samples_[i]), static_cast<std::uint32_t>(index.size()));
    if (by_class && index.size() < 2) {
      by_class = false;
      index.clear();
      for (std::size_t i = begin; i < end; ++i) index.emplace(samples_[i].label, static_cast<std::uint32_t>(index.size()));
    }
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
      lab[k] = index[label_of(samples_[sub[k]])];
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
      tree_.modes.push_back(coords[o].empty() || !tree_.gives_coordinates()
                                ? Eigen::Vector3f::Constant(kNaN)
                                : mean_shift_mode(coords[o], p_.meanshift_bandwidth_mm, rng_));
    settled_ += end - begin;
  }

  const std::vector<TrainImage>& images_;
  std::vector<Sample> samples_;
  std::size_t num_objects_;
  const ForestParams& p_;
  TreeSpec spec_;
  float max_offset_ = 0;  ///< pixel x metres at the training camera
  int kinds_;
  std::mt19937 rng_;
  std::atomic<std::size_t>& settled_;
  Forest::Tree tree_;
};

/// The pixels a tree can be trained on.
struct Truth {
  std::size_t image;
  std::size_t object;                        ///< index into Forest::objects
  Pose pose;                                 ///< the instance's pose in its scene
  bool coordinates_only = false;             ///< of a synthetic desk scene: trains the coordinate trees only
  std::vector<std::uint32_t> pixels;         ///< visible pixels with depth
  std::vector<Eigen::Vector3f> coordinates;  ///< their object coordinates
};

struct TrainingSet {
  std::vector<TrainImage> images;
  std::vector<Truth> truths;
  std::vector<std::vector<std::uint32_t>> background;  ///< per image: background pixels with depth, a random subset
};

/// Up to `n` of the pixels with depth where `is_object` is 0, at random.
std::vector<std::uint32_t> background_subset(const DepthImage& d, const std::vector<std::uint8_t>& is_object,
                                             std::size_t n, std::mt19937& rng) {
  std::vector<std::uint32_t> all;
  for (std::size_t i = 0; i < d.pixels.size(); ++i)
    if (d.pixels[i] && !is_object[i]) all.push_back(static_cast<std::uint32_t>(i));
  if (all.size() > n) {
    for (std::size_t k = 0; k < n; ++k) std::swap(all[k], all[k + rng() % (all.size() - k)]);
    all.resize(n);
  }
  return all;
}

std::size_t object_index(const Forest& f, int obj_id) {
  return static_cast<std::size_t>(std::find(f.objects.begin(), f.objects.end(), obj_id) - f.objects.begin());
}

/// body(k) for every k in [0, count), on `threads` threads (0: all cores) that each take the next k. The first
/// exception stops what has not started and is rethrown here; `tick`, if given, runs on this thread every 200 ms
/// until the work is done (progress).
void parallel_for(std::size_t count, int threads, const std::function<void(std::size_t)>& body,
                  const std::function<void()>& tick = {}) {
  std::atomic<std::size_t> next{0};
  std::atomic<int> finished_workers{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&] {
    for (std::size_t k; (k = next++) < count;) {
      try {
        body(k);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next = count;
      }
    }
    ++finished_workers;
  };
  const int n = static_cast<int>(std::max<std::size_t>(1, std::min<std::size_t>(static_cast<std::size_t>(thread_count(threads)), count)));
  std::vector<std::thread> pool;
  for (int t = 0; t < n; ++t) pool.emplace_back(worker);
  while (tick && finished_workers.load() < n) {
    tick();
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

/// Composite scenes, made in memory on all threads (scene k from composite_seed(seed, k), whatever the threads).
TrainingSet composite_training_set(const ForestParams& params, const Forest& f,
                                   const CompositeScenes& scenes, const std::function<void(std::size_t)>& done) {
  const std::size_t n = static_cast<std::size_t>(params.train_frames);
  TrainingSet set;
  set.images.resize(n);
  set.background.resize(n);
  std::vector<std::vector<Truth>> truths(n);
  std::atomic<std::size_t> finished{0};
  parallel_for(n, params.threads, [&](std::size_t k) {
    CompositeScene c = scenes.make(composite_seed(params.seed, static_cast<unsigned>(k)));
    std::vector<std::uint8_t> is_object(c.depth.pixels.size(), 0);
    for (const CompositeInstance& in : c.instances) {
      Truth t;
      t.image = k;
      t.object = object_index(f, in.obj_id);
      t.pose = in.pose;
      for (std::size_t i = 0; i < in.visible.pixels.size(); ++i) {
        if (!in.visible.pixels[i]) continue;
        is_object[i] = 1;
        if (!c.depth.pixels[i]) continue;
        t.pixels.push_back(static_cast<std::uint32_t>(i));
        t.coordinates.push_back(in.coordinates.pixels[i]);
      }
      truths[k].push_back(std::move(t));
    }
    std::mt19937 rng(composite_seed(params.seed, static_cast<unsigned>(k)) ^ 0x9e3779b9u);
    set.background[k] = background_subset(c.depth, is_object, 8 * static_cast<std::size_t>(params.background_pixels), rng);
    RgbImage rgb;
    smooth_colour(c.rgb, params.colour_sigma, rgb);
    set.images[k] = TrainImage{std::move(c.depth), std::move(rgb), 1.0f, {}, 0};
    done(++finished);
  });
  for (auto& ts : truths)
    for (Truth& t : ts) set.truths.push_back(std::move(t));
  return set;
}

/// A folder of the system's temp dir that no other process uses (mkdtemp), removed with the guard, also on error.
class ScratchFolder {
 public:
  explicit ScratchFolder(const std::string& given) {
    if (!given.empty()) {
      path_ = given;
      std::filesystem::remove_all(path_);
      return;
    }
    std::string pattern = (std::filesystem::temp_directory_path() / "pose_forest_train_XXXXXX").string();
    if (!mkdtemp(pattern.data()))
      throw DataError(pattern, std::string("cannot create the training scenes' temporary folder: ") + std::strerror(errno));
    path_ = pattern;
  }
  ~ScratchFolder() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  ScratchFolder(const ScratchFolder&) = delete;
  ScratchFolder& operator=(const ScratchFolder&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

/// The rendered scene kinds (tabletop, random), written by synthesize() to a scratch folder and read back.
TrainingSet rendered_training_set(const Dataset& dataset, const ForestParams& params, const Forest& f,
                                  const std::function<void(std::size_t)>& done) {
  const ScratchFolder scratch(params.work_dir);
  const std::string& work = scratch.path();
  SynthParams sp;
  sp.source = dataset.root;
  sp.out = work;
  sp.kind = params.scene_kind;
  sp.frames = params.train_frames;
  sp.occlusion = params.occlusion;
  sp.composite.orientation = params.composite.orientation;
  sp.seed = params.seed;
  synthesize(sp, [&](int k, int) { done(static_cast<std::size_t>(k)); });
  const Dataset train = load_dataset(work);
  const Scene scene = load_scene(train, 1);
  TrainingSet set;
  std::mt19937 rng(params.seed);
  for (const auto& [im, sf] : scene.frames) {
    TrainImage t;
    t.depth = read_depth_png(train.depth_path(1, im));
    smooth_colour(read_rgb_png(train.rgb_path(1, im)), params.colour_sigma, t.rgb);
    t.depth_scale = static_cast<float>(sf.camera.depth_scale);
    std::vector<std::uint8_t> is_object(t.depth.pixels.size(), 0);
    for (std::size_t k = 0; k < sf.gt.size(); ++k) {
      Truth tr;
      tr.image = set.images.size();
      tr.object = object_index(f, sf.gt[k].obj_id);
      tr.pose = sf.gt[k].pose;
      Image<std::uint8_t> mask;
      const Image<Eigen::Vector3f> coords = read_coords_png(
          train.scene_dir(1) + "/coords/" + pad6(im) + "_" + pad6(static_cast<int>(k)) + ".png",
          lookup(train.models, sf.gt[k].obj_id, "the models_info entry of object").min, &mask);
      if (mask.pixels.size() != t.depth.pixels.size())
        throw DataError(train.scene_dir(1), "coordinate image of image " + std::to_string(im) + " has the wrong size");
      for (std::size_t i = 0; i < mask.pixels.size(); ++i) {
        if (!mask.pixels[i]) continue;
        is_object[i] = 1;  // visible object pixels are never background samples
        if (!t.depth.pixels[i]) continue;
        tr.pixels.push_back(static_cast<std::uint32_t>(i));
        tr.coordinates.push_back(coords.pixels[i]);
      }
      set.truths.push_back(std::move(tr));
    }
    set.background.push_back(background_subset(t.depth, is_object, 8 * static_cast<std::size_t>(params.background_pixels), rng));
    set.images.push_back(std::move(t));
  }
  return set;
}

/// One tree's samples: pixels_per_instance pixels of every instance and background_pixels of every image, at random.
/// `coordinates`: for a coordinate tree (object pixels of every scene), else for a probability tree (object pixels
/// of the scenes whose background is real too).
std::vector<Sample> draw_samples(const TrainingSet& set, const Forest& f, const ForestParams& params, unsigned seed,
                                 bool coordinates = false) {
  std::mt19937 rng(seed);
  std::vector<Sample> s;
  const int cells = params.cells;
  for (const Truth& tr : set.truths) {
    if (tr.coordinates_only && !coordinates) continue;
    std::vector<std::size_t> px(tr.pixels.size());
    for (std::size_t k = 0; k < px.size(); ++k) px[k] = k;
    std::shuffle(px.begin(), px.end(), rng);
    const int per_instance = coordinates && params.coordinate_pixels_per_instance > 0 ? params.coordinate_pixels_per_instance
                                                                                       : params.pixels_per_instance;
    px.resize(std::min(px.size(), static_cast<std::size_t>(per_instance)));
    const TrainImage& im = set.images[tr.image];
    const auto width = static_cast<std::size_t>(im.depth.width);
    for (std::size_t k : px) {
      const std::size_t i = tr.pixels[k];
      Sample a;
      a.image = static_cast<std::uint32_t>(tr.image);
      a.x = static_cast<std::uint16_t>(i % width);
      a.y = static_cast<std::uint16_t>(i / width);
      a.cls = static_cast<std::uint16_t>(tr.object + 1);
      a.coord = tr.coordinates[k];
      int cell = 0;
      for (int d = 0; d < 3; ++d) {
        const float u = (a.coord[d] - f.box_min[tr.object][d]) / std::max(1e-3f, f.box_size[tr.object][d]);
        cell = cell * cells + std::clamp(static_cast<int>(u * static_cast<float>(cells)), 0, cells - 1);
      }
      a.label = static_cast<std::uint32_t>(1 + tr.object * static_cast<std::size_t>(cells * cells * cells) + static_cast<std::size_t>(cell));
      a.inv_depth = 1000.0f / (static_cast<float>(im.depth.pixels[i]) * im.depth_scale);
      s.push_back(a);
    }
  }
  for (std::size_t im = 0; im < set.images.size(); ++im) {
    const auto& bg = set.background[im];
    if (bg.empty()) continue;
    const TrainImage& img = set.images[im];
    std::uniform_int_distribution<std::size_t> any(0, bg.size() - 1);
    for (int k = 0; k < params.background_pixels && k < static_cast<int>(bg.size()); ++k) {
      const std::size_t i = bg[any(rng)];
      Sample a;
      a.image = static_cast<std::uint32_t>(im);
      a.x = static_cast<std::uint16_t>(i % static_cast<std::size_t>(img.depth.width));
      a.y = static_cast<std::uint16_t>(i / static_cast<std::size_t>(img.depth.width));
      a.inv_depth = 1000.0f / (static_cast<float>(img.depth.pixels[i]) * img.depth_scale);
      s.push_back(a);
    }
  }
  return s;
}

/// The trees, one per thread at a time; `settled` counts the samples that reached a leaf.
std::vector<Forest::Tree> grow_trees(const TrainingSet& set, std::vector<std::vector<Sample>> samples, const Forest& f,
                                     const ForestParams& params, const std::vector<TreeSpec>& specs,
                                     std::atomic<std::size_t>& settled, const std::function<void()>& tick) {
  std::vector<Forest::Tree> trees(specs.size());
  parallel_for(specs.size(), params.threads, [&](std::size_t t) {
    TreeTrainer trainer(set.images, std::move(samples[t]), f.objects.size(), params, specs[t], settled);
    trees[t] = trainer.train();
  }, tick);
  return trees;
}

/// Bootstrapping on real backgrounds: the forest's false positives (pixels where some object's p_c > 0.5) on
/// `views_per_frame` random views of every background frame, at most `per_view` of them per view, become the
/// background samples of those views, appended to the training set. Returns how many were found.
std::size_t add_hard_negatives(TrainingSet& set, const Forest& f, const BackgroundSet& backgrounds, const Camera& camera,
                               int views_per_frame, int per_view, unsigned seed, int threads) {
  std::mt19937 rng(seed);
  Camera cam = camera;
  cam.depth_scale = 1.0;
  std::size_t found = 0;
  std::vector<ObjectPrediction> pred;
  // Only the object probabilities are read: the coordinate trees need not be walked.
  Forest probabilities = f;
  probabilities.trees.erase(std::remove_if(probabilities.trees.begin(), probabilities.trees.end(),
                                           [](const Forest::Tree& t) { return t.role == Forest::Role::coordinates; }),
                            probabilities.trees.end());
  for (const BackgroundFrame& b : backgrounds.frames)
    for (int v = 0; v < views_per_frame; ++v) {
      BackgroundView view;
      view.mirror = rng() % 2 == 1;
      view.scale = std::uniform_real_distribution<double>(0.7, 1.4)(rng);
      Image<float> depth;
      Frame frame;
      frame.camera = cam;
      view_background(b, cam, view, depth, frame.rgb);
      frame.depth = filled_image(cam.width, cam.height, std::uint16_t{0});
      for (std::size_t i = 0; i < depth.pixels.size(); ++i)
        frame.depth.pixels[i] = static_cast<std::uint16_t>(std::clamp(std::lround(depth.pixels[i]), 0L, 65534L));
      probabilities.predict(frame, f.objects, pred, threads);
      std::vector<std::uint32_t> positives;
      for (std::size_t i = 0; i < frame.depth.pixels.size(); ++i) {
        float best = 0;
        for (const ObjectPrediction& o : pred) best = std::max(best, o.probability.pixels[i]);
        if (best > 0.5f) positives.push_back(static_cast<std::uint32_t>(i));
      }
      if (positives.empty()) continue;
      std::shuffle(positives.begin(), positives.end(), rng);
      positives.resize(std::min(positives.size(), static_cast<std::size_t>(per_view)));
      found += positives.size();
      set.background.push_back(std::move(positives));
      RgbImage rgb;
      smooth_colour(frame.rgb, f.colour_sigma, rgb);
      set.images.push_back(TrainImage{std::move(frame.depth), std::move(rgb), 1.0f, {}, 0});
    }
  return found;
}

int kinds_of(const std::string& channels) { return channels == "colour" ? 0 : channels == "depth" ? 1 : 2; }

/// A probe reach of `mm` on the surface as an offset at the training camera (pixel x metres).
float probe_reach(const Forest& f, float mm) { return std::min(kMaxOffset, mm * f.focal_length / 1000.0f); }

/// A probability tree's spec: split on the class alone, probes within the probability trees' reach.
TreeSpec probability_spec(const ForestParams& params, const Forest& f, const std::string& channels, unsigned seed) {
  TreeSpec spec;
  spec.role = Forest::Role::probability;
  spec.seed = seed;
  spec.kinds = kinds_of(channels);
  spec.class_levels = params.max_depth;
  spec.max_offset = probe_reach(f, params.probability_offset_mm > 0 ? params.probability_offset_mm : params.max_offset_mm);
  spec.octaves = params.probability_octaves;
  return spec;
}

/// Step 5, auto-context: params.context_trees probability trees of a second layer, grown on composite scenes of
/// their own and on the first layer's false positives on new views of the backgrounds. The first layer never saw
/// these frames, so its probabilities there, which the context features read, are as uncertain as on a test frame
/// (on its own training pixels they would be overconfident, and the second layer would learn to trust them).
std::vector<Forest::Tree> grow_context_trees(const Dataset& dataset, const ForestParams& params, const Forest& f,
                                             const CompositeScenes& scenes, const BackgroundSet& backgrounds,
                                             const std::string& channels,
                                             const std::function<void(std::size_t)>& scene_done,
                                             std::atomic<std::size_t>& settled, const std::function<void()>& tick) {
  ForestParams second = params;
  second.seed = params.seed + 4099u;
  if (params.context_frames > 0) second.train_frames = params.context_frames;
  TrainingSet set = composite_training_set(second, f, scenes, scene_done);
  if (params.hard_negatives > 0)
    add_hard_negatives(set, f, backgrounds, dataset.camera, 2, params.hard_negatives, second.seed * 31u + 7u, params.threads);
  std::vector<std::size_t> layer;
  for (std::size_t t = 0; t < f.trees.size(); ++t)
    if (f.trees[t].first_layer()) layer.push_back(t);
  parallel_for(set.images.size(), params.threads, [&](std::size_t k) {
    TrainImage& im = set.images[k];
    context_map(f, layer, im.view(), 1000.0f, im.context, 1);
    im.classes = static_cast<int>(f.num_classes());
  });
  std::vector<TreeSpec> specs;
  std::vector<std::vector<Sample>> samples;
  for (int t = 0; t < params.context_trees; ++t) {
    TreeSpec spec = probability_spec(params, f, channels, params.seed * 104729u + 50021u + static_cast<unsigned>(t));
    spec.role = Forest::Role::context;
    spec.context = true;
    spec.context_offset = probe_reach(f, params.context_offset_mm);
    spec.classes = static_cast<int>(f.num_classes());
    specs.push_back(spec);
    samples.push_back(draw_samples(set, f, params, params.seed * 7919u + 90001u + static_cast<unsigned>(t)));
  }
  return grow_trees(set, std::move(samples), f, params, specs, settled, tick);
}

/// Throws std::invalid_argument for parameters train_forest cannot work with.
void check_params(const Dataset& dataset, const ForestParams& params) {
  if (dataset.models.empty()) throw DataError(dataset.root, "the dataset has no models to train on");
  if (params.trees < 1 || params.max_depth < 1 || params.min_samples_leaf < 1 || params.features_per_node < 1 ||
      params.train_frames < 1 || params.cells < 1 || params.coordinate_trees < 0 || params.context_trees < 0 ||
      params.context_frames < 0)
    throw std::invalid_argument("forest parameters must be positive");
  const float context_offset = params.context_offset_mm * static_cast<float>(dataset.camera.fx) / 1000.0f;
  if (params.context_trees > 0 && !(context_offset > 0 && context_offset <= kMaxOffset))
    throw std::invalid_argument("context_offset_mm x fx / 1000 must lie in (0, " + std::to_string(kMaxOffset) + "] pixel x metres");
  const float max_offset = params.max_offset_mm * static_cast<float>(dataset.camera.fx) / 1000.0f;
  if (!(max_offset > 0 && max_offset <= kMaxOffset))
    throw std::invalid_argument("max_offset_mm x fx / 1000 must lie in (0, " + std::to_string(kMaxOffset) + "] pixel x metres");
  if (!(params.probability_offset_mm >= 0) || !(params.probability_octaves >= 0 && params.probability_octaves <= 10))
    throw std::invalid_argument("probability_offset_mm must be at least 0 and probability_octaves lie in [0, 10]");
  if (!(params.colour_sigma >= 0 && params.colour_sigma <= 20))
    throw std::invalid_argument("colour_sigma must lie in [0, 20] pixels");
  for (const std::string& c : {params.channels, params.coordinate_channels})
    if (c != "auto" && c != "both" && c != "depth" && c != "colour")
      throw std::invalid_argument("channels '" + c + "' is not auto, both, depth or colour");
  if (params.scene_kind != "composite" && params.scene_kind != "tabletop" && params.scene_kind != "random")
    throw std::invalid_argument("scene kind '" + params.scene_kind + "' is not composite, tabletop or random");
  if (params.scene_kind == "composite" && params.backgrounds.empty())
    throw std::invalid_argument("composite training scenes need a folder of real background frames (--backgrounds DIR)");
}

/// The forest before any tree: its objects, their boxes, the camera's focal length, the colour smoothing.
Forest empty_forest(const Dataset& dataset, const ForestParams& params) {
  Forest f;
  f.focal_length = static_cast<float>(dataset.camera.fx);
  f.colour_sigma = params.colour_sigma;
  for (const auto& [id, info] : dataset.models) {
    f.objects.push_back(id);
    f.box_min.push_back(info.min.cast<float>());
    f.box_size.push_back(info.size.cast<float>());
  }
  return f;
}

/// Step 1, last: every instance of an object with symmetries gets its coordinates at the canonical copy of its pose
/// (pose/symmetry.hpp), so that a leaf's pixels of one appearance agree on one coordinate. The symmetries are those of
/// models_info.json (ForestParams::canonical_symmetries) and, for the other objects, their shapes' own
/// (canonical_shapes, pose/shape_symmetry.hpp).
void canonical_coordinates(const Dataset& dataset, const ForestParams& params, const Forest& f, TrainingSet& set,
                           TrainingSummary& sum) {
  std::vector<Symmetries> symmetries(f.objects.size());
  std::string listed, shaped;
  for (std::size_t o = 0; o < f.objects.size(); ++o) {
    const ModelInfo& info = lookup(dataset.models, f.objects[o], "the models_info entry of object");
    if (!info.symmetries.empty()) {
      if (!params.canonical_symmetries) continue;
      symmetries[o] = info.symmetries;
      listed += (listed.empty() ? "" : ", ") + std::to_string(f.objects[o]);
    } else if (params.canonical_shapes) {
      symmetries[o].discrete = object_shape_symmetries(info, read_ply(dataset.model_path(f.objects[o])));
      if (!symmetries[o].empty()) shaped += (shaped.empty() ? "" : ", ") + std::to_string(f.objects[o]);
    }
  }
  for (Truth& t : set.truths) {
    if (symmetries[t.object].empty()) continue;
    const Pose s = canonical_symmetry(t.pose, symmetries[t.object]);
    for (Eigen::Vector3f& y : t.coordinates) y = coordinate_under(s, y.cast<double>()).cast<float>();
  }
  if (!listed.empty())
    sum.notes.push_back("symmetric objects (models_info.json) " + listed +
                        ": coordinates learnt at one canonical copy of each training pose");
  if (!shaped.empty())
    sum.notes.push_back("objects whose shapes have symmetries " + shaped +
                        ": coordinates learnt at one canonical copy of each training pose under the shape's turns");
}

/// Step 1: the training scenes (and the desk scenes for the coordinate trees), and which features they support.
/// `composite`: the composite scene maker (built once by the caller, whose auto-context trees use it too), or null
/// for the rendered kinds.
TrainingSet training_scenes(const Dataset& dataset, const ForestParams& params, const Forest& f,
                            const CompositeScenes* composite, const std::function<void(std::size_t)>& done,
                            TrainingSummary& sum, std::string& channels) {
  bool all_coloured = true, any_coloured = false;
  TrainingSet set;
  if (composite) {
    const CompositeScenes& scenes = *composite;
    if (!scenes.orientation_reason().empty()) sum.notes.push_back(scenes.orientation_reason());
    all_coloured = scenes.all_coloured();
    any_coloured = scenes.any_coloured();
    set = composite_training_set(params, f, scenes, done);
  } else {
    for (const auto& [id, info] : dataset.models) {
      const Mesh m = read_ply(dataset.model_path(id));
      const bool c = has_vertex_colours(m);
      all_coloured = all_coloured && c;
      any_coloured = any_coloured || c;
    }
    set = rendered_training_set(dataset, params, f, done);
  }
  if (params.desk_scenes > 0 && params.coordinate_trees > 0) {
    // Synthetic desk scenes for the coordinate trees only: their object pixels, never their background.
    ForestParams desk = params;
    desk.scene_kind = "tabletop";
    desk.train_frames = params.desk_scenes;
    desk.seed = params.seed + 7777u;
    const std::size_t made = static_cast<std::size_t>(params.train_frames);
    TrainingSet d = rendered_training_set(dataset, desk, f, [&](std::size_t k) { done(made + k); });
    const std::size_t base = set.images.size();
    sum.desk_scenes = d.images.size();
    for (Truth& t : d.truths) {
      t.image += base;
      t.coordinates_only = true;
      set.truths.push_back(std::move(t));
    }
    for (TrainImage& im : d.images) set.images.push_back(std::move(im));
    set.background.resize(set.images.size());  // none of theirs
  }
  if (params.canonical_symmetries || params.canonical_shapes) canonical_coordinates(dataset, params, f, set, sum);
  channels = params.channels;
  if (channels == "auto") {
    channels = any_coloured ? "both" : "depth";
    if (!any_coloured) sum.notes.push_back("no mesh has vertex colours: depth features only");
    else if (!all_coloured)
      sum.notes.push_back("some meshes have no vertex colours: they are rendered in a random colour per instance, so "
                          "colour features learn nothing from them");
  }
  sum.scenes = set.images.size() - sum.desk_scenes;
  sum.channels = channels;
  return set;
}

/// Step 2: each tree's spec and samples: either every tree gives both outputs, or probability trees (on the class,
/// over object and background pixels) and coordinate trees (on the joint label, over object pixels only).
void plan_trees(const TrainingSet& set, const Forest& f, const ForestParams& params, const std::string& channels,
                std::vector<TreeSpec>& specs, std::vector<std::vector<Sample>>& samples, TrainingSummary& sum) {
  const bool split = params.coordinate_trees > 0;
  for (int t = 0; t < params.trees + (split ? params.coordinate_trees : 0); ++t) {
    TreeSpec spec;
    spec.seed = params.seed * 104729u + static_cast<unsigned>(t);
    spec.kinds = kinds_of(channels);
    spec.class_levels = params.class_levels;
    spec.max_offset = probe_reach(f, params.max_offset_mm);
    const bool coordinates = split && t >= params.trees;
    std::vector<Sample> s = draw_samples(set, f, params, params.seed * 7919u + static_cast<unsigned>(t), coordinates);
    if (split && !coordinates) {
      spec = probability_spec(params, f, channels, spec.seed);
    } else if (coordinates) {
      spec.role = Forest::Role::coordinates;
      spec.kinds = kinds_of(params.coordinate_channels);
      spec.class_levels = 0;
      s.erase(std::remove_if(s.begin(), s.end(), [](const Sample& x) { return x.cls == 0; }), s.end());
    }
    if (t == 0)
      for (const Sample& x : s) (x.cls ? sum.object_samples : sum.background_samples) += 1;
    specs.push_back(spec);
    samples.push_back(std::move(s));
  }
}

std::size_t sample_count(const std::vector<std::vector<Sample>>& samples) {
  std::size_t n = 0;
  for (const auto& s : samples) n += s.size();
  return n;
}

}  // namespace

Forest train_forest(const Dataset& dataset, const ForestParams& params,
                    const std::function<void(std::size_t, std::size_t)>& progress, TrainingSummary* summary) {
  check_params(dataset, params);
  TrainingSummary local;
  TrainingSummary& sum = summary ? *summary : local;
  Forest f = empty_forest(dataset, params);
  // Progress in samples settled in leaves; the scenes (made before any tree grows) weigh in as about 40 % of the
  // first guess, so that the bar moves while they are made.
  const bool desk = params.desk_scenes > 0 && params.coordinate_trees > 0;
  const bool context = params.context_trees > 0;
  // A context feature names its class in one byte.
  const bool with_context =
      context && params.coordinate_trees > 0 && params.scene_kind == "composite" && f.num_classes() <= 256;
  if (context && !with_context)
    sum.notes.push_back("no auto-context trees: they are grown on composite scenes over probability trees of their own "
                        "(--coordinate-trees > 0), for at most 255 objects");
  const std::size_t context_frames =
      with_context ? static_cast<std::size_t>(params.context_frames > 0 ? params.context_frames : params.train_frames) : 0;
  const std::size_t frames = static_cast<std::size_t>(params.train_frames) + (desk ? static_cast<std::size_t>(params.desk_scenes) : 0) +
                             context_frames;
  const std::size_t per_tree_guess = static_cast<std::size_t>(params.train_frames) *
                                     static_cast<std::size_t>(2 * params.pixels_per_instance + params.background_pixels);
  const std::size_t regrown = params.hard_negatives > 0 && params.scene_kind == "composite" ? static_cast<std::size_t>(params.trees) : 0;
  const std::size_t trees_grown =
      static_cast<std::size_t>(params.trees + params.coordinate_trees + (with_context ? params.context_trees : 0)) + regrown;
  const std::size_t scene_weight = std::max<std::size_t>(1, per_tree_guess * trees_grown * 2 / 3 / std::max<std::size_t>(1, frames));
  const std::size_t scene_units = frames * scene_weight;
  std::atomic<std::size_t> total{scene_units + per_tree_guess * trees_grown}, settled{0};
  std::mutex progress_mutex;
  auto report = [&](std::size_t done) {
    if (!progress) return;
    std::lock_guard<std::mutex> lock(progress_mutex);
    progress(std::min(done, total.load()), total.load());
  };
  std::atomic<std::size_t> context_scenes{0};  // the second layer's scenes, made after the first layer's trees
  const auto tick = [&] { report((frames - context_frames + context_scenes.load()) * scene_weight + settled.load()); };

  // 1. Training scenes. 2. The trees' samples. 3. The trees, in parallel.
  std::string channels;
  const bool composite = params.scene_kind == "composite";
  const BackgroundSet backgrounds =
      composite ? load_backgrounds(params.backgrounds, params.exclude_backgrounds) : BackgroundSet{};
  std::optional<CompositeScenes> scenes;  // the meshes and their resting poses, once for both layers
  if (composite) scenes.emplace(dataset, backgrounds, params.composite);
  TrainingSet set = training_scenes(dataset, params, f, scenes ? &*scenes : nullptr,
                                    [&](std::size_t k) { report(k * scene_weight); }, sum, channels);
  std::vector<TreeSpec> specs;
  std::vector<std::vector<Sample>> samples;
  plan_trees(set, f, params, channels, specs, samples, sum);
  // The regrown probability trees draw about as many samples again as the first ones.
  std::size_t regrow_guess = 0;
  for (std::size_t t = 0; t < specs.size() && regrown > 0; ++t)
    if (specs[t].role != Forest::Role::coordinates) regrow_guess += samples[t].size();
  const std::size_t context_guess = with_context ? per_tree_guess * static_cast<std::size_t>(params.context_trees) : 0;
  total = scene_units + sample_count(samples) + regrow_guess + context_guess;
  f.trees = grow_trees(set, std::move(samples), f, params, specs, settled, tick);

  // 4. Hard negatives: the probability trees grown again with their false positives on real backgrounds.
  if (params.hard_negatives > 0 && composite) {
    const std::size_t found = add_hard_negatives(set, f, backgrounds, dataset.camera, 2, params.hard_negatives,
                                                 params.seed * 31u + 7u, params.threads);
    sum.notes.push_back(std::to_string(found) + " false positives on the background frames trained again as background");
    std::vector<TreeSpec> again;
    std::vector<std::size_t> which;
    samples.clear();
    for (std::size_t t = 0; t < specs.size(); ++t) {
      if (specs[t].role == Forest::Role::coordinates) continue;
      again.push_back(specs[t]);
      again.back().seed += 1000003u;
      samples.push_back(draw_samples(set, f, params, params.seed * 7919u + static_cast<unsigned>(t) + 65537u));
      which.push_back(t);
    }
    total = total - regrow_guess + sample_count(samples);
    std::vector<Forest::Tree> grown = grow_trees(set, std::move(samples), f, params, again, settled, tick);
    for (std::size_t k = 0; k < which.size(); ++k) f.trees[which[k]] = std::move(grown[k]);
  }

  // 5. Auto-context: a second layer of probability trees that read the first one's probabilities.
  if (with_context) {
    std::vector<Forest::Tree> second = grow_context_trees(
        dataset, params, f, *scenes, backgrounds, channels,
        [&](std::size_t k) {
          context_scenes = std::min(k, context_frames);
          tick();
        },
        settled, tick);
    sum.notes.push_back(std::to_string(second.size()) + " auto-context trees on " + std::to_string(context_frames) +
                        " composite scenes of their own");
    for (Forest::Tree& t : second) f.trees.push_back(std::move(t));
  }
  report(total);
  return f;
}

}  // namespace pose
