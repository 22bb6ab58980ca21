#include "pose/inlier_growth.hpp"

#include <cmath>

namespace pose {

CandidatePool::CandidatePool(const Frame& frame, const ObjectPrediction& prediction, float min_probability)
    : width_(frame.depth.width), height_(frame.depth.height),
      index_(static_cast<std::size_t>(frame.depth.width) * static_cast<std::size_t>(frame.depth.height), -1) {
  for (int y = 0; y < height_; ++y)
    for (int x = 0; x < width_; ++x) {
      const Eigen::Vector3f& p = frame.points.at(x, y);
      const float prob = prediction.probability.at(x, y);
      if (!std::isfinite(p.z()) || prob < min_probability || prob <= 0) continue;
      const Candidates& c = prediction.coordinates.at(x, y);
      if (!c[0].allFinite()) continue;
      index_[static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x)] =
          static_cast<int>(pixels_.size());
      pixels_.push_back({x, y, p, &c});
      weights_.push_back(prob);
    }
}

std::vector<Correspondence> inliers_of(const Pose& pose, const CandidatePool& pool, const std::vector<std::size_t>& sample,
                                       double inlier_mm) {
  std::vector<Correspondence> out;
  const Eigen::Matrix3f R = pose.R.cast<float>();
  const Eigen::Vector3f t = pose.t.cast<float>();
  const auto thr2 = static_cast<float>(inlier_mm * inlier_mm);
  for (std::size_t i : sample) {
    const CandidatePixel& p = pool[i];
    float best = thr2;
    int which = -1;
    for (int k = 0; k < kCandidates; ++k) {
      const Eigen::Vector3f& c = (*p.candidates)[static_cast<std::size_t>(k)];
      if (!c.allFinite()) continue;
      const float d2 = (R * c + t - p.point).squaredNorm();
      if (d2 < best) {
        best = d2;
        which = k;
      }
    }
    if (which >= 0) out.push_back({p.x, p.y, (*p.candidates)[static_cast<std::size_t>(which)], p.point});
  }
  return out;
}

GrownInliers grow_inliers(const Pose& start, const CandidatePool& pool, const std::vector<std::size_t>& sample,
                          double inlier_mm, int rounds) {
  GrownInliers g{start, inliers_of(start, pool, sample, inlier_mm)};
  for (int round = 0; round < rounds && g.inliers.size() >= 3; ++round) {
    const auto k = kabsch_of(g.inliers);
    if (!k) break;
    auto next = inliers_of(*k, pool, sample, inlier_mm);
    if (next.size() <= g.inliers.size()) break;
    g.pose = *k;
    g.inliers = std::move(next);
  }
  return g;
}

}  // namespace pose
