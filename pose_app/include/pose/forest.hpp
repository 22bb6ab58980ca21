#pragma once
// The object-coordinate random forest of Brachmann et al. (ECCV 2014), the seed paper's stage one predictor.
//
// Features (depth-normalised, so metric): at pixel p with depth d(p) in metres, two probes p + o1 / d(p) and
// p + o2 / d(p) with random offsets o (pixel x metres at the training camera's focal length f_train; on a frame of
// focal length f the offsets are scaled by f / f_train, so a probe reaches as far on the surface whatever the
// camera), and
//   colour:  I(probe1, c1) - I(probe2, c2)   random channels c1, c2 of R, G, B (0 outside the image)
//   depth:   D(probe1) - D(probe2)           mm (a probe outside the image or without depth reads 10 m)
//   context: P1(probe1, c1)                  the first layer's probability of class c1 there, times 255 (second
//                                            layer only; 0 outside the image or without depth)
// A split node tests feature < threshold. Training maximises the information gain (Shannon entropy) of the joint
// label: background, or (object c, cell of c's bounding box on a cells^3 grid). A leaf stores the distribution of
// the classes (the objects and background, +1 pseudo-count each) of its training pixels and, per object, the main
// mode (mean-shift, Gaussian kernel) of their object coordinates.
//
// Prediction: per pixel with depth and per tree one leaf; p_c(i) = prod_t p_t(c) / sum_c' prod_t p_t(c') over the
// objects and background, as in the paper; tree t's coordinate candidate for object c is its leaf's mode for c.
// With auto-context trees the product runs over them, and P1, the first layer's p_c for every class, is computed
// first at every second pixel of every second row (a probe reads the nearest such pixel up and left of it).
//
// Training data (train_forest): by default composite scenes (pose/composite.hpp): the dataset's models rendered
// into real RGB-D frames of cluttered scenes that show none of them, resting on the frames' surfaces, occluded by
// pieces of other real frames, through a sensor model. Object pixels come from the renderings, background pixels
// from the real frames. The synthetic desk scenes (tabletop) and random poses over a plane remain as scene kinds.
// No test frame and no test ground truth is used. Meshes without vertex colour: when none has colour the forest uses
// depth features only (channels "auto"); when some have, colour features stay and the colourless objects are
// rendered in a random colour per instance, so that colour tells nothing about them.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <set>
#include <string>
#include <vector>

#include "pose/bop.hpp"
#include "pose/composite.hpp"
#include "pose/frame.hpp"
#include "pose/predictor.hpp"

