#pragma once
// The baseline the seed paper beats: RANSAC over pixel triplets (Brachmann et al. 2014, Sec. 3.2), on the same
// predictions and with the same stage three as the CRF pipeline (pose/estimator.hpp).
//
// Sampling: the first pixel is drawn with probability proportional to p_c among the pixels with depth and
// p_c >= min_probability; the second and third from the same pool within the object's projected diameter of it.
// Each takes one of its three candidates at random (a random tree). Geometric check: for each of the three pairs,
// | |c_i - c_j| - |x_i - x_j| | < check_fraction x D. A triplet that passes gives a hypothesis by Kabsch; sampling
// stops at `hypotheses` hypotheses or `max_draws` triplets.
// Preliminary scoring: the number of inlier pixels among `score_pixels` pixels drawn from the pool (a pixel is an
// inlier if one of its candidates, moved by the hypothesis, lies within inlier_mm of its scene point). The best
// `refine` hypotheses are refined by Kabsch on their inliers (repeated while the inlier set grows, at most
// refine_rounds times), then by stage three on their inlier pixels, and scored; the best accepted pose wins.

#include <cstddef>
#include <string>

#include "pose/estimator.hpp"

namespace pose {

struct RansacParams {
  std::size_t hypotheses = 210;
  /// The sampling budget. Brachmann et al. draw until 210 triplets have passed the check; within 100 000 draws
  /// about 149 pass at 50 % inliers (oracle) and about 60 below 10 %. 2 million draws reach 190-210 there,
  /// for about 100 ms more per object with the oracle's predictions but 0.5 to 2 s with the forest's on the real frame
  /// (where the check rarely passes), which is why 100 000 stays the default; docs/pose_app.md measures both.
  std::size_t max_draws = 100000;
  float min_probability = 0.5f;
  double check_fraction = 0.05;
  std::size_t score_pixels = 1000;
  double inlier_mm = 10;
  std::size_t refine = 25;
  int refine_rounds = 10;
  unsigned seed = 1;
  StageThreeParams stage_three;
};

/// Sets one field of p from "name=value" (the field names above, e.g. "max_draws=400000"): the command line's
/// --ransac. Throws std::invalid_argument naming the setting for an unknown name or a bad value.
void set_ransac_param(RansacParams& p, const std::string& assignment);

PoseEstimate estimate_ransac(const Frame& frame, const ObjectPrediction& prediction, const ObjectModel& model,
                             const RansacParams& params = {});

}  // namespace pose
