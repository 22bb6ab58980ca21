#pragma once
// A small static k-d tree over 3D points for the neighbourhood builders. Not API.

#include <algorithm>
#include <array>
#include <cstddef>
#include <numeric>
#include <queue>
#include <utility>
#include <vector>

namespace gmopt::detail {

class KdTree {
 public:
  using Point = std::array<double, 3>;

  explicit KdTree(const std::vector<Point>& points) : points_(points), index_(points.size()) {
    std::iota(index_.begin(), index_.end(), std::size_t{0});
    if (!index_.empty()) build(0, index_.size(), 0);
  }

  /// The k nearest points to q, excluding point `self`; ordered by (distance, id).
  void k_nearest(const Point& q, std::size_t k, std::size_t self, std::vector<std::size_t>& out) const {
    out.clear();
    if (k == 0 || index_.empty()) return;
    Heap heap;  // max-heap on (d2, id): the current k best
    search_knn(0, index_.size(), 0, q, k, self, heap);
    out.resize(heap.size());
    for (std::size_t i = heap.size(); i-- > 0;) {
      out[i] = heap.top().second;
      heap.pop();
    }
  }

  /// All points within `radius` of q (q's own index included if it is one of the points).
  void within_radius(const Point& q, double radius, std::vector<std::size_t>& out) const {
    out.clear();
    if (!index_.empty()) search_radius(0, index_.size(), 0, q, radius * radius, out);
  }

 private:
  using Entry = std::pair<double, std::size_t>;
  using Heap = std::priority_queue<Entry>;

  static double dist2(const Point& a, const Point& b) {
    const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    return dx * dx + dy * dy + dz * dz;
  }

  // The node of range [lo, hi) is its median element; axis cycles with depth.
  void build(std::size_t lo, std::size_t hi, int axis) {
    if (hi - lo <= 1) return;
    const std::size_t mid = lo + (hi - lo) / 2;
    std::nth_element(index_.begin() + static_cast<std::ptrdiff_t>(lo), index_.begin() + static_cast<std::ptrdiff_t>(mid),
                     index_.begin() + static_cast<std::ptrdiff_t>(hi),
                     [&](std::size_t a, std::size_t b) { return points_[a][axis] < points_[b][axis]; });
    build(lo, mid, (axis + 1) % 3);
    build(mid + 1, hi, (axis + 1) % 3);
  }

  void search_knn(std::size_t lo, std::size_t hi, int axis, const Point& q, std::size_t k, std::size_t self,
                  Heap& heap) const {
    if (lo >= hi) return;
    const std::size_t mid = lo + (hi - lo) / 2;
    const std::size_t id = index_[mid];
    if (id != self) {
      const Entry e{dist2(points_[id], q), id};
      if (heap.size() < k) {
        heap.push(e);
      } else if (e < heap.top()) {
        heap.pop();
        heap.push(e);
      }
    }
    const double diff = q[axis] - points_[id][axis];
    const int next = (axis + 1) % 3;
    const bool left_first = diff < 0;
    if (left_first) search_knn(lo, mid, next, q, k, self, heap); else search_knn(mid + 1, hi, next, q, k, self, heap);
    // <= so that equal-distance points with smaller ids on the far side are still considered.
    if (heap.size() < k || diff * diff <= heap.top().first) {
      if (left_first) search_knn(mid + 1, hi, next, q, k, self, heap); else search_knn(lo, mid, next, q, k, self, heap);
    }
  }

  void search_radius(std::size_t lo, std::size_t hi, int axis, const Point& q, double r2,
                     std::vector<std::size_t>& out) const {
    if (lo >= hi) return;
    const std::size_t mid = lo + (hi - lo) / 2;
    const std::size_t id = index_[mid];
    if (dist2(points_[id], q) <= r2) out.push_back(id);
    const double diff = q[axis] - points_[id][axis];
    const int next = (axis + 1) % 3;
    if (diff <= 0 || diff * diff <= r2) search_radius(lo, mid, next, q, r2, out);
    if (diff >= 0 || diff * diff <= r2) search_radius(mid + 1, hi, next, q, r2, out);
  }

  const std::vector<Point>& points_;
  std::vector<std::size_t> index_;
};

}  // namespace gmopt::detail
