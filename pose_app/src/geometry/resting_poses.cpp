// Resting poses from the mesh: local minima of the centre of mass's height over the sphere of support directions.

#include "pose/resting_poses.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <numeric>
#include <stdexcept>

namespace pose {
namespace {

/// n directions spread evenly over the sphere (the Fibonacci lattice).
std::vector<Eigen::Vector3d> fibonacci_sphere(int n) {
  std::vector<Eigen::Vector3d> d(static_cast<std::size_t>(n));
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / n, r = std::sqrt(std::max(0.0, 1.0 - z * z)), a = golden * i;
    d[static_cast<std::size_t>(i)] = Eigen::Vector3d(r * std::cos(a), r * std::sin(a), z);
  }
  return d;
}

/// The k grid directions nearest to each. Two unit vectors whose z differ by more than r are more than r apart
/// (the chord is at least the z difference), so each direction compares only the directions in a band of z around
/// its own, and ranks those of them within r, r widened until k lie within it: the same neighbours, in the same
/// order, as comparing every pair, at a small fraction of the n^2 cost.
std::vector<std::vector<int>> grid_neighbours(const std::vector<Eigen::Vector3d>& d, int k) {
  const int n = static_cast<int>(d.size());
  const int kk = std::min(k, n - 1);
  std::vector<int> by_z(d.size());
  std::iota(by_z.begin(), by_z.end(), 0);
  std::sort(by_z.begin(), by_z.end(), [&](int a, int b) { return d[static_cast<std::size_t>(a)].z() < d[static_cast<std::size_t>(b)].z(); });
  std::vector<int> rank(d.size());
  for (int r = 0; r < n; ++r) rank[static_cast<std::size_t>(by_z[static_cast<std::size_t>(r)])] = r;
  const double spacing = std::sqrt(4 * M_PI / std::max(n, 1));  // the typical distance between grid neighbours
  std::vector<std::vector<int>> out(d.size());
  std::vector<std::pair<double, int>> by;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d& di = d[static_cast<std::size_t>(i)];
    for (double r = 3 * spacing;; r *= 2) {
      by.clear();
      for (int step : {-1, 1})
        for (int q = rank[static_cast<std::size_t>(i)] + step; q >= 0 && q < n; q += step) {
          const int j = by_z[static_cast<std::size_t>(q)];
          const Eigen::Vector3d& dj = d[static_cast<std::size_t>(j)];
          if (std::abs(dj.z() - di.z()) > r) break;
          // Only those within r (give or take rounding) are ranked, by the dot the full comparison would take.
          if (di.x() * dj.x() + di.y() * dj.y() + di.z() * dj.z() >= 1 - r * r / 2 - 1e-9) by.emplace_back(-di.dot(dj), j);
        }
      const std::size_t m = std::min(static_cast<std::size_t>(kk), by.size());
      std::partial_sort(by.begin(), by.begin() + static_cast<std::ptrdiff_t>(m), by.end());
      // k ranked, the k-th within r (dot >= 1 - r^2 / 2): every direction outside the band is farther. At r >= 2
      // the band holds them all.
      if (r >= 2 || (m == static_cast<std::size_t>(kk) && (m == 0 || -by[m - 1].first >= 1 - r * r / 2))) {
        for (std::size_t q = 0; q < m; ++q) out[static_cast<std::size_t>(i)].push_back(by[q].second);
        break;
      }
    }
  }
  return out;
}

/// The support function max_v v . d over the vertices, written out on their coordinates so that it stays a tight
/// loop in unoptimised and sanitizer builds too. The terms are grouped as Eigen's dot groups them, x + (z + y), and
/// so are the fused multiply-adds a compiler makes of them: the value is the one v.dot(d) gives.
static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float), "a vertex is three packed floats");

