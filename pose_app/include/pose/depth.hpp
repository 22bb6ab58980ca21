#pragma once
// Depth images as 3D points: back-projection through the pinhole camera, and normals from depth.
// Pixel (u, v) has its centre at integer coordinates (OpenCV's convention, the one BOP's cam_K uses):
//   X = (u - cx) z / fx,  Y = (v - cy) z / fy,  Z = z = raw depth x depth_scale (mm).

#include <Eigen/Core>
#include <vector>

#include "pose/geometry.hpp"
#include "pose/image.hpp"

namespace pose {

/// One camera-space point per pixel (mm); pixels without depth get NaN.
Image<Eigen::Vector3f> back_project(const DepthImage& depth, const Camera& camera);

/// Unit normals from central differences of the points `step` pixels to either side, facing the camera; NaN where
/// such a neighbour is missing or the surface jumps between them by more than max_jump_mm. A wider step averages
/// the sensor's depth noise out of the normal: at 1 m a Kinect's depth steps of 2.9 mm over the 3.5 mm a one-pixel
/// central difference spans tilt its normal by up to 40 degrees, over three pixels by 15.
Image<Eigen::Vector3f> depth_normals(const Image<Eigen::Vector3f>& points, float max_jump_mm = 20.0f, int step = 1);

}  // namespace pose
