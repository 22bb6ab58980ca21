#pragma once
// One RGB-D test frame with what every stage needs from it: the camera, the raw depth, the colour image and the
// camera-space point of every pixel (mm; NaN where the depth is missing).

#include <Eigen/Core>

#include "pose/bop.hpp"
#include "pose/image.hpp"

namespace pose {

struct Frame {
  int scene_id = 0, im_id = 0;
  Camera camera;
  DepthImage depth;
  RgbImage rgb;                      ///< empty (0 x 0) if the dataset has no colour image for the frame
  Image<Eigen::Vector3f> points;     ///< back_project(depth, camera)
  /// Unit surface normals facing the camera (frame_normals; NaN where none), for checking that a pose's surface
  /// faces as the depth does; empty if not computed, and then nothing checks them.
  Image<Eigen::Vector3f> normals;
};

/// The normals a Frame carries: depth_normals of its points over 3 pixels to either side (max jump 30 mm).
Image<Eigen::Vector3f> frame_normals(const Image<Eigen::Vector3f>& points);

/// Fills what a frame derives from its depth and camera: points (back_project) and normals (frame_normals).
void derive_geometry(Frame& f);

/// Reads depth (required) and colour (optional) of a frame of a loaded scene; depth 0 and 65535 mean none (65535 is
/// set to 0), depth in mm is raw x the scene's depth_scale. Throws DataError naming the file if
/// the frame is not in the scene, an image is malformed, or the image sizes disagree with the camera.
Frame load_frame(const Dataset& dataset, const Scene& scene, int im_id);

}  // namespace pose
