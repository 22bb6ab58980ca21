#include "pose/shape_symmetry.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

#include "pose/registration.hpp"
#include "pose/symmetry.hpp"

namespace pose {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// The surface as the search needs it, from one pass over the faces: each face's cumulative area (for sampling), and
/// the centroid and covariance, exact: a triangle of area A and corners v_i contributes A (v_1 + v_2 + v_3) / 3 to
/// the first moment and A / 12 (sum_i v_i v_i^T + s s^T), s = v_1 + v_2 + v_3, to the second.
struct SurfaceMoments {
  std::vector<double> cumulative;
  double area = 0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
};

SurfaceMoments surface_moments(const Mesh& mesh) {
  SurfaceMoments m;
  m.cumulative.reserve(mesh.faces.size());
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3d a = mesh.vertices[f[0]].cast<double>(), b = mesh.vertices[f[1]].cast<double>(),
                          c = mesh.vertices[f[2]].cast<double>(), sum = a + b + c;
    const double A = 0.5 * (b - a).cross(c - a).norm();
    m.area += A;
    m.cumulative.push_back(m.area);
    first += A / 3 * sum;
    second += A / 12 * (a * a.transpose() + b * b.transpose() + c * c.transpose() + sum * sum.transpose());
  }
  if (m.area > 0) {
    m.centroid = first / m.area;
    m.covariance = second / m.area - m.centroid * m.centroid.transpose();
  }
  return m;
}

/// `n` points spread evenly over the surface by area: point i lies in the face where i + phase falls on the faces'
/// cumulative area, at barycentric coordinates of the R2 low-discrepancy sequence (Roberts 2018), folded into the
/// triangle. No random numbers, so the symmetries found do not depend on a seed.
std::vector<Eigen::Vector3f> surface_points(const Mesh& mesh, const SurfaceMoments& surface, int n, double phase) {
  std::vector<Eigen::Vector3f> out;
  out.reserve(static_cast<std::size_t>(std::max(n, 0)));
  constexpr double g1 = 0.7548776662466927, g2 = 0.5698402909980532;  // 1 / plastic number, its square
  for (int i = 0; i < n; ++i) {
    const double at = (static_cast<double>(i) + phase) / n * surface.area;
    const auto face = static_cast<std::size_t>(
        std::lower_bound(surface.cumulative.begin(), surface.cumulative.end(), at) - surface.cumulative.begin());
    const auto& f = mesh.faces[std::min(face, mesh.faces.size() - 1)];
    double u = std::fmod(0.5 + g1 * (i + 1), 1.0), v = std::fmod(0.5 + g2 * (i + 1), 1.0);
    if (u + v > 1) u = 1 - u, v = 1 - v;
    const Eigen::Vector3f& a = mesh.vertices[f[0]];
    out.push_back(a + static_cast<float>(u) * (mesh.vertices[f[1]] - a) + static_cast<float>(v) * (mesh.vertices[f[2]] - a));
  }
  return out;
}

}  // namespace

std::vector<Pose> shape_symmetries(const Mesh& mesh, double diameter_mm, const ShapeSymmetryParams& params) {
  std::vector<Pose> out;
  const SurfaceMoments surface = surface_moments(mesh);
  if (!(surface.area > 0) || params.reference < 4 || params.samples < 1 || params.steps < 2 || !(diameter_mm > 0))
    return out;
  const IcpModel index(surface_points(mesh, surface, params.reference, 0.5));
  const std::vector<Eigen::Vector3f> probes = surface_points(mesh, surface, params.samples, 0.25);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> axes(surface.covariance);
  // The mean distance is over the limit once the sum is: most turns of most shapes are told so by a few probes.
  const double budget = params.tolerance * diameter_mm * static_cast<double>(probes.size());
  for (int a = 0; a < 3; ++a)
    for (int k = 1; k < params.steps; ++k) {
      const Pose s = about_axis(SymmetryAxis{axes.eigenvectors().col(a).normalized(), surface.centroid},
                                2 * kPi * k / params.steps);
      double sum = 0;
      for (std::size_t i = 0; i < probes.size() && sum <= budget; ++i)
        sum += std::sqrt(static_cast<double>(index.nearest(s.apply(probes[i].cast<double>()).cast<float>()).second));
      if (sum <= budget) out.push_back(s);
    }
  return out;
}

std::vector<Pose> object_shape_symmetries(const ModelInfo& info, const Mesh& mesh, const ShapeSymmetryParams& params) {
  return info.symmetric ? std::vector<Pose>{} : shape_symmetries(mesh, info.diameter, params);
}

}  // namespace pose