namespace pose {

struct ForestParams {
  int trees = 3;
  int max_depth = 18;
  int min_samples_leaf = 20;
  int features_per_node = 200;      ///< candidate features tried at a node
  int thresholds_per_feature = 10;  ///< candidate thresholds per feature, drawn from the responses
  int split_samples = 1500;         ///< samples a node uses to choose its split (all samples are then split)
  /// The probes' reach on the surface, mm: offsets up to max_offset_mm x f_train / 1000 pixel x metres (17.5 mm is
  /// 10 px at 1 m with LM-O's camera, the reach chosen on synthetic validation scenes).
  float max_offset_mm = 17.5f;
  /// With coordinate trees: the probability trees' reach, mm (0: max_offset_mm).
  float probability_offset_mm = 0;
  /// With coordinate trees: each probability-tree feature reaches r = R 2^-u, u uniform in [0, octaves], R the
  /// probability trees' reach (0: every feature up to R). Near probes stay as common as far ones, so a far reach adds
  /// the object's outline and surroundings to what a pixel's own surface says.
  float probability_octaves = 0;
  /// Colour smoothing (Forest::colour_sigma), pixels at the training camera: real textures are sharper than meshes'
  /// vertex colours, and a sensor's colour noisier than a render's; both read alike once blurred.
  float colour_sigma = 1.5f;
  int cells = 5;                    ///< bounding-box cells per axis of the joint label
  /// Levels from the root that split on the class alone (which object, or background), before the joint label:
  /// the joint label's entropy is mostly the cells', so without these the trees spend little on telling objects
  /// from a real background.
  int class_levels = 0;
  /// Separate trees for the two outputs: `trees` trees give the object probability (split on the class alone, over
  /// object and background pixels) and `coordinate_trees` the coordinates (split on the joint label, over object
  /// pixels only, with features reading coordinate_channels). 0: every tree gives both, as Brachmann et al.'s.
  int coordinate_trees = 3;
  std::string coordinate_channels = "depth";
  /// With coordinate trees: this many synthetic desk scenes (the tabletop kind, objects standing as `composite`
  /// says) whose object pixels train the coordinate trees too, never the probability trees.
  int desk_scenes = 300;
  /// Composite scenes: after growing, up to this many of the probability trees' false positives (p_c > 0.5) on each
  /// of two random views of every background frame become background samples, and those trees grow again with them
  /// (bootstrapping). 0: none.
  int hard_negatives = 300;
  /// Auto-context (Tu 2008; Brachmann et al. 2016): this many probability trees of a second layer whose features
  /// read, besides colour and depth, the first layer's class probabilities around the pixel (Forest's context
  /// features), grown on composite scenes of their own so that the first layer's probabilities there are as
  /// uncertain as on a new frame. Their p_c replaces the first layer's. 0 (the default): one layer; with 3 the
  /// held-out composite scenes gain poses and the real frames' segmentation improves, but the real LM-O frame loses
  /// poses (docs/pose_app.md, Findings).
  int context_trees = 0;
  int context_frames = 0;  ///< the composite scenes of the auto-context trees (0: as many as train_frames)
  /// The context features' reach on the surface, mm: an object's neighbourhood rather than a pixel's.
  float context_offset_mm = 50;
  float meanshift_bandwidth_mm = 20;
  /// Objects with symmetries in models_info.json: take each training instance's coordinates at the canonical copy of
  /// its pose (pose/symmetry.hpp), so that one appearance teaches one coordinate. Off by default: the leaves'
  /// mean-shift modes already settle on one of the copies, so measured up to the symmetry the coordinates are no
  /// better with it; the poses gain on held-out scenes and lose on the real LM-O frame (docs/pose_app.md, Findings).
  bool canonical_symmetries = false;
  /// The same, on by default, for the objects without symmetries in models_info.json whose shapes have some (a box's
  /// half turns, a can's turns about its axis; pose/shape_symmetry.hpp): the depth-only coordinate trees cannot tell
  /// such copies apart, and stage three's shape copies pick the turn by colour (StageThreeParams::shape_copies). On
  /// YCB-Video it gains poses on held-out scenes and on the real frames; LM-O's objects have no such symmetries
  /// (docs/pose_app.md, Findings).
  bool canonical_shapes = true;
  // Training data.
  int train_frames = 300;
  std::string scene_kind = "composite";  ///< composite (real backgrounds), tabletop or random (pose/synth.hpp)
  std::string backgrounds;               ///< composite: folder of real RGB-D frames (pose/backgrounds.hpp)
  std::set<std::string> exclude_backgrounds;  ///< composite: background sources left out (for validation)
  CompositeParams composite;
  /// What the features read: auto (depth only when no mesh has vertex colour, both otherwise), both, depth or colour.
  std::string channels = "auto";
  double occlusion = 0.3;         ///< tabletop, random: target hidden fraction
  int pixels_per_instance = 300;  ///< object pixels sampled per object instance and tree
  /// The same for the coordinate trees (0: pixels_per_instance). 900 gives better coordinates and more poses on the
  /// held-out scenes but fewer on the real LM-O frame (docs/pose_app.md, Findings).
  int coordinate_pixels_per_instance = 0;
  int background_pixels = 600;    ///< background pixels sampled per frame and tree
  unsigned seed = 1;
  int threads = 0;  ///< 0: std::thread::hardware_concurrency()
  /// Where the rendered training scenes (tabletop, random, the desk scenes) are written, emptied before and removed
  /// after; empty: a new folder of the system's temp dir of this run's own, so concurrent runs never share one.
  std::string work_dir;
};

class Forest {
 public:
  struct Node {
    float threshold = 0;
    float o1x = 0, o1y = 0, o2x = 0, o2y = 0;
    std::uint8_t kind = 2;  ///< 0 colour split, 1 depth split, 2 leaf, 3 context split (c1: the class)
    std::uint8_t c1 = 0, c2 = 0;
    std::int32_t child = 0;  ///< split: left child (right = child + 1); leaf: leaf index
  };
  /// What a tree's leaves are used for: the object probability, the coordinate candidates, or both; `context`: the
  /// object probability of the second layer, whose context features read the first layer's (the probability trees')
  /// class probabilities.
  enum class Role : std::uint8_t { both = 0, probability = 1, coordinates = 2, context = 3 };
  struct Tree {
    Role role = Role::both;
    /// A first-layer probability tree (the one p_c without auto-context, what context features read).
    bool first_layer() const { return role == Role::both || role == Role::probability; }
    bool gives_coordinates() const { return role == Role::both || role == Role::coordinates; }
    std::vector<Node> nodes;             ///< root first
    std::vector<float> distribution;     ///< per leaf, num_classes() values summing to 1
    std::vector<Eigen::Vector3f> modes;  ///< per leaf, one per object (NaN: no training pixel of it)
  };

