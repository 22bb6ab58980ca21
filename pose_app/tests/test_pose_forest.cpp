// The object-coordinate forest: training on synthetic scenes, the forest file (round trip, malformed files),
// parallel prediction, and the train / predict / eval --predictor file commands.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <vector>


#include "learning/forest_features.hpp"
#include "pose/bop.hpp"
#include "pose/error.hpp"
#include "pose/experiment.hpp"
#include "pose/forest.hpp"
#include "pose/frame.hpp"
#include "pose/predictor.hpp"
#include "pose/render.hpp"
#include "pose/render_truth.hpp"
#include "pose/synth.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace pose;
using pose::test::kLmo;
using pose::test::process_dir;
using pose::test::run;

namespace {

/// Three real background frames of the shared ones (copied: loading all would cost seconds under the sanitizers).
const std::string& backgrounds() {
  static const std::string d = test::tiny_backgrounds(process_dir() / "backgrounds");
  return d;
}

ForestParams small_params() {
  ForestParams p;
  p.backgrounds = backgrounds();
  p.train_frames = 10;
  p.desk_scenes = 3;       // the coordinate trees see desk scenes too
  p.hard_negatives = 100;  // and the probability trees their false positives on the three backgrounds
  p.context_trees = 2;     // and a second layer reads the first one's probabilities
  p.max_depth = 10;
  p.features_per_node = 40;
  p.pixels_per_instance = 150;
  p.background_pixels = 300;
  p.threads = 2;
  p.seed = 3;
  p.work_dir = (process_dir() / "train").string();
  return p;
}

/// A small forest with auto-context trees, trained once for all the processes of this test executable: ctest runs
/// each test in a process of its own, and under the sanitizers one training takes minutes. The first process to
/// need it trains it and writes it beside the executable, under a name that holds the executable's size and time
/// (a rebuilt executable trains anew); the others wait on the lock and load it. Training is deterministic, so a
/// loaded forest is the one a training in this process would give.
const Forest& small_forest() {
  static const Forest f = [] {
    const fs::path exe = fs::read_symlink("/proc/self/exe");
    char stamp[64];
    std::snprintf(stamp, sizeof stamp, "%llx_%llx", static_cast<unsigned long long>(fs::file_size(exe)),
                  static_cast<unsigned long long>(fs::last_write_time(exe).time_since_epoch().count()));
    const fs::path cached = exe.parent_path() / ("small_forest_" + std::string(stamp) + ".forest");
    const std::string lock_path = cached.string() + ".lock";
    const int lock = ::open(lock_path.c_str(), O_CREAT | O_RDWR, 0644);
    if (lock < 0 || ::flock(lock, LOCK_EX) != 0) throw std::runtime_error(lock_path + ": cannot lock");
    Forest g;
    if (fs::exists(cached)) {
      g = Forest::load(cached.string());
    } else {
      g = train_forest(load_dataset(kLmo), small_params());
      for (const auto& e : fs::directory_iterator(exe.parent_path())) {  // the forests of earlier builds
        const std::string name = e.path().filename().string();
        if (name.rfind("small_forest_", 0) == 0 && name.find(stamp) == std::string::npos) fs::remove(e.path());
      }
      const std::string part = cached.string() + ".part";
      g.save(part);
      fs::rename(part, cached);
    }
    ::flock(lock, LOCK_UN);
    ::close(lock);
    return g;
  }();
  return f;
}

/// The same forest without its auto-context trees: the one-layer forest its first layer is.
Forest one_layer(const Forest& f) {
  Forest g = f;
  g.trees.erase(std::remove_if(g.trees.begin(), g.trees.end(), [](const Forest::Tree& t) { return t.role == Forest::Role::context; }),
                g.trees.end());
  return g;
}

/// Test scenes unlike the training ones (another seed).
const Dataset& test_scenes() {
  static const Dataset d = [] {
    SynthParams p;
    p.source = kLmo;
    p.out = (process_dir() / "test_scenes").string();
    p.kind = "composite";  // the kind the forest trains on (ForestParams::scene_kind), another seed
    p.backgrounds = backgrounds();
    p.frames = 3;
    p.seed = 99;
    synthesize(p);
    return load_dataset(p.out);
  }();
  return d;
}

std::string bytes_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}


}  // namespace

TEST(Forest, TrainsTreesWithValidLeavesThatSeparateObjectsFromBackground) {
  const Forest& f = small_forest();
  // Three for the probability, three for the coordinates, two of the second layer.
  ASSERT_EQ(f.trees.size(), 8u);
  EXPECT_EQ(f.objects, (std::vector<int>{1, 5, 6, 8, 9, 10, 11, 12}));
  EXPECT_FLOAT_EQ(f.colour_sigma, 1.5f);
  for (std::size_t k = 0; k < f.trees.size(); ++k) {
    const auto& t = f.trees[k];
    EXPECT_EQ(t.role, k < 3 ? Forest::Role::probability : k < 6 ? Forest::Role::coordinates : Forest::Role::context);
    ASSERT_GT(t.nodes.size(), 20u);
    std::size_t finite = 0, context_features = 0;
    for (const auto& m : t.modes) finite += m.allFinite();
    for (const auto& n : t.nodes) {
      if (n.kind != 3) continue;
      ++context_features;
      EXPECT_LT(n.c1, f.num_classes());
    }
    EXPECT_EQ(context_features > 0, t.role == Forest::Role::context) << "tree " << k;
    if (t.role != Forest::Role::coordinates) {
      EXPECT_EQ(finite, 0u);  // their coordinates are not asked for
    } else {
      EXPECT_GT(finite, t.modes.size() / 20);
      for (const auto& n : t.nodes) EXPECT_NE(n.kind, 0) << "a colour feature in a coordinate tree";
    }
    const std::size_t leaves = t.distribution.size() / f.num_classes();
    EXPECT_EQ(t.modes.size(), leaves * f.objects.size());
    for (std::size_t l = 0; l < leaves; ++l) {
      double sum = 0;
      for (std::size_t c = 0; c < f.num_classes(); ++c) sum += t.distribution[l * f.num_classes() + c];
      EXPECT_NEAR(sum, 1.0, 1e-5);
    }
    // Modes lie in (or near) their object's bounding box.
    for (std::size_t k = 0; k < t.modes.size(); ++k) {
      const auto& m = t.modes[k];
      if (!m.allFinite()) continue;
      const std::size_t o = k % f.objects.size();
      for (int a = 0; a < 3; ++a) {
        EXPECT_GE(m[a], f.box_min[o][a] - 1.0f);
        EXPECT_LE(m[a], f.box_min[o][a] + f.box_size[o][a] + 1.0f);
      }
    }
  }
  // On unseen synthetic scenes the objects' pixels get a much higher probability than the background's.
  const Dataset& d = test_scenes();
  const Scene s = load_scene(d, 1);
  OraclePredictor truth(d, OracleParams{});
  double on = 0, off = 0;
  std::size_t n_on = 0, n_off = 0;
  for (const auto& [im, sf] : s.frames) {
    const Frame frame = load_frame(d, s, im);
    std::vector<ObjectPrediction> pred;
    f.predict(frame, f.objects, pred, 1);
    for (const auto& p : pred) {
      const auto t = truth.truth(frame, p.obj_id);
      for (std::size_t i = 0; i < t.mask.pixels.size(); ++i) {
        if (frame.depth.pixels[i] == 0) continue;
        (t.mask.pixels[i] ? on : off) += p.probability.pixels[i];
        ++(t.mask.pixels[i] ? n_on : n_off);
      }
    }
  }
  ASSERT_GT(n_on, 1000u);
  EXPECT_GT(on / static_cast<double>(n_on), 5 * off / static_cast<double>(n_off));
}

