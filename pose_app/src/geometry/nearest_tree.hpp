#pragma once
// Nearest-neighbour k-d tree over float 3D points (internal): model points for ICP and ADI, a few thousand.

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <limits>
#include <numeric>
#include <utility>
#include <vector>

namespace pose::detail {

/// Nearest-neighbour k-d tree over float points (model points are a few thousand).
/// Each subtree keeps its bounding box, and the search skips subtrees whose box is farther than the best distance
/// found: queries far from the cloud (the points of a wrong pose) then visit only the cloud's near side, where
/// splitting planes alone would prune nothing.
class NearestTree {
 public:
  explicit NearestTree(const std::vector<Eigen::Vector3f>& pts)
      : pts_(pts), idx_(pts.size()), lo_(pts.size()), hi_(pts.size()) {
    std::iota(idx_.begin(), idx_.end(), 0u);
    if (!idx_.empty()) build(0, idx_.size(), 0);
  }
  /// Index of the nearest point and its squared distance. With a known candidate (index, squared distance) the
  /// search only looks for something closer.
  std::pair<std::uint32_t, float> nearest(const Eigen::Vector3f& q,
                                          std::pair<std::uint32_t, float> guess = {0, std::numeric_limits<float>::infinity()}) const {
    std::pair<std::uint32_t, float> best = guess;
    if (!idx_.empty()) search(0, idx_.size(), 0, q, best);
    return best;
  }

 private:
  void build(std::size_t lo, std::size_t hi, int axis) {
    const std::size_t mid = (lo + hi) / 2;
    std::nth_element(idx_.begin() + static_cast<std::ptrdiff_t>(lo), idx_.begin() + static_cast<std::ptrdiff_t>(mid),
                     idx_.begin() + static_cast<std::ptrdiff_t>(hi),
                     [&](std::uint32_t a, std::uint32_t b) { return pts_[a][axis] < pts_[b][axis]; });
    Eigen::Vector3f mn = pts_[idx_[lo]], mx = mn;
    for (std::size_t i = lo + 1; i < hi; ++i) {
      mn = mn.cwiseMin(pts_[idx_[i]]);
      mx = mx.cwiseMax(pts_[idx_[i]]);
    }
    lo_[mid] = mn;
    hi_[mid] = mx;
    if (mid > lo) build(lo, mid, (axis + 1) % 3);
    if (mid + 1 < hi) build(mid + 1, hi, (axis + 1) % 3);
  }
  float box_distance2(std::size_t node, const Eigen::Vector3f& q) const {
    const Eigen::Vector3f d = (lo_[node] - q).cwiseMax(q - hi_[node]).cwiseMax(0.0f);
    return d.squaredNorm();
  }
  void search(std::size_t lo, std::size_t hi, int axis, const Eigen::Vector3f& q, std::pair<std::uint32_t, float>& best) const {
    if (lo >= hi) return;
    const std::size_t mid = (lo + hi) / 2;
    if (box_distance2(mid, q) >= best.second) return;
    const std::uint32_t id = idx_[mid];
    const float d2 = (pts_[id] - q).squaredNorm();
    if (d2 < best.second) best = {id, d2};
    const float diff = q[axis] - pts_[id][axis];
    const int next = (axis + 1) % 3;
    if (diff < 0) {
      search(lo, mid, next, q, best);
      search(mid + 1, hi, next, q, best);
    } else {
      search(mid + 1, hi, next, q, best);
      search(lo, mid, next, q, best);
    }
  }
  const std::vector<Eigen::Vector3f>& pts_;
  std::vector<std::uint32_t> idx_;
  std::vector<Eigen::Vector3f> lo_, hi_;  ///< subtree bounding boxes, indexed by the subtree's root position
};

}  // namespace pose::detail
