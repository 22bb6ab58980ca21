#pragma once
// Triangle meshes from PLY files (ASCII and binary little-endian; vertex normals and colours when present), as the
// BOP models/ and models_eval/ folders hold them.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace pose {

struct Mesh {
  std::vector<Eigen::Vector3f> vertices;  ///< mm, model frame
  std::vector<Eigen::Vector3f> normals;   ///< empty if the file has none
  std::vector<std::array<std::uint8_t, 3>> colors;  ///< RGB per vertex, empty if the file has none
  std::vector<std::array<std::uint32_t, 3>> faces;  ///< triangles (polygons are fanned)
};

/// Whether every vertex has a colour (a mesh without them renders grey and teaches colour nothing).
inline bool has_vertex_colours(const Mesh& m) { return !m.colors.empty() && m.colors.size() == m.vertices.size(); }

/// Reads a PLY file. Throws DataError naming the file and what is wrong (bad header, wrong counts, truncated
/// data, indices out of range, big-endian data).
Mesh read_ply(const std::string& path);
/// Parses PLY bytes; `name` is used in error messages.
Mesh parse_ply(std::string_view bytes, const std::string& name);

/// +1 when the faces form a closed, consistently wound surface of positive signed volume (counter-clockwise seen
/// from outside), -1 when such a surface is wound the other way, 0 otherwise: some directed edge is not used exactly
/// once with its reverse used exactly once (a hole, a seam of duplicated vertices, a flipped or repeated face, an
/// edge of more than two faces), a face repeats a vertex, or the volume is 0. Seen from outside, such a surface shows
/// only faces turned towards the camera, so a renderer may skip the others (RenderOptions::closed_orientation).
int closed_surface_orientation(const Mesh& mesh);

}  // namespace pose
