#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "pose/depth.hpp"

namespace pose {

Image<Eigen::Vector3f> back_project(const DepthImage& depth, const Camera& camera) {
  Image<Eigen::Vector3f> out;
  out.width = depth.width;
  out.height = depth.height;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  out.pixels.assign(depth.pixels.size(), Eigen::Vector3f(nan, nan, nan));
  const double ifx = 1.0 / camera.fx, ify = 1.0 / camera.fy;
  for (int v = 0; v < depth.height; ++v)
    for (int u = 0; u < depth.width; ++u) {
      const std::uint16_t raw = depth.at(u, v);
      if (raw == 0) continue;
      const double z = raw * camera.depth_scale;
      out.at(u, v) = Eigen::Vector3f(static_cast<float>((u - camera.cx) * z * ifx), static_cast<float>((v - camera.cy) * z * ify),
                                     static_cast<float>(z));
    }
  return out;
}

Image<Eigen::Vector3f> depth_normals(const Image<Eigen::Vector3f>& points, float max_jump_mm, int step) {
  const int s = std::max(1, step);
  Image<Eigen::Vector3f> out;
  out.width = points.width;
  out.height = points.height;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  out.pixels.assign(points.pixels.size(), Eigen::Vector3f(nan, nan, nan));
  for (int v = s; v + s < points.height; ++v)
    for (int u = s; u + s < points.width; ++u) {
      const Eigen::Vector3f& c = points.at(u, v);
      const Eigen::Vector3f dx = points.at(u + s, v) - points.at(u - s, v);
      const Eigen::Vector3f dy = points.at(u, v + s) - points.at(u, v - s);
      if (!c.allFinite() || !dx.allFinite() || !dy.allFinite()) continue;
      if (std::abs(dx.z()) > max_jump_mm || std::abs(dy.z()) > max_jump_mm) continue;
      Eigen::Vector3f n = dx.cross(dy);
      const float len = n.norm();
      if (!(len > 0)) continue;
      n /= len;
      if (n.dot(c) > 0) n = -n;  // towards the camera
      out.at(u, v) = n;
    }
  return out;
}

}  // namespace pose