float support_height(const std::vector<Eigen::Vector3f>& vertices, const Eigen::Vector3f& d) {
  const float dx = d.x(), dy = d.y(), dz = d.z();
  const float* p = vertices.empty() ? nullptr : vertices.front().data();
  float h = -INFINITY;
  for (std::size_t k = 0, n = vertices.size(); k < n; ++k, p += 3) h = std::max(h, p[0] * dx + (p[2] * dz + p[1] * dy));
  return h;
}

}  // namespace

Eigen::Vector3d centre_of_mass(const Mesh& mesh) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  for (const auto& v : mesh.vertices) {
    lo = lo.cwiseMin(v.cast<double>());
    hi = hi.cwiseMax(v.cast<double>());
  }
  double volume = 0, area = 0;
  Eigen::Vector3d solid = Eigen::Vector3d::Zero(), surface = Eigen::Vector3d::Zero();
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3d a = mesh.vertices[f[0]].cast<double>(), b = mesh.vertices[f[1]].cast<double>(),
                          c = mesh.vertices[f[2]].cast<double>();
    const double v6 = a.dot(b.cross(c));  // six times the signed volume of the tetrahedron (0, a, b, c)
    volume += v6;
    solid += v6 * (a + b + c);  // its centroid is (a + b + c) / 4
    const double s = 0.5 * (b - a).cross(c - a).norm();
    area += s;
    surface += s * (a + b + c) / 3.0;
  }
  if (closed_surface_orientation(mesh) != 0 && std::abs(volume) > 1e-9 * std::pow((hi - lo).norm(), 3)) {
    const Eigen::Vector3d c = solid / (4.0 * volume);
    if ((c.array() >= lo.array()).all() && (c.array() <= hi.array()).all()) return c;
  }
  if (area > 0) return surface / area;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& v : mesh.vertices) mean += v.cast<double>();
  return mean / static_cast<double>(std::max<std::size_t>(1, mesh.vertices.size()));
}