TEST(Forest, AutoContextTreesNeedCompositeScenesAndCoordinateTreesAndAReach) {
  const Dataset lmo = load_dataset(kLmo);
  ForestParams p = small_params();
  p.context_offset_mm = 0;
  EXPECT_THROW(train_forest(lmo, p), std::invalid_argument);
  // Brachmann's trees on desk scenes (no first layer of probability trees alone, no real backgrounds): one layer,
  // and the summary says why.
  p = small_params();
  p.scene_kind = "tabletop";
  p.train_frames = 3;
  p.coordinate_trees = 0;
  p.max_depth = 6;
  TrainingSummary sum;
  const Forest f = train_forest(lmo, p, {}, &sum);
  EXPECT_EQ(f.trees.size(), 3u);
  for (const auto& t : f.trees) EXPECT_EQ(t.role, Forest::Role::both);
  EXPECT_TRUE(std::any_of(sum.notes.begin(), sum.notes.end(), [](const std::string& n) { return n.find("no auto-context") == 0; }));
}

namespace {

/// What the canonical-coordinate tests train: a few desk scenes, shallow trees, one layer.
ForestParams canonical_coordinate_params() {
  ForestParams p = small_params();
  p.scene_kind = "tabletop";
  p.train_frames = 3;
  p.desk_scenes = 0;
  p.context_trees = 0;
  p.max_depth = 6;
  return p;
}

/// The note of a training summary that starts with `start` (end() when there is none).
std::vector<std::string>::const_iterator note_starting(const TrainingSummary& s, const std::string& start) {
  return std::find_if(s.notes.begin(), s.notes.end(), [&](const std::string& n) { return n.find(start) == 0; });
}

/// Whether two forests' coordinate trees hold different leaf modes.
bool coordinate_modes_differ(const Forest& a, const Forest& b) {
  bool differ = a.trees.size() != b.trees.size();
  for (std::size_t t = 0; !differ && t < a.trees.size(); ++t)
    differ = a.trees[t].role == Forest::Role::coordinates && a.trees[t].modes != b.trees[t].modes;
  return differ;
}

}  // namespace

TEST(Forest, SymmetricObjectsLearnCanonicalCoordinatesWhenAsked) {
  // LM-O's eggbox (10) and glue (11) have a half-turn symmetry in models_info.json. Asked to, training says so and
  // takes their coordinates at the canonical copy of each pose (pose/symmetry.hpp, tested against brute force in
  // Symmetry.*), which changes what the coordinate trees learn; by default it trains on the coordinates as rendered.
  const Dataset lmo = load_dataset(kLmo);
  ForestParams p = canonical_coordinate_params();
  EXPECT_FALSE(p.canonical_symmetries);
  TrainingSummary with, without;
  const Forest rendered = train_forest(lmo, p, {}, &without);
  p.canonical_symmetries = true;
  const Forest canonical = train_forest(lmo, p, {}, &with);
  const auto note = [](const TrainingSummary& s) { return note_starting(s, "symmetric objects"); };
  EXPECT_EQ(note(without), without.notes.end());
  ASSERT_NE(note(with), with.notes.end());
  EXPECT_NE(note(with)->find("10, 11"), std::string::npos) << *note(with);
  ASSERT_EQ(canonical.trees.size(), rendered.trees.size());
  EXPECT_TRUE(coordinate_modes_differ(canonical, rendered));
}

TEST(Forest, ObjectsWhoseShapesHaveSymmetriesLearnCanonicalCoordinatesUnlessTold) {
  // ycbv-val lists no symmetries, but its can, boxes and mustard bottle have shape symmetries
  // (pose/shape_symmetry.hpp); by default training takes their coordinates at the canonical copy under those, and
  // says so; with canonical_shapes off it takes them as rendered.
  ForestParams p = canonical_coordinate_params();
  EXPECT_TRUE(p.canonical_shapes);
  const auto note = [](const TrainingSummary& s) { return note_starting(s, "objects whose shapes"); };
  const Dataset ycbv = load_dataset(pose::test::kYcbv);
  TrainingSummary with, without;
  const Forest canonical = train_forest(ycbv, p, {}, &with);
  p.canonical_shapes = false;
  const Forest rendered = train_forest(ycbv, p, {}, &without);
  EXPECT_EQ(note(without), without.notes.end());
  ASSERT_NE(note(with), with.notes.end());
  EXPECT_NE(note(with)->find("symmetries 1, 2, 3, 5, 8"), std::string::npos) << *note(with);
  EXPECT_TRUE(coordinate_modes_differ(canonical, rendered));
}

