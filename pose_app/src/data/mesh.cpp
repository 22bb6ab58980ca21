#include <algorithm>
#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "pose/mesh.hpp"

namespace pose {

int closed_surface_orientation(const Mesh& mesh) {
  if (mesh.faces.empty()) return 0;
  // Each face's directed edges as (from, to) keys; closed and consistently wound means every key occurs once and
  // its reverse occurs once.
  std::vector<std::uint64_t> edges;
  edges.reserve(3 * mesh.faces.size());
  for (const auto& f : mesh.faces) {
    if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]) return 0;
    for (int k = 0; k < 3; ++k) edges.push_back(std::uint64_t{f[k]} << 32 | f[(k + 1) % 3]);
  }
  std::sort(edges.begin(), edges.end());
  if (std::adjacent_find(edges.begin(), edges.end()) != edges.end()) return 0;
  for (const std::uint64_t e : edges)
    if (!std::binary_search(edges.begin(), edges.end(), (e << 32) | (e >> 32))) return 0;
  // Signed volume (times 6), by the divergence theorem: positive when the faces turn counter-clockwise outwards.
  double volume = 0;
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3d a = mesh.vertices[f[0]].cast<double>(), b = mesh.vertices[f[1]].cast<double>(),
                          c = mesh.vertices[f[2]].cast<double>();
    volume += a.dot(b.cross(c));
  }
  return volume > 0 ? 1 : volume < 0 ? -1 : 0;
}

}  // namespace pose
