#pragma once
// Pose errors as bop_toolkit defines them (bop_toolkit_lib/pose_error.py), on the points of models_eval:
//   ADD = mean over model points p of | (R_e p + t_e) - (R_g p + t_g) |
//   ADI = mean over model points p of min over model points q of | (R_g p + t_g) - (R_e q + t_e) |   (ADD-S)
// ADI's direction is bop_toolkit's: each point at the ground-truth pose is matched to its nearest point at the
// estimated pose (its k-d tree holds the estimate's points and is queried with the ground truth's). The reverse
// direction gives other values whenever the two sets are not matched one to one.
// An estimate is correct when its error is below 0.1 x the object's diameter. Symmetric objects (LM-O: eggbox,
// glue) use ADI, the others ADD.

#include <Eigen/Core>
#include <cstddef>
#include <memory>
#include <vector>

#include "pose/geometry.hpp"

namespace pose {

double add_error(const Pose& estimate, const Pose& truth, const std::vector<Eigen::Vector3f>& points);
double adi_error(const Pose& estimate, const Pose& truth, const std::vector<Eigen::Vector3f>& points);

/// The error of poses of one object against its points: ADI when `symmetric`, ADD otherwise, the same values as
/// adi_error / add_error, with the nearest-point index that ADI searches built once for all the poses it is asked
/// about (adi_error builds it per call). Copies share the index.
class PoseError {
 public:
  PoseError(std::vector<Eigen::Vector3f> points, bool symmetric);
  double operator()(const Pose& estimate, const Pose& truth) const;

 private:
  struct Index;
  std::shared_ptr<const Index> index_;
};

/// The index of the first of `estimates` whose ADD (ADI when `symmetric`) is below `threshold`, or -1: for asking
/// whether a whole pool of hypotheses holds a correct pose. Equal to testing each with add_error / adi_error, but the
/// model's nearest-point index is built once (in the model frame: T_e^-1 T_g p against p), and a mean is abandoned
/// as soon as its partial sum says it cannot end below the threshold.
std::ptrdiff_t first_within(const std::vector<Pose>& estimates, const Pose& truth,
                            const std::vector<Eigen::Vector3f>& points, bool symmetric, double threshold);
/// The same against several instances of the object: the first estimate below `threshold` for any of `truths`.
std::ptrdiff_t first_within_any(const std::vector<Pose>& estimates, const std::vector<Pose>& truths,
                                const std::vector<Eigen::Vector3f>& points, bool symmetric, double threshold);

}  // namespace pose
