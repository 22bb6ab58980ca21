#pragma once
// Inlier growth (Brachmann et al. 2014, Sec. 3.2, the refinement of RANSAC's best hypotheses): a pose is refined by
// Kabsch on the pixels whose candidate it explains, repeated while that set grows. Both estimators use it: RANSAC on
// its best hypotheses, the CRF pipeline (CrfParams::grow_inliers) on the pose of each pose-consistent set.
//
// The pixels looked at are a pool -- every pixel with depth, a first candidate and p_c >= min_probability -- and of
// it a sample drawn with probability proportional to p_c, so a pose is checked against a fixed number of pixels
// whatever the object's size.

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <random>
#include <vector>

#include "pose/estimator.hpp"

namespace pose {

/// The growth's settings as the CRF pipeline takes them (CrfParams::growth). RANSAC keeps its own fields for the
/// same things (min_probability, score_pixels, inlier_mm, refine_rounds); the defaults here are its values.
struct InlierGrowthParams {
  float min_probability = 0.5f;      ///< the pool: pixels with at least this p_c
  std::size_t sample_pixels = 1000;  ///< the sample a pose is checked against
  double inlier_mm = 10;             ///< a candidate this close to its scene point under the pose is an inlier
  int rounds = 10;                   ///< at most this many Kabsch steps
  unsigned seed = 1;                 ///< with the image and object ids, the sample's random stream
};

/// A pixel of the pool: its position, scene point (mm) and the prediction's three candidates (mm).
struct CandidatePixel {
  int x = 0, y = 0;
  Eigen::Vector3f point;
  const Candidates* candidates = nullptr;  ///< into the prediction the pool was made from
};

/// The pixels with depth, a first candidate and p_c >= min_probability (and p_c > 0), in row-major order, with the
/// index of each image position. Refers to `prediction`, which must outlive it.
class CandidatePool {
 public:
  CandidatePool(const Frame& frame, const ObjectPrediction& prediction, float min_probability);

  std::size_t size() const { return pixels_.size(); }
  const CandidatePixel& operator[](std::size_t i) const { return pixels_[i]; }
  /// The pool index of pixel (x, y), -1 if it is not in the pool or outside the image.
  int index_at(int x, int y) const {
    if (x < 0 || y < 0 || x >= width_ || y >= height_) return -1;
    return index_[static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x)];
  }
  /// p_c of each pool pixel, the weights of a draw.
  const std::vector<double>& weights() const { return weights_; }

 private:
  int width_ = 0, height_ = 0;
  std::vector<CandidatePixel> pixels_;
  std::vector<int> index_;
  std::vector<double> weights_;
};

/// The seed of an estimator's random stream for one object in one frame, so that runs are reproducible per
/// (seed, image, object) whatever else is evaluated.
inline unsigned stream_seed(unsigned seed, const Frame& frame, int obj_id) {
  return seed + 7919u * static_cast<unsigned>(frame.im_id) + 104729u * static_cast<unsigned>(obj_id);
}

/// `count` pool indices drawn with probability proportional to p_c, by `draw` (a distribution over the pool's
/// weights, so that a caller keeps one random stream for its own draws and the sample).
template <class Rng>
std::vector<std::size_t> draw_sample(std::discrete_distribution<std::size_t>& draw, std::size_t count, Rng& rng) {
  std::vector<std::size_t> sample(count);
  for (auto& i : sample) i = draw(rng);
  return sample;
}

/// The pixels of `sample` with a candidate that `pose` moves within inlier_mm of their scene point, each with its
/// closest such candidate.
std::vector<Correspondence> inliers_of(const Pose& pose, const CandidatePool& pool, const std::vector<std::size_t>& sample,
                                       double inlier_mm);

struct GrownInliers {
  Pose pose;                            ///< the last pose that gained inliers (the start if none did)
  std::vector<Correspondence> inliers;  ///< inliers_of(pose, ...), possibly fewer than 3
};

/// From `start`, at most `rounds` times: Kabsch on the current pose's inliers, kept if its own inliers are more.
GrownInliers grow_inliers(const Pose& start, const CandidatePool& pool, const std::vector<std::size_t>& sample,
                          double inlier_mm, int rounds);

}  // namespace pose
