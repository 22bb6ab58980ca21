#include "pose/symmetry.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>

namespace pose {
namespace {

Eigen::Matrix3d cross_matrix(const Eigen::Vector3d& a) {
  Eigen::Matrix3d k;
  k << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
  return k;
}

/// The angle about axis a that maximises tr(M C(angle)). With C = cos I + sin [a]x + (1 - cos) a a^T,
/// tr(M C) = cos (tr M - a^T M a) + sin tr(M [a]x) + a^T M a, largest at atan2 of the two coefficients.
double best_angle(const Eigen::Matrix3d& m, const Eigen::Vector3d& a) {
  const double along = a.dot(m * a);
  return std::atan2((m * cross_matrix(a)).trace(), m.trace() - along);
}

/// The distance of c from the circle that y sweeps about axis s.
double orbit_distance(const SymmetryAxis& s, const Eigen::Vector3d& c, const Eigen::Vector3d& y) {
  const Eigen::Vector3d dc = c - s.offset, dy = y - s.offset;
  const double hc = s.axis.dot(dc), hy = s.axis.dot(dy);
  const double rc = (dc - hc * s.axis).norm(), ry = (dy - hy * s.axis).norm();
  return std::hypot(hc - hy, rc - ry);
}

}  // namespace

Pose about_axis(const SymmetryAxis& s, double angle) {
  const Eigen::Matrix3d c = Eigen::AngleAxisd(angle, s.axis).toRotationMatrix();
  return Pose{c, s.offset - c * s.offset};
}

Pose canonical_symmetry(const Pose& pose, const Symmetries& symmetries) {
  std::vector<Pose> discrete{Pose{}};
  discrete.insert(discrete.end(), symmetries.discrete.begin(), symmetries.discrete.end());
  Pose best;
  double best_trace = -std::numeric_limits<double>::infinity();
  const int rounds = symmetries.continuous.size() > 1 ? 3 : 1;
  for (const Pose& d : discrete) {
    Pose s = d;
    for (int r = 0; r < rounds; ++r)
      for (const SymmetryAxis& axis : symmetries.continuous)
        s = compose(s, about_axis(axis, best_angle(pose.R * s.R, axis.axis)));
    const double trace = (pose.R * s.R).trace();
    if (trace > best_trace + 1e-12) best_trace = trace, best = s;
  }
  return best;
}

double symmetric_distance(const Symmetries& symmetries, const Eigen::Vector3d& c, const Eigen::Vector3d& y) {
  double best = (c - y).norm();
  const auto image = [&](const Eigen::Vector3d& yd) {
    best = std::min(best, (c - yd).norm());
    for (const SymmetryAxis& axis : symmetries.continuous) best = std::min(best, orbit_distance(axis, c, yd));
  };
  image(y);
  for (const Pose& d : symmetries.discrete) image(coordinate_under(d, y));
  return best;
}

}  // namespace pose