  std::vector<int> objects;                   ///< BOP ids, class k + 1 = objects[k]; class 0 = background
  /// The training camera's fx (px) that the offsets are measured at; 0 (version 1 files): offsets used as they are.
  float focal_length = 0;
  /// Colour features read the image blurred by a Gaussian of this many pixels at the training camera, in training
  /// and prediction alike (0: as it is); a frame of another focal length fx is blurred by colour_sigma x fx /
  /// focal_length pixels, the same length on the surface.
  float colour_sigma = 0;
  std::vector<Eigen::Vector3f> box_min, box_size;  ///< per object (models_info), for the cells
  std::vector<Tree> trees;

  std::size_t num_classes() const { return objects.size() + 1; }
  /// Whether some split reads colour: then a frame without a colour image is predicted with every colour probe
  /// reading 0, and its probabilities say little.
  bool reads_colour() const;

  /// Versioned binary file ("GMFOREST", version 3: the focal length, the colour smoothing and each tree's role,
  /// auto-context among them; version 2 files are read as they are, version 1 files with all trees "both" and offsets
  /// and colour used as they are; little-endian). load() checks magic, version, counts, node links (children after
  /// their parent, inside the tree), feature fields, finite values and the exact length, and throws DataError naming
  /// the file.
  void save(const std::string& path) const;
  static Forest load(const std::string& path);

  /// p_c(i) comes from the trees that give probabilities (product, normalised over the objects and background), the
  /// candidates from the first kCandidates trees that give coordinates, or with candidate_consensus_mm > 0 and more
  /// such trees, from all of them by consensus_candidates.
  /// Dense prediction of the requested objects (each must be one of `objects`), parallel over rows with `threads`
  /// threads (0: hardware concurrency). Pixels without depth get p = 0 and no candidates. Every pixel of `out` is
  /// written once; its buffers are reused when they have the frame's size.
  void predict(const Frame& frame, const std::vector<int>& obj_ids, std::vector<ObjectPrediction>& out, int threads = 0,
               float candidate_consensus_mm = 0) const;
  /// The trees that give coordinates.
  std::size_t coordinate_tree_count() const;
};

/// The kCandidates of `modes` (n of them, NaN: none) that most of the others agree with: a finite mode's votes are
/// the other finite modes within radius_mm of it, and the most voted come first (ties in the given order); NaN
/// where fewer than kCandidates are finite. With more coordinate trees than candidates (train --coordinate-trees 6)
/// the candidates are then the modes several trees agree on rather than the first three trees' (Docs: Findings).
Candidates consensus_candidates(const Eigen::Vector3f* modes, std::size_t n, float radius_mm);

/// What training did, for the user: the scenes and samples, the features used and why.
struct TrainingSummary {
  std::size_t scenes = 0, object_samples = 0, background_samples = 0;  ///< samples per tree
  std::size_t desk_scenes = 0;      ///< synthetic desk scenes for the coordinate trees, besides `scenes`
  std::string channels;             ///< what the features read: both, depth or colour
  std::vector<std::string> notes;   ///< decisions taken from the data (features, colourless meshes)
};

/// Trains a forest on synthetic scenes of the dataset's models. `progress(done, total)` reports the stages (scenes
/// made, then per tree the training pixels settled in leaves), in units that add up to total.
Forest train_forest(const Dataset& dataset, const ForestParams& params,
                    const std::function<void(std::size_t, std::size_t)>& progress = {},
                    TrainingSummary* summary = nullptr);

class ForestPredictor final : public Predictor {
 public:
  /// candidate_consensus_mm: Forest::predict's (0: the first kCandidates coordinate trees' modes).
  explicit ForestPredictor(Forest forest, int threads = 0, float candidate_consensus_mm = 0)
      : forest_(std::move(forest)), threads_(threads), consensus_mm_(candidate_consensus_mm) {}
  std::string name() const override { return "forest"; }
  /// Predicts with the forest; the first frame without a colour image for a forest that reads colour is reported on
  /// stderr, once per predictor.
  void predict_into(const Frame& frame, const std::vector<int>& obj_ids, std::vector<ObjectPrediction>& out) override;

