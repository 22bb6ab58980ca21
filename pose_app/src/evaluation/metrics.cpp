// ADD and ADI (bop_toolkit_lib/pose_error.py: add, adi).

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>

#include "geometry/nearest_tree.hpp"
#include "pose/metrics.hpp"

namespace pose {

double add_error(const Pose& estimate, const Pose& truth, const std::vector<Eigen::Vector3f>& points) {
  if (points.empty()) return 0;
  // |R_e p + t_e - (R_g p + t_g)| = |(R_e - R_g) p + (t_e - t_g)|: one 3x3 product per point, plain scalars.
  const Eigen::Matrix3d dR = estimate.R - truth.R;
  const Eigen::Vector3d dt = estimate.t - truth.t;
  const double r00 = dR(0, 0), r01 = dR(0, 1), r02 = dR(0, 2), r10 = dR(1, 0), r11 = dR(1, 1), r12 = dR(1, 2),
               r20 = dR(2, 0), r21 = dR(2, 1), r22 = dR(2, 2), t0 = dt(0), t1 = dt(1), t2 = dt(2);
  double sum = 0;
  for (const Eigen::Vector3f& p : points) {
    const double x = p.x(), y = p.y(), z = p.z();
    const double a = r00 * x + r01 * y + r02 * z + t0, b = r10 * x + r11 * y + r12 * z + t1,
                 c = r20 * x + r21 * y + r22 * z + t2;
    sum += std::sqrt(a * a + b * b + c * c);
  }
  return sum / static_cast<double>(points.size());
}

namespace {

/// ADI against the model points `points` indexed by `tree`.
double adi_error_indexed(const Pose& estimate, const Pose& truth, const std::vector<Eigen::Vector3f>& points,
                         const detail::NearestTree& tree) {
  if (points.empty()) return 0;
  // Each ground-truth point g_i = T_g p_i against the estimate's points T_e p_j: in the estimate's model frame,
  // q_i = T_e^-1 g_i against the model points p_j themselves, so the index over the model points serves.
  const Eigen::Matrix3f R = (estimate.R.transpose() * truth.R).cast<float>();
  const Eigen::Vector3f t = (estimate.R.transpose() * (truth.t - estimate.t)).cast<float>();
  double sum = 0;
  // The point's own image bounds its nearest distance (that is the ADD term), so the search starts from it: for a
  // nearly right pose almost nothing else is visited.
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3f q = R * points[i] + t;
    const float own = (q - points[i]).squaredNorm();
    sum += std::sqrt(static_cast<double>(tree.nearest(q, {static_cast<std::uint32_t>(i), own}).second));
  }
  return sum / static_cast<double>(points.size());
}

}  // namespace

double adi_error(const Pose& estimate, const Pose& truth, const std::vector<Eigen::Vector3f>& points) {
  return adi_error_indexed(estimate, truth, points, detail::NearestTree(points));
}

struct PoseError::Index {
  Index(std::vector<Eigen::Vector3f> p, bool sym) : points(std::move(p)), symmetric(sym) {
    if (symmetric) tree.emplace(points);
  }
  std::vector<Eigen::Vector3f> points;
  bool symmetric;
  std::optional<detail::NearestTree> tree;  ///< refers to `points`, which never move (the Index lives on the heap)
};

PoseError::PoseError(std::vector<Eigen::Vector3f> points, bool symmetric)
    : index_(std::make_shared<const Index>(std::move(points), symmetric)) {}

double PoseError::operator()(const Pose& estimate, const Pose& truth) const {
  return index_->symmetric ? adi_error_indexed(estimate, truth, index_->points, *index_->tree)
                           : add_error(estimate, truth, index_->points);
}

namespace {

/// first_within against truths[0, count): the model's nearest-point index built once for all of them.
std::ptrdiff_t first_within_of(const std::vector<Pose>& estimates, const Pose* truths, std::size_t count,
                               const std::vector<Eigen::Vector3f>& points, bool symmetric, double threshold) {
  if (estimates.empty() || count == 0) return -1;
  if (points.empty()) return threshold > 0 ? 0 : -1;
  std::optional<detail::NearestTree> tree;
  if (symmetric) tree.emplace(points);
  const double budget = threshold * static_cast<double>(points.size());  // the sum a correct pose stays under
  for (std::size_t k = 0; k < estimates.size(); ++k)
    for (std::size_t g = 0; g < count; ++g) {
      // Distances are unchanged by a rigid motion, so compare in the estimate's model frame: T_e^-1 T_g p against
      // the model points (for ADI each ground-truth point finds its nearest estimated point, as adi_error).
      const Pose& truth = truths[g];
      const Eigen::Matrix3f R = (estimates[k].R.transpose() * truth.R).cast<float>();
      const Eigen::Vector3f t = (estimates[k].R.transpose() * (truth.t - estimates[k].t)).cast<float>();
      double sum = 0;
      std::size_t i = 0;
      for (; i < points.size() && sum < budget; ++i) {
        const Eigen::Vector3f e = R * points[i] + t;
        const float own = (e - points[i]).squaredNorm();
        const float d2 = symmetric ? tree->nearest(e, {static_cast<std::uint32_t>(i), own}).second : own;
        sum += std::sqrt(static_cast<double>(d2));
      }
      if (i == points.size() && sum < budget) return static_cast<std::ptrdiff_t>(k);
    }
  return -1;
}

}  // namespace

std::ptrdiff_t first_within(const std::vector<Pose>& estimates, const Pose& truth,
                            const std::vector<Eigen::Vector3f>& points, bool symmetric, double threshold) {
  return first_within_of(estimates, &truth, 1, points, symmetric, threshold);
}

std::ptrdiff_t first_within_any(const std::vector<Pose>& estimates, const std::vector<Pose>& truths,
                                const std::vector<Eigen::Vector3f>& points, bool symmetric, double threshold) {
  return first_within_of(estimates, truths.data(), truths.size(), points, symmetric, threshold);
}

}  // namespace pose
