#pragma once
// Object-coordinate predictors: what stage one of the pipeline consumes. For an RGB-D frame and an object, a
// predictor gives per pixel an object probability p_c(i) and up to three object-coordinate candidates (model frame,
// mm) -- with the random forest of Brachmann et al. 2014, one per tree (pose/forest.hpp).
//
// Other predictors plug in behind the same interface:
//   OraclePredictor  the ground-truth coordinates of a synthetic scene, corrupted to a chosen inlier ratio, to study
//                    the CRF apart from the forest;
//   FilePredictor    dense predictions precomputed by anything else (a CNN), read from prediction files.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "pose/bop.hpp"
#include "pose/frame.hpp"
#include "pose/image.hpp"
#include "pose/mesh.hpp"

namespace pose {

constexpr int kCandidates = 3;
using Candidates = std::array<Eigen::Vector3f, kCandidates>;  ///< NaN entries: no candidate

struct ObjectPrediction {
  int obj_id = 0;
  Image<float> probability;       ///< p_c(i) in [0, 1]; 0 where the pixel has no depth
  Image<Candidates> coordinates;  ///< model frame, mm
};

class Predictor {
 public:
  virtual ~Predictor() = default;
  virtual std::string name() const = 0;
  /// One prediction per requested object, in the order asked, into `out`. Implementations reuse out's buffers when
  /// the sizes allow: a frame's prediction for 8 objects is about 100 MB, and allocating that afresh per frame
  /// (page faults, zeroing) costs more than the forest itself.
  virtual void predict_into(const Frame& frame, const std::vector<int>& obj_ids, std::vector<ObjectPrediction>& out) = 0;
  std::vector<ObjectPrediction> predict(const Frame& frame, const std::vector<int>& obj_ids) {
    std::vector<ObjectPrediction> out;
    predict_into(frame, obj_ids, out);
    return out;
  }
};

/// The oracle. For each visible pixel of the object (from the synthetic scene's mask_visib/ and coords/ images or,
/// for a real frame, the ground-truth pose rendered and checked against the depth) the true coordinate is known.
///
/// A share `inlier_ratio` of the visible pixels, chosen as discs of `patch_pixels` pixels around random visible
/// pixels (spatially coherent, as a forest's inliers are: with 32 a node holding an inlier has about as many of stage
/// one's ring partners holding one as with this project's forest on the synthetic LM-O frames, 7 of 40; see
/// PredictionQuality and `pose_app predict --oracle-patch`), gets the true coordinate plus Gaussian noise
/// (sigma `inlier_noise_mm`, clipped to 4.9 mm) as one of its three candidates, in a random slot. Every other candidate
/// of every pixel with depth, on or off the object, is a random point of the model's surface (a models_eval vertex).
/// Probabilities: visible pixels draw p ~ N(0.7, 0.15), the others N(0.1, 0.1), both clipped to [0, 1] -- the
/// visible mask with noise, so the segmentation alone neither separates the object perfectly nor fails.
/// Deterministic for (seed, scene, image, object).
///
/// "Every other candidate is a random point of the surface" and "a pixel is an inlier when one of its candidates is
/// the true coordinate within 5 mm" only agree if a wrong candidate never lands within 5 mm of the truth: a random
/// surface point does so with probability 0.1 to 0.4 % on the LM-O models, so three of them would add 0.3 to 1.3 %
/// of unplanned inliers, more than the whole share at 0.5 %. So a visible pixel's wrong candidates are drawn again
/// while they lie within `min_wrong_mm` (5 by default) of its true coordinate, and the share of visible pixels with a
/// candidate within 5 mm is the requested ratio. Larger values give a variant without chance near-inliers (20: none
/// within RANSAC's check and inlier distance, to measure what they do); 0 draws them uniformly on the whole surface,
/// so that the real inlier share at low ratios is above the requested one.
struct OracleParams {
  double inlier_ratio = 0.1;
  int patch_pixels = 32;
  double inlier_noise_mm = 1.5;
  unsigned seed = 1;
  double min_wrong_mm = 5.0;
};

class OraclePredictor final : public Predictor {
 public:
  OraclePredictor(const Dataset& dataset, OracleParams params);
  std::string name() const override { return "oracle"; }
  /// The share of inliers of the next predictions, in [0, 1] (DataError otherwise): to match another predictor's.
  void set_inlier_ratio(double inlier_ratio);
  void predict_into(const Frame& frame, const std::vector<int>& obj_ids, std::vector<ObjectPrediction>& out) override;

  /// Visible pixels of an object in a frame with their true coordinates (mask 0 where not visible). Public for tests.
  struct Truth {
    Image<std::uint8_t> mask;
    Image<Eigen::Vector3f> coordinates;
  };
  Truth truth(const Frame& frame, int obj_id);

 private:
  const Dataset* dataset_;
  OracleParams params_;
  std::map<int, Scene> scenes_;
  std::map<int, std::vector<Eigen::Vector3f>> surface_;  ///< models_eval vertices
  std::map<int, Mesh> meshes_;
};

/// Prediction files: <dir>/<scene>_<image>_<object>.pred (six digits each), little-endian binary:
///   "POSEPRED" (8 bytes), uint32 version = 1, uint32 width, uint32 height, uint32 candidates (= 3),
///   float32 probability[height][width], float32 coordinates[height][width][3][3] (mm, NaN = none).
/// Readers check the magic, version, sizes against the frame, the file length, and that probabilities are in [0, 1].
std::string prediction_path(const std::string& dir, int scene_id, int im_id, int obj_id);
void write_prediction_file(const std::string& path, const ObjectPrediction& prediction);
ObjectPrediction read_prediction_file(const std::string& path, int obj_id);

class FilePredictor final : public Predictor {
 public:
  explicit FilePredictor(std::string dir) : dir_(std::move(dir)) {}
  std::string name() const override { return "file"; }
  void predict_into(const Frame& frame, const std::vector<int>& obj_ids, std::vector<ObjectPrediction>& out) override;

 private:
  std::string dir_;
};

}  // namespace pose