 private:
  Forest forest_;
  int threads_;
  float consensus_mm_;
  bool told_no_colour_ = false;
};

/// How good a prediction is where the truth is known: segmentation at p > 0.5, the share of visible pixels with a
/// candidate within 1 cm of the true coordinate (the inlier ratio the CRF gets), and how the inliers by the oracle's
/// definition (a candidate within 5 mm) are laid out: in how many 8-connected patches, and how many of stage one's
/// ring partners (gmopt::Stencil::nearest_ring(8, 48) on the 2 x 2 nodes) of a node holding one hold one too. A node
/// labelled inlier pays gamma towards each ring partner labelled outlier, so this count decides whether stage one
/// can keep the true inliers; it is the figure to compare with the oracle's patches (`pose_app predict`).
struct PredictionQuality {
  std::size_t visible = 0, predicted = 0, true_positive = 0, with_inlier = 0;
  std::size_t with_true = 0, true_patches = 0, true_nodes = 0, ring_partners = 0;
  std::size_t with_true_image = 0;  ///< a candidate within 5 mm of a symmetric image of the truth (or the truth)
  /// False positives (p > 0.5 outside the object's visible mask) on another annotated object's visible pixels.
  std::size_t on_other_object = 0;
  double precision() const { return ratio(true_positive, predicted); }
  /// Share of the false positives that lie on another annotated object: the objects taken for each other, not the
  /// background for an object.
  double confusion() const { return ratio(on_other_object, predicted - true_positive); }
  double recall() const { return ratio(true_positive, visible); }
  double inlier_ratio() const { return ratio(with_inlier, visible); }
  /// Share of visible pixels with a candidate within 5 mm.
  double true_ratio() const { return ratio(with_true, visible); }
  /// The same up to the object's symmetries.
  double true_image_ratio() const { return ratio(with_true_image, visible); }
  /// Mean pixels per 8-connected patch of those pixels.
  double patch_pixels() const { return ratio(with_true, true_patches); }
  /// Mean ring partners holding a 5 mm inlier, per node holding one (at most 40).
  double ring_support() const { return ratio(ring_partners, true_nodes); }
  void add(const PredictionQuality& o) {
    visible += o.visible;
    predicted += o.predicted;
    true_positive += o.true_positive;
    with_inlier += o.with_inlier;
    with_true += o.with_true;
    with_true_image += o.with_true_image;
    on_other_object += o.on_other_object;
    true_patches += o.true_patches;
    true_nodes += o.true_nodes;
    ring_partners += o.ring_partners;
  }

 private:
  static double ratio(std::size_t a, std::size_t b) { return b ? static_cast<double>(a) / static_cast<double>(b) : 0; }
};

/// With `symmetries` (the object's, models_info.json), `with_true_image` counts the pixels with a candidate within
/// 5 mm of the nearest symmetric image of the true coordinate (symmetric_distance): for a pose right up to the
/// symmetry, which ADI scores as right. The other counts measure to the true coordinate itself. With
/// `other_objects` (non-zero where another annotated object is visible; the object's own visible pixels may be
/// included, as they hold no false positive), `on_other_object` counts the false positives there.
PredictionQuality prediction_quality(const ObjectPrediction& prediction, const Image<std::uint8_t>& visible_mask,
                                     const Image<Eigen::Vector3f>& true_coordinates, float inlier_mm = 10.0f,
                                     const Symmetries* symmetries = nullptr,
                                     const Image<std::uint8_t>* other_objects = nullptr);

}  // namespace pose