TEST(Forest, ProbabilityProbesSpreadOverTheirOctaves) {
  // The share of probability-tree split nodes whose probes all stay within a quarter of the reach: with every
  // feature reaching the whole 70 mm that is (1/4)^4 of the candidates, with three octaves below it two thirds (the
  // splits chosen among them favour far probes: 0 of 33 and 14 of 31 here).
  ForestParams p;
  p.backgrounds = backgrounds();
  p.train_frames = 4;
  p.desk_scenes = 0;
  p.hard_negatives = 0;
  p.max_depth = 6;
  p.features_per_node = 20;
  p.pixels_per_instance = 60;
  p.background_pixels = 150;
  p.threads = 2;
  p.probability_offset_mm = 70;
  p.trees = 2;
  p.coordinate_trees = 1;
  Dataset lmo = load_dataset(kLmo);  // the duck alone: one mesh's resting poses (seconds under the sanitizers)
  const auto duck = lmo.models.find(9);
  ASSERT_NE(duck, lmo.models.end());
  lmo.models = {*duck};
  const auto near_share = [&](float octaves) {
    p.probability_octaves = octaves;
    const Forest f = train_forest(lmo, p);
    const float reach = 70.0f * f.focal_length / 1000.0f, coordinate_reach = p.max_offset_mm * f.focal_length / 1000.0f;
    std::size_t splits = 0, near = 0;
    for (const Forest::Tree& t : f.trees)
      for (const Forest::Node& n : t.nodes) {
        if (n.kind == 2) continue;
        const float m = std::max({std::abs(n.o1x), std::abs(n.o1y), std::abs(n.o2x), std::abs(n.o2y)});
        if (t.role != Forest::Role::probability) {
          EXPECT_LE(m, coordinate_reach * 1.0001f);  // the coordinate trees keep their own reach
          continue;
        }
        EXPECT_LE(m, reach * 1.0001f);
        ++splits;
        near += m < reach / 4;
      }
    EXPECT_GT(splits, 20u);
    return static_cast<double>(near) / static_cast<double>(splits);
  };
  EXPECT_LT(near_share(0), 0.1);
  EXPECT_GT(near_share(3), 0.2);
  p.probability_octaves = 11;
  EXPECT_THROW(train_forest(lmo, p), std::invalid_argument);
}

TEST(Forest, ConcurrentTrainingsWithTheSameSeedDoNotShareTheirScratchFolder) {
  // Rendered scene kinds go through a folder of the temp dir; two runs at once (a job array on one node, the same
  // default seed) must each have their own, and both then train the same forest.
  ForestParams p;
  p.scene_kind = "tabletop";
  p.train_frames = 3;
  p.coordinate_trees = 0;
  p.desk_scenes = 0;
  p.hard_negatives = 0;
  p.max_depth = 6;
  p.features_per_node = 20;
  p.pixels_per_instance = 60;
  p.background_pixels = 60;
  p.threads = 1;
  const Dataset lmo = load_dataset(kLmo);
  Forest a, b;
  std::thread other([&] { b = train_forest(lmo, p); });
  a = train_forest(lmo, p);
  other.join();
  const std::string fa = (process_dir() / "concurrent_a.forest").string(), fb = (process_dir() / "concurrent_b.forest").string();
  a.save(fa);
  b.save(fb);
  EXPECT_EQ(bytes_of(fa), bytes_of(fb));
  EXPECT_GT(a.trees.at(0).nodes.size(), 1u);
}

TEST(Forest, PredictionIsTheSameOnAnyNumberOfThreadsAndEmptyWithoutDepth) {
  const Forest& f = small_forest();
  const Dataset& d = test_scenes();
  const Scene s = load_scene(d, 1);
  Frame frame = load_frame(d, s, s.frames.begin()->first);
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < frame.depth.width; ++x) frame.depth.at(x, y) = 0;  // a band without depth
  std::vector<ObjectPrediction> one, two, again;
  f.predict(frame, {5, 9}, one, 1);
  f.predict(frame, {5, 9}, two, 2);
  f.predict(frame, {5, 9}, again, 3);
  ASSERT_EQ(one.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(one[k].probability.pixels, two[k].probability.pixels);
    EXPECT_EQ(one[k].probability.pixels, again[k].probability.pixels);
    for (std::size_t i = 0; i < one[k].probability.pixels.size(); ++i) {
      const float p = one[k].probability.pixels[i];
      ASSERT_GE(p, 0.0f);
      ASSERT_LE(p, 1.0f);
      if (frame.depth.pixels[i] == 0) {
        ASSERT_EQ(p, 0.0f);
        for (const auto& c : one[k].coordinates.pixels[i]) ASSERT_FALSE(c.allFinite());
      }
    }
  }
  EXPECT_THROW(f.predict(frame, {2}, one, 1), std::invalid_argument);  // not trained for object 2
  // A frame whose depth scale makes every probe land millions of pixels away: probes read outside, nothing overflows.
  frame.camera.depth_scale = 1e-9;
  f.predict(frame, {5}, one, 2);
  for (float p : one[0].probability.pixels) ASSERT_TRUE(p >= 0.0f && p <= 1.0f);
}

TEST(Forest, AFrameWithoutColourIsNotedOnceWhenTheForestReadsColour) {
  const Dataset& d = test_scenes();
  const Scene s = load_scene(d, 1);
  Frame frame = load_frame(d, s, s.frames.begin()->first);
  ASSERT_TRUE(small_forest().reads_colour());  // trained on both channels
  Forest depth_only = small_forest();
  for (auto& t : depth_only.trees)
    for (auto& n : t.nodes)
      if (n.kind == 0) n.kind = 1;
  EXPECT_FALSE(depth_only.reads_colour());
  auto stderr_of = [&](ForestPredictor& p, const Frame& f) {
    std::vector<ObjectPrediction> out;
    testing::internal::CaptureStderr();
    p.predict_into(f, {5}, out);
    return testing::internal::GetCapturedStderr();
  };
  ForestPredictor colour(small_forest(), 1), depth(depth_only, 1);
  EXPECT_EQ(stderr_of(colour, frame), "");  // the frame has colour
  Frame grey = frame;
  grey.rgb = RgbImage{};
  const std::string first = stderr_of(colour, grey);
  EXPECT_NE(first.find("has no colour image"), std::string::npos) << first;
  EXPECT_EQ(stderr_of(colour, grey), "");  // once
  EXPECT_EQ(stderr_of(depth, grey), "");   // nothing to miss
}

