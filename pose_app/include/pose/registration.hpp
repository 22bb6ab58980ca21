#pragma once
// Rigid registration: weighted Kabsch on correspondences, and the ICP variant of the pipeline's stage three, which
// refines a pose using only a given subset of scene points (the pose-consistent pixels) against the model's points.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "pose/geometry.hpp"

namespace pose {

/// The rigid transform T minimising sum_i w_i |T(model_i) - scene_i|^2 (Kabsch 1976, weighted; a reflection in the
/// SVD is corrected by flipping the smallest singular direction). Empty when fewer than 3 points have positive weight
/// or they are collinear (the rotation is not determined). `weights` may be empty (all 1).
std::optional<Pose> kabsch(const std::vector<Eigen::Vector3d>& model, const std::vector<Eigen::Vector3d>& scene,
                           const std::vector<double>& weights = {});

struct IcpParams {
  int max_iterations = 30;
  double inlier_distance_mm = 10;   ///< correspondences farther than this count as outliers
  double trim_fraction = 0.8;       ///< keep this share of the closest correspondences each iteration
  bool point_to_plane = false;      ///< needs scene normals
  double convergence_mm = 1e-3;     ///< stop when the pose moves points by less than this
};

struct IcpResult {
  Pose pose;
  double residual_mm = 0;     ///< RMS distance of the inliers at the end
  std::size_t inliers = 0;    ///< scene points within inlier_distance_mm of the model
  int iterations = 0;
  bool converged = false;
};

/// ICP's model side: the model points (model frame, mm) with their nearest-neighbour index, built once. Stage three
/// refines dozens of hypotheses of one object against the same points, and building the index for each of them was
/// an eighth of the CRF's time on the driller. Copies share the index.
class IcpModel {
 public:
  IcpModel() = default;
  explicit IcpModel(std::vector<Eigen::Vector3f> points);
  const std::vector<Eigen::Vector3f>& points() const;
  /// Index of the model point nearest to q and its squared distance (index 0 and +inf when there are no points).
  std::pair<std::uint32_t, float> nearest(const Eigen::Vector3f& q) const;

 private:
  struct Index;
  std::shared_ptr<const Index> index_;
  // icp() searches the index directly, not through nearest() per query.
  friend IcpResult icp(const IcpModel& model, const std::vector<Eigen::Vector3f>& scene, const Pose& initial,
                       const IcpParams& params, const std::vector<Eigen::Vector3f>& scene_normals);
};

/// Refines `initial` (model -> camera) so that the model points come close to `scene` (camera frame, mm). Each
/// iteration matches every scene point to its nearest model point, keeps the closest trim_fraction, and solves
/// point-to-point (Kabsch) or point-to-plane (linearised, with scene normals).
IcpResult icp(const IcpModel& model, const std::vector<Eigen::Vector3f>& scene, const Pose& initial,
              const IcpParams& params = {}, const std::vector<Eigen::Vector3f>& scene_normals = {});

/// The same for points given once: builds the index, then as above.
IcpResult icp(const std::vector<Eigen::Vector3f>& model_points, const std::vector<Eigen::Vector3f>& scene,
              const Pose& initial, const IcpParams& params = {}, const std::vector<Eigen::Vector3f>& scene_normals = {});

}  // namespace pose
