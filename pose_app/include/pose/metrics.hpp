#pragma once
// Pose errors as bop_toolkit defines them (bop_toolkit_lib/pose_error.py), on the points of models_eval:
//   ADD = mean over model points p of | (R_e p + t_e) - (R_g p + t_g) |
//   ADI = mean over model points p of min over model points q of | (R_e p + t_e) - (R_g q + t_g) |   (ADD-S)
// An estimate is correct when its error is below 0.1 x the object's diameter. Symmetric objects (LM-O: eggbox,
// glue) use ADI, the others ADD.

#include <Eigen/Core>
#include <vector>

#include "pose/geometry.hpp"

namespace pose {

double add_error(const Pose& estimate, const Pose& truth, const std::vector<Eigen::Vector3f>& points);
double adi_error(const Pose& estimate, const Pose& truth, const std::vector<Eigen::Vector3f>& points);

}  // namespace pose