namespace {
/// The first layer's class probabilities at (2u, 2v), as bytes: what the auto-context features read.
using ContextMap = std::vector<std::vector<std::uint8_t>>;

/// Brachmann's feature read plainly, as a reference for the optimised walk; `context`: the first layer's map.
float reference_response(const Forest::Node& n, const Frame& f, int x, int y, float scale = 1, const ContextMap* context = nullptr) {
  const float d = static_cast<float>(f.depth.at(x, y)) * static_cast<float>(f.camera.depth_scale) / 1000.0f / scale;
  const int x1 = x + static_cast<int>(std::lround(n.o1x / d)), y1 = y + static_cast<int>(std::lround(n.o1y / d));
  const int x2 = x + static_cast<int>(std::lround(n.o2x / d)), y2 = y + static_cast<int>(std::lround(n.o2y / d));
  auto inside = [&](int u, int v) { return u >= 0 && v >= 0 && u < f.depth.width && v < f.depth.height; };
  auto depth = [&](int u, int v) {
    if (!inside(u, v) || f.depth.at(u, v) == 0) return 10000.0f;
    return static_cast<float>(f.depth.at(u, v)) * static_cast<float>(f.camera.depth_scale);
  };
  auto colour = [&](int u, int v, int c) {
    if (!inside(u, v)) return 0.0f;
    const Rgb& p = f.rgb.at(u, v);
    return static_cast<float>(c == 0 ? p.r : c == 1 ? p.g : p.b);
  };
  if (n.kind == 3) {
    if (!context || !inside(x1, y1)) return 0.0f;
    return static_cast<float>((*context)[static_cast<std::size_t>((y1 / 2) * ((f.depth.width + 1) / 2) + x1 / 2)][n.c1]);
  }
  return n.kind == 1 ? depth(x1, y1) - depth(x2, y2) : colour(x1, y1, n.c1) - colour(x2, y2, n.c2);
}

std::size_t reference_leaf(const Forest::Tree& t, const Frame& f, int x, int y, float scale, const ContextMap* context) {
  std::size_t n = 0;
  while (t.nodes[n].kind != 2)
    n = static_cast<std::size_t>(t.nodes[n].child) + (reference_response(t.nodes[n], f, x, y, scale, context) < t.nodes[n].threshold ? 0 : 1);
  return static_cast<std::size_t>(t.nodes[n].child);
}

/// The product of the `role` trees' leaf distributions at (x, y), normalised.
std::vector<double> reference_probability(const Forest& forest, Forest::Role role, const Frame& f, int x, int y, float scale,
                                          const ContextMap* context) {
  std::vector<double> prod(forest.num_classes(), 1.0);
  for (const auto& t : forest.trees) {
    if (t.role != role) continue;
    const std::size_t leaf = reference_leaf(t, f, x, y, scale, context);
    for (std::size_t c = 0; c < forest.num_classes(); ++c) prod[c] *= t.distribution[leaf * forest.num_classes() + c];
  }
  double z = 0;
  for (double v : prod) z += v;
  for (double& v : prod) v /= z;
  return prod;
}

ContextMap reference_context(const Forest& forest, const Frame& f, float scale) {
  const int cw = (f.depth.width + 1) / 2, ch = (f.depth.height + 1) / 2;
  ContextMap map(static_cast<std::size_t>(cw * ch), std::vector<std::uint8_t>(forest.num_classes(), 0));
  for (int v = 0; v < ch; ++v)
    for (int u = 0; u < cw; ++u) {
      if (f.depth.at(2 * u, 2 * v) == 0) continue;
      const std::vector<double> p = reference_probability(forest, Forest::Role::probability, f, 2 * u, 2 * v, scale, nullptr);
      for (std::size_t c = 0; c < p.size(); ++c)
        map[static_cast<std::size_t>(v * cw + u)][c] = static_cast<std::uint8_t>(std::lround(255.0 * p[c]));
    }
  return map;
}
}  // namespace

TEST(Forest, PredictionEqualsAPlainWalkOfEveryTree) {
  const Dataset& d = test_scenes();
  const Scene s = load_scene(d, 1);
  const Frame frame = load_frame(d, s, s.frames.begin()->first);
  // The forest with and without its second layer; as trained; as if trained with a camera of half the focal length
  // (on this frame its probes then reach twice as far in pixels); and reading colour smoothed (then the plain walk
  // reads the smoothed image, at the half focal length blurred twice as far: the same length on the surface).
  for (const bool context : {false, true})
    for (const auto& [scale, sigma] :
         {std::pair{1.0f, 0.0f}, std::pair{2.0f, 0.0f}, std::pair{1.0f, 1.5f}, std::pair{2.0f, 1.5f}}) {
      Forest f = context ? small_forest() : one_layer(small_forest());
      f.focal_length /= scale;
      f.colour_sigma = sigma;
      Frame seen = frame;
      detail::smooth_colour(frame.rgb, sigma * (static_cast<float>(frame.camera.fx) / f.focal_length), seen.rgb);
      std::vector<ObjectPrediction> pred;
      f.predict(frame, f.objects, pred, 1);
      const ContextMap map = context ? reference_context(f, seen, scale) : ContextMap{};
      std::mt19937 rng(8);
      std::size_t checked = 0;
      for (int k = 0; k < 3000; ++k) {
        const int x = static_cast<int>(rng() % static_cast<unsigned>(frame.depth.width));
        const int y = static_cast<int>(rng() % static_cast<unsigned>(frame.depth.height));
        if (frame.depth.at(x, y) == 0) continue;
        ++checked;
        // The probability from the last layer's trees, the candidates from the first three that give coordinates.
        const std::vector<double> p = reference_probability(f, context ? Forest::Role::context : Forest::Role::probability,
                                                            seen, x, y, scale, context ? &map : nullptr);
        std::vector<std::pair<const Forest::Tree*, std::size_t>> coordinate_leaves;
        for (const auto& t : f.trees)
          if (t.role == Forest::Role::coordinates && coordinate_leaves.size() < 3)
            coordinate_leaves.emplace_back(&t, reference_leaf(t, seen, x, y, scale, nullptr));
        ASSERT_EQ(coordinate_leaves.size(), 3u);
        for (std::size_t o = 0; o < f.objects.size(); ++o) {
          ASSERT_NEAR(pred[o].probability.at(x, y), p[o + 1], 1e-5) << "pixel " << x << "," << y << (context ? ", auto-context" : "");
          for (std::size_t t = 0; t < coordinate_leaves.size(); ++t) {
            const auto& want = coordinate_leaves[t].first->modes[coordinate_leaves[t].second * f.objects.size() + o];
            const auto& got = pred[o].coordinates.at(x, y)[t];
            if (want.allFinite())
              ASSERT_EQ(got, want);
            else
              ASSERT_FALSE(got.allFinite());
          }
        }
      }
      EXPECT_GT(checked, 1000u);
    }
}