std::vector<RestingPose> resting_poses(const Mesh& mesh, int directions, double min_probability) {
  if (mesh.vertices.empty()) throw std::invalid_argument("resting_poses: the mesh has no vertices");
  directions = std::max(directions, 100);
  const std::vector<Eigen::Vector3d> dirs = fibonacci_sphere(directions);
  const Eigen::Vector3d com = centre_of_mass(mesh);
  std::vector<double> support(dirs.size()), height(dirs.size());
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    const float h = support_height(mesh.vertices, dirs[i].cast<float>());
    support[i] = h;
    height[i] = h - com.dot(dirs[i]);
  }
  // Steepest descent on the grid: each direction points to its lowest neighbour if that is lower.
  const auto neighbours = grid_neighbours(dirs, 12);
  std::vector<int> next(dirs.size());
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    int best = static_cast<int>(i);
    for (int j : neighbours[i])
      if (height[static_cast<std::size_t>(j)] < height[static_cast<std::size_t>(best)]) best = j;
    next[i] = best;
  }
  std::vector<int> basin(dirs.size(), 0);
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    int k = static_cast<int>(i);
    while (next[static_cast<std::size_t>(k)] != k) k = next[static_cast<std::size_t>(k)];  // heights fall strictly
    ++basin[static_cast<std::size_t>(k)];
  }
  // U is piecewise linear: along a ridge of the support function (a long face's edge) a valley can be narrower than
  // the grid, and a grid point on its floor sees only higher neighbours. Each grid minimum therefore descends on
  // the sphere itself (pattern search, steps from 4 degrees down to 0.02), and minima that meet are one.
  const auto U = [&](const Eigen::Vector3d& d) {
    return static_cast<double>(support_height(mesh.vertices, d.cast<float>())) - com.dot(d);
  };
  std::vector<std::pair<Eigen::Vector3d, int>> minima;  // refined direction, grid points settling there
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    if (basin[i] == 0) continue;
    Eigen::Vector3d d = dirs[i];
    double u = U(d);
    for (double step = 4.0 * M_PI / 180; step > 0.02 * M_PI / 180; step /= 2) {
      for (bool moved = true; moved;) {
        moved = false;
        const Eigen::Vector3d e1 = d.unitOrthogonal(), e2 = d.cross(e1);
        for (int k = 0; k < 8 && !moved; ++k) {
          const double a = k * M_PI / 4;
          const Eigen::Vector3d c = (d + std::tan(step) * (std::cos(a) * e1 + std::sin(a) * e2)).normalized();
          const double uc = U(c);
          if (uc < u - 1e-9) {
            d = c;
            u = uc;
            moved = true;
          }
        }
      }
    }
    bool merged = false;
    for (auto& [m, count] : minima)
      if (m.dot(d) > std::cos(2.0 * M_PI / 180)) {
        count += basin[i];
        merged = true;
        break;
      }
    if (!merged) minima.emplace_back(d, basin[i]);
  }
  std::vector<RestingPose> out;
  double kept = 0;
  for (const auto& [d, count] : minima) {
    const double p = static_cast<double>(count) / static_cast<double>(dirs.size());
    if (p < min_probability) continue;
    out.push_back(RestingPose{d, U(d) + com.dot(d), p});
    kept += p;
  }
  if (out.empty()) {  // every basin tiny (a sphere): the single lowest direction
    const auto lowest = static_cast<std::size_t>(std::min_element(height.begin(), height.end()) - height.begin());
    out.push_back(RestingPose{dirs[lowest], support[lowest], 1.0});
    kept = 1.0;
  }
  for (RestingPose& r : out) r.probability /= kept;
  std::sort(out.begin(), out.end(), [](const RestingPose& a, const RestingPose& b) { return a.probability > b.probability; });
  // Surfaces: poses the object rolls between without lifting its centre of mass (the lying poses of a cylinder).
  // Two poses less than 60 degrees apart are on one surface when the height halfway between them is no more than
  // 0.5 % of the object's size above theirs.
  double size = 0;
  for (const auto& v : mesh.vertices) size = std::max(size, (v.cast<double>() - com).norm());
  std::vector<int> surface(out.size());
  std::iota(surface.begin(), surface.end(), 0);
  const std::function<int(int)> root = [&](int k) { return surface[static_cast<std::size_t>(k)] == k ? k : surface[static_cast<std::size_t>(k)] = root(surface[static_cast<std::size_t>(k)]); };
  for (std::size_t a = 0; a < out.size(); ++a)
    for (std::size_t b = a + 1; b < out.size(); ++b) {
      if (out[a].down.dot(out[b].down) < 0.5) continue;
      const Eigen::Vector3d mid = (out[a].down + out[b].down).normalized();
      const double ua = out[a].support - com.dot(out[a].down), ub = out[b].support - com.dot(out[b].down);
      if (U(mid) <= std::max(ua, ub) + 0.005 * size) surface[static_cast<std::size_t>(root(static_cast<int>(a)))] = root(static_cast<int>(b));
    }
  std::map<int, double> surface_probability;
  for (std::size_t k = 0; k < out.size(); ++k) surface_probability[root(static_cast<int>(k))] += out[k].probability;
  std::map<int, int> number;
  for (const auto& [r, p] : surface_probability) number.emplace(r, static_cast<int>(number.size()));
  for (std::size_t k = 0; k < out.size(); ++k) {
    const int r = root(static_cast<int>(k));
    out[k].surface = number.at(r);
    out[k].placement = out[k].probability / surface_probability.at(r) / static_cast<double>(surface_probability.size());
  }
  return out;
}

Pose rest_on_plane(const RestingPose& rest, const Eigen::Vector3d& point, const Eigen::Vector3d& up, double azimuth) {
  const Eigen::Vector3d n = up.normalized();
  Pose p;
  p.R = Eigen::AngleAxisd(azimuth, n).toRotationMatrix() *
        Eigen::Quaterniond::FromTwoVectors(rest.down.normalized(), -n).toRotationMatrix();
  // A vertex v lies (R v + t) . n = t . n - v . down above the origin along n; the support vertices, with
  // v . down = support, lie on the plane when t . n = point . n + support.
  p.t = point + rest.support * n;
  return p;
}

}  // namespace pose
