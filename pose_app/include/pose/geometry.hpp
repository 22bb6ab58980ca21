#pragma once
// Poses and cameras. Units are millimetres throughout, as in the BOP format; x_cam = R x_model + t.

#include <Eigen/Core>

namespace pose {

struct Pose {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();  ///< mm

  Eigen::Vector3d apply(const Eigen::Vector3d& p) const { return R * p + t; }
};

/// a after b: x -> a(b(x)).
inline Pose compose(const Pose& a, const Pose& b) { return Pose{a.R * b.R, a.R * b.t + a.t}; }

/// Pinhole intrinsics (BOP cam_K), image size, and the depth scale (raw depth value x depth_scale = mm).
struct Camera {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  int width = 0, height = 0;
  double depth_scale = 1.0;
};

}  // namespace pose