// consensus_candidates: the modes most others lie within the radius of, ties in order; NaN where too few are finite.
TEST(Forest, ConsensusCandidatesAreTheModesMostOthersAgreeWith) {
  const Eigen::Vector3f a(10, 20, 30), b(60, 0, 0), c(0, -50, 5), nan = Eigen::Vector3f::Constant(std::nanf(""));
  const std::vector<Eigen::Vector3f> modes{b, a, nan, a + Eigen::Vector3f(1, 0, 0), c, a + Eigen::Vector3f(0, 2, 0)};
  const Candidates near = consensus_candidates(modes.data(), modes.size(), 5);
  EXPECT_EQ(near[0], a);  // a and its two neighbours have two votes each, b and c none
  EXPECT_EQ(near[1], modes[3]);
  EXPECT_EQ(near[2], modes[5]);
  const Candidates apart = consensus_candidates(modes.data(), modes.size(), 0.5f);
  EXPECT_EQ(apart[0], b);  // no votes: the finite modes in order
  EXPECT_EQ(apart[1], a);
  EXPECT_EQ(apart[2], modes[3]);
  const std::vector<Eigen::Vector3f> two{nan, c, nan, b};
  const Candidates few = consensus_candidates(two.data(), two.size(), 100);
  EXPECT_EQ(few[0], c);
  EXPECT_EQ(few[1], b);
  EXPECT_FALSE(few[2].allFinite());
}

// With more coordinate trees than candidates and a consensus radius, every pixel's candidates are
// consensus_candidates of all the coordinate trees' modes there; without a radius, the first three trees' as ever.
TEST(Forest, PredictionWithConsensusTakesTheCandidatesOfAllCoordinateTrees) {
  const Dataset& d = test_scenes();
  const Scene s = load_scene(d, 1);
  const Frame whole = load_frame(d, s, s.frames.begin()->first);
  // The middle quarter of the frame (the camera's principal point moved with it): a sixteenth of the work.
  Frame frame = whole;
  const int x0 = whole.depth.width * 3 / 8, y0 = whole.depth.height * 3 / 8, w = whole.depth.width / 4,
            h = whole.depth.height / 4;
  frame.camera.width = w;
  frame.camera.height = h;
  frame.camera.cx -= x0;
  frame.camera.cy -= y0;
  frame.depth = filled_image<std::uint16_t>(w, h, 0);
  frame.rgb = filled_image(w, h, Rgb{});
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      frame.depth.at(x, y) = whole.depth.at(x0 + x, y0 + y);
      frame.rgb.at(x, y) = whole.rgb.at(x0 + x, y0 + y);
    }
  derive_geometry(frame);  // the points and normals of the crop, not of the whole frame
  Forest f = one_layer(small_forest());
  std::vector<Forest::Tree> copies;
  for (const Forest::Tree& t : f.trees)
    if (t.role == Forest::Role::coordinates) {
      copies.push_back(t);
      for (Eigen::Vector3f& m : copies.back().modes) m += Eigen::Vector3f(3, 0, 0);  // another tree's modes, 3 mm off
    }
  ASSERT_EQ(copies.size(), 3u);
  f.trees.insert(f.trees.end(), copies.begin(), copies.end());
  ASSERT_EQ(f.coordinate_tree_count(), 6u);
  std::vector<ObjectPrediction> plain, agreed;
  f.predict(frame, f.objects, plain, 1);
  f.predict(frame, f.objects, agreed, 1, 10);
  std::mt19937 rng(3);
  std::size_t checked = 0, changed = 0;
  for (int k = 0; k < 600; ++k) {
    const int x = static_cast<int>(rng() % static_cast<unsigned>(frame.depth.width));
    const int y = static_cast<int>(rng() % static_cast<unsigned>(frame.depth.height));
    if (frame.depth.at(x, y) == 0) continue;
    ++checked;
    std::vector<std::size_t> leaves;
    for (const auto& t : f.trees)
      if (t.role == Forest::Role::coordinates) leaves.push_back(reference_leaf(t, frame, x, y, 1.0f, nullptr));
    for (std::size_t o = 0; o < f.objects.size(); ++o) {
      std::vector<Eigen::Vector3f> modes;
      std::size_t j = 0;
      for (const auto& t : f.trees)
        if (t.role == Forest::Role::coordinates) modes.push_back(t.modes[leaves[j++] * f.objects.size() + o]);
      const Candidates want = consensus_candidates(modes.data(), modes.size(), 10);
      const Candidates& got = agreed[o].coordinates.at(x, y);
      for (int c = 0; c < kCandidates; ++c) {
        if (want[c].allFinite())
          ASSERT_EQ(got[c], want[c]) << "pixel " << x << "," << y;
        else
          ASSERT_FALSE(got[c].allFinite());
        const Eigen::Vector3f& first = plain[o].coordinates.at(x, y)[c];
        if (first.allFinite()) {
          ASSERT_EQ(first, modes[static_cast<std::size_t>(c)]);  // without a radius, tree c's mode
        }
        changed += first.allFinite() != got[c].allFinite() || (first.allFinite() && first != got[c]);
      }
      ASSERT_EQ(agreed[o].probability.at(x, y), plain[o].probability.at(x, y));
    }
  }
  EXPECT_GT(checked, 300u);
  EXPECT_GT(changed, 0u);
}

