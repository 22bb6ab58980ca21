#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "geometry/nearest_tree.hpp"
#include "pose/registration.hpp"

namespace pose {

std::optional<Pose> kabsch(const std::vector<Eigen::Vector3d>& model, const std::vector<Eigen::Vector3d>& scene,
                           const std::vector<double>& weights) {
  if (model.size() != scene.size() || (!weights.empty() && weights.size() != model.size())) return std::nullopt;
  double wsum = 0;
  Eigen::Vector3d cm = Eigen::Vector3d::Zero(), cs = Eigen::Vector3d::Zero();
  std::size_t used = 0;
  for (std::size_t i = 0; i < model.size(); ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    if (!(w > 0)) continue;
    wsum += w;
    cm += w * model[i];
    cs += w * scene[i];
    ++used;
  }
  if (used < 3) return std::nullopt;
  cm /= wsum;
  cs /= wsum;
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < model.size(); ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    if (!(w > 0)) continue;
    H += w * (model[i] - cm) * (scene[i] - cs).transpose();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d sv = svd.singularValues();
  // Collinear (or coincident) points: the second singular value vanishes and the rotation about the line is free.
  if (!(sv[1] > 1e-9 * std::max(1.0, sv[0]))) return std::nullopt;
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixV() * svd.matrixU().transpose()).determinant() < 0) D(2, 2) = -1;  // a reflection: flip
  Pose p;
  p.R = svd.matrixV() * D * svd.matrixU().transpose();
  p.t = cs - p.R * cm;
  return p;
}

struct IcpModel::Index {
  explicit Index(std::vector<Eigen::Vector3f> p) : points(std::move(p)), tree(points) {}
  std::vector<Eigen::Vector3f> points;
  detail::NearestTree tree;  ///< refers to `points`, which never move (the Index lives on the heap)
};

IcpModel::IcpModel(std::vector<Eigen::Vector3f> points) : index_(std::make_shared<const Index>(std::move(points))) {}

const std::vector<Eigen::Vector3f>& IcpModel::points() const {
  static const std::vector<Eigen::Vector3f> none;
  return index_ ? index_->points : none;
}

std::pair<std::uint32_t, float> IcpModel::nearest(const Eigen::Vector3f& q) const {
  if (!index_) return {0, std::numeric_limits<float>::infinity()};
  return index_->tree.nearest(q);
}

IcpResult icp(const std::vector<Eigen::Vector3f>& model_points, const std::vector<Eigen::Vector3f>& scene,
              const Pose& initial, const IcpParams& params, const std::vector<Eigen::Vector3f>& scene_normals) {
  return icp(IcpModel(model_points), scene, initial, params, scene_normals);
}

