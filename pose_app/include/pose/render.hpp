#pragma once
// A CPU z-buffer rasteriser for meshes at a pose through a pinhole camera: depth, mask, per-pixel object
// coordinates (the model-frame point seen at the pixel) and vertex colour with simple Lambertian shading.
// Perspective-correct interpolation (attributes / z interpolated linearly on the image); pixel centres at integer
// coordinates, as in depth.hpp. A LINEMOD model at 640 x 480 takes a few milliseconds.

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
};

struct Rendering {
  Image<float> depth;                   ///< mm, 0 where the object is not seen
  Image<std::uint8_t> mask;             ///< 1 where the object is seen
  Image<Eigen::Vector3f> coordinates;   ///< model frame, mm (valid where mask)
  RgbImage color;                       ///< shaded vertex colour (black where not seen)
};

Rendering render(const Mesh& mesh, const Pose& pose, const Camera& camera, const RenderOptions& options = {});

}  // namespace pose