TEST(Forest, ColourSmoothingKeepsAFlatImageAndReachesAtMostAcrossTheImage) {
  // A flat colour stays itself under any blur; a two-colour image blurred far beyond its size (a forest used on a
  // camera of far longer focal length) is smoothed by a kernel as wide as the image, not by one of 2.5 sigma.
  RgbImage flat = filled_image<Rgb>(9, 5, Rgb{40, 120, 200}), out;
  for (const float sigma : {0.0f, 1.5f, 30.0f, 1e30f}) {
    detail::smooth_colour(flat, sigma, out);
    ASSERT_EQ(out.pixels.size(), flat.pixels.size());
    for (const Rgb& p : out.pixels) EXPECT_TRUE(p.r == 40 && p.g == 120 && p.b == 200) << sigma;
  }
  RgbImage halves = flat;
  for (int y = 0; y < 5; ++y)
    for (int x = 5; x < 9; ++x) halves.at(x, y) = Rgb{0, 0, 0};
  detail::smooth_colour(halves, 1e30f, out);
  // Uniform weights over x - 9 ... x + 9, borders clamped: at x = 0 the window holds 14 bright and 5 dark pixels,
  // at x = 8 6 bright and 13 dark.
  EXPECT_EQ(out.at(0, 0).r, static_cast<std::uint8_t>(std::lround(40.0 * 14 / 19)));
  EXPECT_EQ(out.at(8, 4).r, static_cast<std::uint8_t>(std::lround(40.0 * 6 / 19)));
}

TEST(PredictionQuality, CountsInliersTheirPatchesAndStageOnesRingPartners) {
  // A 12 x 12 image (6 x 6 nodes of 2 x 2 pixels), every pixel visible, true coordinate 0, candidates far away.
  ObjectPrediction p;
  p.probability = filled_image<float>(12, 12, 0.0f);
  const Eigen::Vector3f far(100, 0, 0), nan = Eigen::Vector3f::Constant(std::nanf(""));
  p.coordinates = filled_image<Candidates>(12, 12, Candidates{far, far, nan});
  const auto visible = filled_image<std::uint8_t>(12, 12, 1);
  const auto truth = filled_image<Eigen::Vector3f>(12, 12, Eigen::Vector3f::Zero());
  const auto put = [&](int x, int y, float mm) { p.coordinates.at(x, y)[1] = Eigen::Vector3f(mm, 0, 0); };
  put(0, 0, 1);   // node (0, 0); with (1, 1) and (2, 1) one 8-connected patch
  put(1, 1, 4);
  put(2, 1, 2);   // node (1, 0): the nearest neighbour of (0, 0) and (2, 0), not in their ring
  put(4, 0, 3);   // node (2, 0): in the ring of (0, 0) (dx 2), a patch of its own
  put(11, 11, 0); // node (5, 5): far from all
  put(6, 6, 8);   // within 1 cm, not 5 mm
  p.probability.at(0, 0) = 0.9f;
  const PredictionQuality q = prediction_quality(p, visible, truth);
  EXPECT_EQ(q.visible, 144u);
  EXPECT_EQ(q.predicted, 1u);
  EXPECT_EQ(q.with_inlier, 6u);
  EXPECT_EQ(q.with_true, 5u);
  EXPECT_EQ(q.true_patches, 3u);
  EXPECT_EQ(q.true_nodes, 4u);
  EXPECT_EQ(q.ring_partners, 2u);  // (0, 0) and (2, 0), each counted for both
  EXPECT_DOUBLE_EQ(q.patch_pixels(), 5.0 / 3);
  EXPECT_DOUBLE_EQ(q.ring_support(), 0.5);
  EXPECT_EQ(q.with_true_image, 5u);  // without symmetries, the same as with_true
  PredictionQuality sum = q;
  sum.add(q);
  EXPECT_EQ(sum.ring_partners, 4u);
  EXPECT_DOUBLE_EQ(sum.ring_support(), 0.5);
  EXPECT_EQ(sum.with_true_image, 10u);
  // A half turn about the axis x = 50 (parallel to z): the far candidates (100, 0, 0) are the truth's image there,
  // so every pixel is an inlier up to the symmetry, and only the five as before to the truth itself.
  Symmetries half;
  half.discrete.push_back(Pose{Eigen::Vector3d(-1, -1, 1).asDiagonal(), Eigen::Vector3d(100, 0, 0)});
  const PredictionQuality qs = prediction_quality(p, visible, truth, 10.0f, &half);
  EXPECT_EQ(qs.with_true, 5u);
  EXPECT_EQ(qs.with_true_image, 144u);
  EXPECT_DOUBLE_EQ(qs.true_image_ratio(), 1.0);
  EXPECT_EQ(qs.true_patches, 3u);
  EXPECT_EQ(qs.on_other_object, 0u);  // no other object given
  // Only the top-left quarter is the object's; p > 0.5 on the left half, another object on the bottom half.
  // False positives: the bottom-left quarter (36, on the other object) and one pixel on neither.
  auto quarter = filled_image<std::uint8_t>(12, 12, 0), other = quarter;
  for (int y = 0; y < 12; ++y)
    for (int x = 0; x < 12; ++x) {
      if (x < 6) p.probability.at(x, y) = 0.9f;
      if (x < 6 && y < 6) quarter.at(x, y) = 1;
      if (y >= 6) other.at(x, y) = 1;
    }
  p.probability.at(11, 0) = 0.6f;  // a false positive on neither
  const PredictionQuality qo = prediction_quality(p, quarter, truth, 10.0f, nullptr, &other);
  EXPECT_EQ(qo.predicted, 73u);
  EXPECT_EQ(qo.true_positive, 36u);
  EXPECT_EQ(qo.on_other_object, 36u);
  EXPECT_DOUBLE_EQ(qo.confusion(), 36.0 / 37);
  // The object's own pixels may be in that mask too (predict passes one mask of every object): the same count.
  auto every = other;
  for (std::size_t i = 0; i < every.pixels.size(); ++i) every.pixels[i] |= quarter.pixels[i];
  EXPECT_EQ(prediction_quality(p, quarter, truth, 10.0f, nullptr, &every).on_other_object, 36u);
  PredictionQuality two = qo;
  two.add(qo);
  EXPECT_EQ(two.on_other_object, 72u);
  const auto smaller = filled_image<std::uint8_t>(6, 6, 0);
  EXPECT_THROW(prediction_quality(p, quarter, truth, 10.0f, nullptr, &smaller), std::invalid_argument);
}

