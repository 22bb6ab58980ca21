#pragma once
// Simple closed meshes for synthetic scenes (internal): clutter, occluders and distractors. Flat-shaded boxes,
// cylinders and ellipsoids centred at the origin, one colour per face.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdint>

#include "pose/mesh.hpp"

namespace pose::detail {

inline void add_quad(Mesh& m, const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c,
              const Eigen::Vector3f& d, const std::array<std::uint8_t, 3>& color) {
  const Eigen::Vector3f n = (b - a).cross(c - a).normalized();
  const auto base = static_cast<std::uint32_t>(m.vertices.size());
  for (const auto& p : {a, b, c, d}) {
    m.vertices.push_back(p);
    m.normals.push_back(n);
    m.colors.push_back(color);
  }
  m.faces.push_back({base, base + 1, base + 2});
  m.faces.push_back({base, base + 2, base + 3});
}

/// An axis-aligned box centred at the origin (model frame), flat-shaded.
inline Mesh make_box(const Eigen::Vector3f& half, const std::array<std::uint8_t, 3>& color) {
  Mesh m;
  const float x = half.x(), y = half.y(), z = half.z();
  const Eigen::Vector3f p[8] = {{-x, -y, -z}, {x, -y, -z}, {x, y, -z}, {-x, y, -z},
                                {-x, -y, z},  {x, -y, z},  {x, y, z},  {-x, y, z}};
  add_quad(m, p[0], p[3], p[2], p[1], color);
  add_quad(m, p[4], p[5], p[6], p[7], color);
  add_quad(m, p[0], p[1], p[5], p[4], color);
  add_quad(m, p[2], p[3], p[7], p[6], color);
  add_quad(m, p[1], p[2], p[6], p[5], color);
  add_quad(m, p[0], p[4], p[7], p[3], color);
  return m;
}

/// A cylinder along z centred at the origin.
inline Mesh make_cylinder(float radius, float half_height, const std::array<std::uint8_t, 3>& color, int segments = 24) {
  Mesh m;
  for (int i = 0; i < segments; ++i) {
    const float a0 = 2 * float(M_PI) * i / segments, a1 = 2 * float(M_PI) * (i + 1) / segments;
    const Eigen::Vector3f b0(radius * std::cos(a0), radius * std::sin(a0), -half_height);
    const Eigen::Vector3f b1(radius * std::cos(a1), radius * std::sin(a1), -half_height);
    const Eigen::Vector3f t0 = b0 + Eigen::Vector3f(0, 0, 2 * half_height), t1 = b1 + Eigen::Vector3f(0, 0, 2 * half_height);
    add_quad(m, b0, b1, t1, t0, color);
    const auto base = static_cast<std::uint32_t>(m.vertices.size());
    for (const auto& p : {Eigen::Vector3f(0, 0, half_height), t0, t1, Eigen::Vector3f(0, 0, -half_height), b1, b0}) {
      m.vertices.push_back(p);
      m.normals.push_back(Eigen::Vector3f(0, 0, p.z() > 0 ? 1.0f : -1.0f));
      m.colors.push_back(color);
    }
    m.faces.push_back({base, base + 1, base + 2});
    m.faces.push_back({base + 3, base + 4, base + 5});
  }
  return m;
}

/// An ellipsoid with half-axes `half` (a UV sphere of `rings` x `segments` quads, scaled), outward normals.
inline Mesh make_ellipsoid(const Eigen::Vector3f& half, const std::array<std::uint8_t, 3>& color, int rings = 12,
                           int segments = 18) {
  Mesh m;
  const auto point = [&](int i, int j) {
    const float th = float(M_PI) * i / rings, ph = 2 * float(M_PI) * j / segments;
    return Eigen::Vector3f(half.x() * std::sin(th) * std::cos(ph), half.y() * std::sin(th) * std::sin(ph), half.z() * std::cos(th));
  };
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const auto base = static_cast<std::uint32_t>(m.vertices.size());
      for (const Eigen::Vector3f& p : {point(i, j), point(i + 1, j), point(i + 1, j + 1), point(i, j + 1)}) {
        m.vertices.push_back(p);
        m.normals.push_back(p.cwiseQuotient(half.cwiseProduct(half)).normalized());
        m.colors.push_back(color);
      }
      m.faces.push_back({base, base + 1, base + 2});
      m.faces.push_back({base, base + 2, base + 3});
    }
  return m;
}

}  // namespace pose::detail
