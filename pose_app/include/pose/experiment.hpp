#pragma once
// Running the estimators over a dataset: the images, the predictor once per image, the CRF pipeline and/or the
// RANSAC baseline on the same predictions, BOP results, overlays, and the summary table.

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "pose/backgrounds.hpp"
#include "pose/bop.hpp"
#include "pose/crf.hpp"
#include "pose/evaluation.hpp"
#include "pose/predictor.hpp"
#include "pose/ransac.hpp"
#include "pose/results.hpp"

namespace pose {

struct ImageRef {
  int scene_id = 0, im_id = 0;
};

/// The test images of a dataset that have a depth image: those of test_targets_bop19.json if present, else every
/// frame of every test scene; sorted by (scene, image).
std::vector<ImageRef> dataset_images(const Dataset& dataset);
/// Shard `index` of `count` (0-based): every count-th image starting at index, so shards are disjoint, cover the
/// list together, and get a similar mix of frames.
std::vector<ImageRef> shard_images(const std::vector<ImageRef>& images, int index, int count);

struct RunOptions {
  std::vector<std::string> methods = {"crf"};  ///< "crf" and/or "ransac"
  std::vector<int> objects;                    ///< empty: every object of the dataset
  CrfParams crf;
  RansacParams ransac;
  std::string overlay_dir;  ///< empty: no overlays
  int overlay_every = 10;   ///< an overlay for every n-th image of the run (the first one included)
  /// Instances to answer per object and image (StageThreeParams::instances). 0: as many as the image holds, as
  /// BOP's task states them: the target's inst_count in test_targets_bop19.json, else the ground-truth instances,
  /// at least 1 (an image without ground truth, an absent object).
  std::size_t instances = 0;
  std::function<void(std::size_t done, std::size_t total)> progress;
};

struct ObjectRun {
  int scene_id = 0, im_id = 0;
  std::string method;
  PoseEstimate estimate;
  bool in_image = false;  ///< the object has a ground-truth instance in the image
  double predict_s = 0;   ///< the predictor's time for the whole image
};

struct RunResult {
  std::vector<ObjectRun> runs;
  std::vector<ImageRef> images;
  double predict_s = 0;             ///< all predictor calls
};

RunResult run_images(const Dataset& dataset, Predictor& predictor, const std::vector<ImageRef>& images,
                     const RunOptions& options);

/// Frames that show none of a dataset's objects, to count how often an estimator answers with a pose for an object
/// that is not there: a folder of background frames (frames.json, pose/backgrounds.hpp) or a BOP dataset of other
/// objects (its test images with depth).
struct AbsentFrames {
  std::string root;
  bool backgrounds = false;              ///< frames.json (else a BOP dataset)
  std::vector<std::string> names;        ///< per frame: the rgb path, or "scene/image"
  std::vector<ImageRef> images;          ///< BOP: per frame its image
  /// Throws DataError naming the folder when it is neither.
  static AbsentFrames open(const std::string& dir);
  /// Frame k, loaded (backgrounds: depth in mm, scene_id -1 and im_id k).
  Frame load(std::size_t k) const;

 private:
  std::shared_ptr<const BackgroundSet> set_;
  std::shared_ptr<const Dataset> dataset_;
};

struct AbsentRun {
  std::string frame, method;
  PoseEstimate estimate;
};

/// Every object of `models` on every frame of each source, with each method of `options` (overlays of the frames
/// with a false pose into options.overlay_dir when set).
std::vector<AbsentRun> run_absent(const Dataset& models, Predictor& predictor, const std::vector<AbsentFrames>& sources,
                                  const RunOptions& options);
/// Per object and in all, for each method: (object, frame) pairs with a pose, of all pairs.
std::string format_absent_table(const Dataset& models, const std::vector<AbsentRun>& runs, const std::vector<std::string>& methods);
/// {"pairs", "methods": {name: {"with_pose", "rate", "objects": {id: {...}}, "poses": [{frame, obj_id, score}]}}}
void write_absent_report(const std::string& path, const Dataset& models, const std::vector<AbsentRun>& runs,
                         const std::vector<std::string>& methods);

/// One method's evaluation: its answers as BOP scores them, and its generated pools scored by the same rule
/// (ADD/ADI < 0.1 d): a target counts for `pool` when any of the run's PoseEstimate::generated hypotheses is
/// correct before refinement. The pool separates the two things a final recall mixes: generating a right
/// hypothesis (the seed paper's subject) and refining and choosing it.
struct MethodEvaluation {
  EvaluationReport answers;
  std::map<int, ObjectRecall> pool;
  double pool_average = 0;         ///< mean of the per-object pool recalls
  std::vector<bool> pool_correct;  ///< per target of answers.targets, in that order
  /// Per target: the rank (0 = the answer's) of the first right hypothesis among the refined and scored ones, by
  /// evidence, and its score; -1 and 0 when none is right. Tells a choice that missed a right pose (rank > 0) from a
  /// pool that never held one.
  std::vector<std::ptrdiff_t> refined_rank;
  std::vector<double> refined_right_score;
};
/// Each method's estimates scored against the ground truth of the run's images and objects (once: scoring reads the
/// models_eval meshes).
using RunEvaluation = std::map<std::string, MethodEvaluation>;
RunEvaluation evaluate_run(const Dataset& dataset, const RunResult& run, const std::vector<std::string>& methods);

/// Per object and on average, for each method: ADD/ADI recall, pool recall, hypotheses generated and refined per
/// image, median time per stage.
std::string format_run_table(const RunResult& run, const RunEvaluation& evaluation);
/// {"predictor", "methods": {name: {eval-results' report, plus "stats" per object and "runs"}}}
void write_run_report(const std::string& path, const Dataset& dataset, const RunResult& run,
                      const RunEvaluation& evaluation, const std::string& predictor);
/// The BOP rows of one method (objects with a pose); time = the image's predictor time plus the method's time on
/// all its objects, as BOP counts time per image.
std::vector<Estimate> method_estimates(const RunResult& run, const std::string& method);

}  // namespace pose