TEST(RenderTruth, ReplacesDepthOrColourOnlyAtTheObjectsVisiblePixels) {
  const Dataset lmo = load_dataset(kLmo);
  const Scene scene = load_scene(lmo, 2);
  const Frame real = load_frame(lmo, scene, 3);
  const std::vector<GtInstance>& gt = scene.frames.at(3).gt;
  OraclePredictor truth(lmo, OracleParams{});
  std::map<int, Image<std::uint8_t>> masks;
  std::map<int, Mesh> meshes;
  for (const GtInstance& g : gt) {
    masks[g.obj_id] = truth.truth(real, g.obj_id).mask;
    meshes[g.obj_id] = read_ply(lmo.model_path(g.obj_id));
  }
  // Only the most visible object is replaced.
  const GtInstance& g = *std::max_element(gt.begin(), gt.end(), [&](const GtInstance& a, const GtInstance& b) {
    return std::count(masks.at(a.obj_id).pixels.begin(), masks.at(a.obj_id).pixels.end(), 1) <
           std::count(masks.at(b.obj_id).pixels.begin(), masks.at(b.obj_id).pixels.end(), 1);
  });
  const int one = g.obj_id;
  const auto mesh = [&](int id) -> const Mesh& { return meshes.at(id); };
  const auto visible = [&](int id) -> const Image<std::uint8_t>* { return id == one ? &masks.at(id) : nullptr; };
  RenderOptions ro;
  ro.coordinates = false;
  const Rendering r = render(meshes.at(one), g.pose, real.camera, ro);
  const auto same_rgb = [](const Rgb& a, const Rgb& b) { return a.r == b.r && a.g == b.g && a.b == b.b; };
  for (const char* what : {"depth", "depth-sensor", "colour", "both"}) {
    const TruthRendering t = parse_truth_rendering(what);
    Frame f = real;
    render_truth(f, gt, mesh, visible, t);
    std::size_t replaced = 0, measured = 0, near = 0, noisy = 0;
    for (std::size_t i = 0; i < f.depth.pixels.size(); ++i) {
      const bool chosen = masks.at(one).pixels[i] && r.mask.pixels[i];
      if (!chosen || !t.depth) {
        ASSERT_EQ(f.depth.pixels[i], real.depth.pixels[i]) << what << " pixel " << i;
      }
      if (!chosen || !t.colour) {
        ASSERT_TRUE(same_rgb(f.rgb.pixels[i], real.rgb.pixels[i])) << what << " pixel " << i;
      }
      if (!chosen) continue;
      ++replaced;
      const float clean = r.depth.pixels[i];
      if (t.depth && !t.sensor) {
        EXPECT_NEAR(f.depth.pixels[i], clean, 0.5f) << what;
      }
      if (t.sensor && f.depth.pixels[i] > 0) {  // noise and quantisation; edges take a neighbour's depth
        ++measured;
        near += std::abs(f.depth.pixels[i] - clean) <= 30.0f;
        noisy += std::abs(f.depth.pixels[i] - clean) > 0.5f;
      }
    }
    EXPECT_GT(replaced, 2000u) << what;
    if (t.sensor) {
      EXPECT_GT(measured, replaced / 2) << what;
      EXPECT_GT(near, measured * 9 / 10) << what;
      EXPECT_GT(noisy, measured / 4) << what;
    }
    ASSERT_EQ(f.points.pixels.size(), f.depth.pixels.size());  // the geometry follows the new depth
  }
  Frame untouched = real;
  render_truth(untouched, gt, mesh, visible, parse_truth_rendering("none"));
  EXPECT_EQ(untouched.depth.pixels, real.depth.pixels);
  EXPECT_THROW(parse_truth_rendering("normals"), std::invalid_argument);
}

