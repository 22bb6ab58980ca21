#pragma once
// Neighbourhood graphs over 3D points: k nearest neighbours and all neighbours within a radius.
// Both use a k-d tree (detail/kd_tree.hpp), O(n log n) to build and about O(log n + k) per query.

#include <array>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "gmopt/core/error.hpp"
#include "gmopt/detail/kd_tree.hpp"
#include "gmopt/graph/graph.hpp"

namespace gmopt {

using Point3 = std::array<double, 3>;

namespace detail {
inline void check_points(const std::vector<Point3>& points, const char* who) {
  for (std::size_t i = 0; i < points.size(); ++i)
    for (double c : points[i])
      if (!std::isfinite(c)) throw ModelError(std::string(who) + ": point " + std::to_string(i) + " is not finite");
}
}  // namespace detail

/// Symmetric k-nearest-neighbour graph: u and v are joined when v is among the k nearest of u or u among the k
/// nearest of v. Ties at the k-th distance are broken by the smaller node id.
inline Graph knn_graph(const std::vector<Point3>& points, std::size_t k) {
  detail::check_points(points, "knn_graph");
  const detail::KdTree tree(points);
  std::vector<Edge> edges;
  edges.reserve(points.size() * k);
  std::vector<std::size_t> found;
  for (std::size_t u = 0; u < points.size(); ++u) {
    tree.k_nearest(points[u], k, u, found);
    for (std::size_t v : found) edges.push_back(Edge{static_cast<NodeId>(std::min(u, v)), static_cast<NodeId>(std::max(u, v))});
  }
  std::sort(edges.begin(), edges.end(), [](const Edge& a, const Edge& b) { return a.u != b.u ? a.u < b.u : a.v < b.v; });
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  return Graph(points.size(), std::move(edges));
}

/// Graph joining every pair of points at Euclidean distance <= radius.
inline Graph radius_graph(const std::vector<Point3>& points, double radius) {
  detail::check_points(points, "radius_graph");
  if (!(radius >= 0)) throw ModelError("radius_graph: radius must be >= 0");
  const detail::KdTree tree(points);
  std::vector<Edge> edges;
  std::vector<std::size_t> found;
  for (std::size_t u = 0; u < points.size(); ++u) {
    tree.within_radius(points[u], radius, found);
    std::sort(found.begin(), found.end());
    for (std::size_t v : found)
      if (v > u) edges.push_back(Edge{static_cast<NodeId>(u), static_cast<NodeId>(v)});
  }
  return Graph(points.size(), std::move(edges));
}

}  // namespace gmopt
