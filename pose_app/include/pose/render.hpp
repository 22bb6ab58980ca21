#pragma once
// A CPU z-buffer rasteriser for meshes at a pose through a pinhole camera: depth, mask, per-pixel object
// coordinates (the model-frame point seen at the pixel) and vertex colour with simple Lambertian shading.
// Perspective-correct interpolation (attributes / z interpolated linearly on the image); pixel centres at integer
// coordinates, as in depth.hpp. A LINEMOD model at 640 x 480 takes about a millisecond (bench_pose_geometry).

#include <Eigen/Core>
#include <cstdint>

#include "pose/geometry.hpp"
#include "pose/image.hpp"
#include "pose/mesh.hpp"

namespace pose {

struct RenderOptions {
  bool coordinates = true;  ///< fill object coordinates
  bool color = true;        ///< fill shaded colour (needs vertex colours; grey otherwise)
  Eigen::Vector3f light_direction{0.0f, 0.0f, -1.0f};  ///< towards the light, camera frame
  float ambient = 0.4f, diffuse = 0.6f;
  /// closed_surface_orientation(mesh) to draw only the faces turned towards the camera, 0 to draw every face. Exact
  /// for a closed surface seen from outside, as a ray meets a face turned towards it first; on the closed LM-O models
  /// it takes a tenth to a half off the time.
  int closed_orientation = 0;
  /// Fill the index of the face seen at each pixel (Rendering::face). Cheap, and with neither coordinates nor colour
  /// it keeps the fast depth-only path: scoring looks a pixel's colour up by its face.
  bool face_ids = false;
};

/// Pixels [x0, x1] x [y0, y1], inclusive; empty when x1 < x0 or y1 < y0.
struct PixelBox {
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
  bool empty() const { return x1 < x0 || y1 < y0; }
};

struct Rendering {
  Image<float> depth;                   ///< mm, 0 where the object is not seen
  Image<std::uint8_t> mask;             ///< 1 where the object is seen
  Image<Eigen::Vector3f> coordinates;   ///< model frame, mm (valid where mask); empty unless asked for
  RgbImage color;                       ///< shaded vertex colour (black where not seen); empty unless asked for
  Image<std::uint32_t> face;            ///< index into Mesh::faces (valid where mask); empty unless asked for
  PixelBox covered;                     ///< contains every pixel the object covers (may be a little larger)
};

Rendering render(const Mesh& mesh, const Pose& pose, const Camera& camera, const RenderOptions& options = {});

/// The same into `out`, reusing its buffers: when they already have the camera's size, only the part that the last
/// rendering into them covered is cleared. Scoring renders one pose per hypothesis, and a fresh 640 x 480 buffer for
/// a silhouette of a few thousand pixels cost more than the silhouette.
void render_into(const Mesh& mesh, const Pose& pose, const Camera& camera, const RenderOptions& options, Rendering& out);

}  // namespace pose