TEST(ForestFile, RoundTripsAndRejectsTruncatedForeignAndCorruptFiles) {
  const Forest& f = small_forest();
  const std::string path = (process_dir() / "small.forest").string();
  f.save(path);
  const Forest g = Forest::load(path);
  ASSERT_EQ(g.trees.size(), f.trees.size());
  EXPECT_EQ(g.objects, f.objects);
  EXPECT_EQ(g.focal_length, f.focal_length);
  EXPECT_FLOAT_EQ(f.focal_length, 572.4114f);  // LM-O's camera
  for (std::size_t t = 0; t < f.trees.size(); ++t) {
    ASSERT_EQ(g.trees[t].nodes.size(), f.trees[t].nodes.size());
    EXPECT_EQ(g.trees[t].distribution, f.trees[t].distribution);
    for (std::size_t k = 0; k < f.trees[t].nodes.size(); ++k) {
      EXPECT_EQ(g.trees[t].nodes[k].child, f.trees[t].nodes[k].child);
      EXPECT_EQ(g.trees[t].nodes[k].threshold, f.trees[t].nodes[k].threshold);
    }
  }
  const std::string bytes = bytes_of(path);
  const std::string bad = (process_dir() / "bad.forest").string();
  auto rejects = [&](const std::string& content, const std::string& what) {
    std::ofstream(bad, std::ios::binary) << content;
    test::expect_rejected([&] { Forest::load(bad); }, bad, what);
  };
  rejects("", "no GMFOREST header");
  rejects("POSEPRED\x01\x00\x00\x00", "no GMFOREST header");
  std::string v = bytes;
  v[8] = 7;
  rejects(v, "version 7");
  rejects(bytes + "junk", "bytes after the last tree");
  for (std::size_t cut : {std::size_t{10}, std::size_t{14}, std::size_t{40}, bytes.size() / 3, bytes.size() - 1})
    rejects(bytes.substr(0, cut), "");
  // The first tree's role byte, then its first node: a child pointing back at itself would make traversal loop
  // forever.
  const std::size_t objects_bytes = 4 + 4 + 4 + 4 + f.objects.size() * (4 + 24);  // version, focal, sigma, count
  const std::size_t first_role = 8 + objects_bytes + 4 + 8, first_node = first_role + 1;
  std::string role = bytes;
  role[first_role] = 9;
  rejects(role, "unknown role");
  std::string cyc = bytes;
  const std::int32_t zero = 0;
  std::memcpy(&cyc[first_node + 3], &zero, 4);
  rejects(cyc, "not after the node");
  std::string nan = bytes;
  const float q = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&nan[first_node + 7], &q, 4);
  rejects(nan, "non-finite");
  // A version 1 file (no role bytes) is read with every tree giving both outputs.
  {
    const Forest plain = one_layer(f);  // version 1 had no auto-context trees
    const std::string one = (process_dir() / "one_layer.forest").string();
    plain.save(one);
    const std::string bytes = bytes_of(one);
    std::string v1 = bytes.substr(0, 12) + bytes.substr(20, first_role - 20);  // without focal length and sigma
    v1[8] = 1;
    std::size_t at = first_role;
    const std::size_t C = f.num_classes();
    for (std::size_t t = 0; t < plain.trees.size(); ++t) {
      if (t > 0) {
        v1 += bytes.substr(at, 8);  // the tree's node and leaf counts
        at += 8;
      }
      ++at;  // its role byte, left out
      const std::size_t leaves = plain.trees[t].distribution.size() / C;
      const std::size_t body = plain.trees[t].nodes.size() * 27 + leaves * C * 4 + leaves * (C - 1) * 12;
      v1 += bytes.substr(at, body);
      at += body;
    }
    ASSERT_EQ(at, bytes.size());
    std::ofstream(bad, std::ios::binary) << v1;
    const Forest old = Forest::load(bad);
    ASSERT_EQ(old.trees.size(), plain.trees.size());
    EXPECT_EQ(old.focal_length, 0.0f);
    for (const auto& t : old.trees) EXPECT_EQ(t.role, Forest::Role::both);
  }
  // Auto-context trees: their features read a class the forest has, only they have context features, and they need
  // the first layer they read.
  const auto rejects_forest = [&](const Forest& g, const std::string& what) {
    g.save(bad);
    test::expect_rejected([&] { Forest::load(bad); }, bad, what);
  };
  const auto first_split = [](Forest::Tree& t) -> Forest::Node& {
    return *std::find_if(t.nodes.begin(), t.nodes.end(), [](const Forest::Node& n) { return n.kind != 2; });
  };
  {
    Forest g = f;
    Forest::Node& n = first_split(g.trees[0]);
    n.kind = 3;
    n.c1 = 1;
    n.c2 = 0;
    rejects_forest(g, "a context feature outside an auto-context tree");
  }
  {
    Forest g = f;
    Forest::Node& n = first_split(g.trees.back());
    n.kind = 3;
    n.c1 = static_cast<std::uint8_t>(f.num_classes());
    rejects_forest(g, "context class out of range");
  }
  {
    Forest g = f;
    for (int t = 0; t < 3; ++t) g.trees[static_cast<std::size_t>(t)].role = Forest::Role::coordinates;
    rejects_forest(g, "without the probability trees they read");
  }
  {
    Forest g = f;
    g.focal_length = 1e-22f;  // would scale every probe offset by 1e25
    rejects_forest(g, "focal length");
  }
  // Random corruption: every file either loads or is rejected with a DataError, nothing else (and, under the
  // sanitizers, no out-of-bounds read).
  std::mt19937 rng(5);
  for (int k = 0; k < 200; ++k) {
    std::string c = bytes;
    for (int j = 0; j < 3; ++j) c[std::uniform_int_distribution<std::size_t>(0, c.size() - 1)(rng)] = static_cast<char>(rng());
    std::ofstream(bad, std::ios::binary) << c;
    try {
      const Forest h = Forest::load(bad);
      std::vector<ObjectPrediction> out;
      Frame tiny;
      tiny.depth.width = tiny.depth.height = 8;
      tiny.depth.pixels.assign(64, 900);
      tiny.camera.width = tiny.camera.height = 8;
      h.predict(tiny, h.objects.empty() ? std::vector<int>{} : std::vector<int>{h.objects[0]}, out, 1);
    } catch (const DataError&) {
    }
  }
}

TEST(Cli, TrainPredictAndEvalWithPredictionFiles) {
  const std::string exe = POSE_APP_EXE, dir = (process_dir() / "cli").string();
  fs::create_directories(dir);
  int rc = 0;
  const std::string forest = dir + "/f.forest";
  const std::string train = run(exe + " train --dataset " + kLmo + " --backgrounds " + backgrounds() + " --out " + forest +
                                    " --frames 4 --desk-scenes 2 --hard-negatives 20 --depth 6 --features 20 --seed 2 --threads 2", &rc);
  ASSERT_EQ(rc, 0) << train;
  EXPECT_NE(train.find("trained 6 trees"), std::string::npos) << train;
  const Dataset& d = test_scenes();
  const std::string pred = run(exe + " predict --dataset " + d.root + " --forest " + forest + " --out " + dir +
                                   "/pred --oracle-patch 16", &rc);
  ASSERT_EQ(rc, 0) << pred;
  EXPECT_NE(pred.find("inliers < 1 cm"), std::string::npos) << pred;
  EXPECT_NE(pred.find("  oracle 16"), std::string::npos) << pred;  // the oracle's layout beside the forest's
  EXPECT_TRUE(fs::exists(prediction_path(dir + "/pred", 1, 0, 5)));
  const std::string ev = run(exe + " eval --dataset " + d.root + " --predictor file --predictions " + dir +
                                 "/pred --objects 5 --overlay-every 0 --out " + dir + "/eval", &rc);
  ASSERT_EQ(rc, 0) << ev;
  EXPECT_NE(ev.find("CRF pipeline"), std::string::npos) << ev;
  const std::string forest_eval = run(exe + " eval --dataset " + d.root + " --predictor forest --forest " + forest +
                                          " --objects 5 --overlay-every 0 --shard 0/3 --out " + dir + "/eval2", &rc);
  ASSERT_EQ(rc, 0) << forest_eval;
  const std::string missing = run(exe + " eval --dataset " + d.root + " --predictor forest --out " + dir + "/e3", &rc);
  EXPECT_NE(rc, 0);
  EXPECT_NE(missing.find("--forest"), std::string::npos) << missing;
  std::ofstream(dir + "/broken.forest") << "GMFOREST";
  const std::string broken = run(exe + " eval --dataset " + d.root + " --predictor forest --forest " + dir + "/broken.forest --out " + dir + "/e4", &rc);
  EXPECT_NE(rc, 0);
  EXPECT_NE(broken.find("broken.forest"), std::string::npos) << broken;
}