IcpResult icp(const IcpModel& model, const std::vector<Eigen::Vector3f>& scene, const Pose& initial,
              const IcpParams& params, const std::vector<Eigen::Vector3f>& scene_normals) {
  IcpResult r;
  r.pose = initial;
  const IcpModel::Index* index = model.index_.get();
  if (!index || index->points.empty() || scene.empty()) return r;
  const std::vector<Eigen::Vector3f>& model_points = index->points;
  const detail::NearestTree& tree = index->tree;
  const bool plane = params.point_to_plane && scene_normals.size() == scene.size();
  struct Match {
    std::size_t scene;
    std::uint32_t model;
    float d2;
  };
  std::vector<Match> matches(scene.size()), kept;
  std::vector<Eigen::Vector3d> a, b;  // Kabsch's sides, reused by every iteration
  // The nearest model point to q, the search seeded by scene point i's last match: the pose moves less and less, so
  // that match is a close guess and the search prunes from its first node on; it still returns the nearest point.
  const auto nearest_from_last = [&](std::size_t i, const Eigen::Vector3f& q) {
    return tree.nearest(q, {matches[i].model, (model_points[matches[i].model] - q).squaredNorm()});
  };
  for (int it = 0; it < params.max_iterations; ++it) {
    // Match in the model frame: scene points through the inverse pose.
    const Eigen::Matrix3f Rt = r.pose.R.transpose().cast<float>();
    const Eigen::Vector3f t = r.pose.t.cast<float>();
    for (std::size_t i = 0; i < scene.size(); ++i) {
      const Eigen::Vector3f q = Rt * (scene[i] - t);
      const auto [m, d2] = it == 0 ? tree.nearest(q) : nearest_from_last(i, q);  // no last match yet at first
      matches[i] = {i, m, d2};
    }
    const std::size_t keep = std::max<std::size_t>(3, static_cast<std::size_t>(params.trim_fraction * scene.size()));
    kept.assign(matches.begin(), matches.end());
    if (keep < kept.size()) {
      std::nth_element(kept.begin(), kept.begin() + static_cast<std::ptrdiff_t>(keep), kept.end(),
                       [](const Match& a, const Match& b) { return a.d2 < b.d2; });
      kept.resize(keep);
    }
    Pose next = r.pose;
    if (!plane) {
      a.clear();
      b.clear();
      for (const Match& m : kept) {
        a.push_back(model_points[m.model].cast<double>());
        b.push_back(scene[m.scene].cast<double>());
      }
      const auto k = kabsch(a, b);
      if (!k) break;
      next = *k;
    } else {
      // Point-to-plane, linearised about the current pose: minimise sum (n . (dR q + dt + x - s))^2 with the model
      // point x = R p + t, small rotation dR = I + [w]x.
      Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
      Eigen::Matrix<double, 6, 1> bvec = Eigen::Matrix<double, 6, 1>::Zero();
      for (const Match& m : kept) {
        const Eigen::Vector3d x = r.pose.apply(model_points[m.model].cast<double>());
        const Eigen::Vector3d s = scene[m.scene].cast<double>();
        const Eigen::Vector3d n = scene_normals[m.scene].cast<double>();
        if (!n.allFinite()) continue;
        Eigen::Matrix<double, 6, 1> J;
        J.head<3>() = x.cross(n);
        J.tail<3>() = n;
        A += J * J.transpose();
        bvec += J * (n.dot(s - x));
      }
      const Eigen::Matrix<double, 6, 1> d = A.ldlt().solve(bvec);
      if (!d.allFinite()) break;
      const Eigen::Vector3d w = d.head<3>();
      const double angle = w.norm();
      const Eigen::Matrix3d dR = angle > 0 ? Eigen::AngleAxisd(angle, w / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
      next.R = dR * r.pose.R;
      next.t = dR * r.pose.t + d.tail<3>();
    }
    // How far did the model move?
    double move = 0;
    for (std::size_t i = 0; i < model_points.size(); i += std::max<std::size_t>(1, model_points.size() / 64))
      move = std::max(move, (next.apply(model_points[i].cast<double>()) - r.pose.apply(model_points[i].cast<double>())).norm());
    r.pose = next;
    r.iterations = it + 1;
    if (move < params.convergence_mm) {
      r.converged = true;
      break;
    }
  }
  // Final inliers and residual.
  const Eigen::Matrix3f Rt = r.pose.R.transpose().cast<float>();
  const Eigen::Vector3f t = r.pose.t.cast<float>();
  double sum = 0;
  const double thr2 = params.inlier_distance_mm * params.inlier_distance_mm;
  for (std::size_t i = 0; i < scene.size(); ++i) {
    // Seeded again (matches hold valid indices, 0, even when no iteration ran); only the distance is used.
    const float d2 = nearest_from_last(i, Rt * (scene[i] - t)).second;
    if (d2 <= thr2) {
      ++r.inliers;
      sum += d2;
    }
  }
  r.residual_mm = r.inliers ? std::sqrt(sum / static_cast<double>(r.inliers)) : 0;
  return r;
}

}  // namespace pose
