#pragma once
// A synthetic model with the shape of the pose CRF's stage one (Michel et al. 2017, Sec. 4.3): a grid of nodes with
// 3D scene points, 12 object-coordinate candidates per node plus an outlier label, and the pairwise cost
//   theta(a, b) = beta | |c_u(a) - c_v(b)| - |x_u - x_v| |   for two inlier labels, if |x_u - x_v| <= D, else +inf,
//   beta gamma between an inlier and the outlier, 0 between two outliers.
// The scene is a tilted plane about 1 m away; a quarter of each node's candidates are near its true object
// coordinate, the rest random points of the object's bounding box. Deterministic for a seed.

#include <cmath>
#include <cstddef>
#include <random>
#include <vector>

#include "gmopt/detail/min_convolution.hpp"
#include "gmopt/graph/grid.hpp"
#include "gmopt/model/functor_model.hpp"

namespace gmopt::bench {

struct PoseLikeData {
  static constexpr Label kInliers = 12;
  static constexpr Label kLabels = kInliers + 1;
  std::size_t width = 0, height = 0;
  float diameter = 0.2f, beta = 23.1f, gamma = 0.0048f, alpha = 0.21f;
  std::vector<float> sx, sy, sz;              ///< scene point per node
  std::vector<float> cx, cy, cz;              ///< candidates, kInliers per node
  std::vector<float> unary;                   ///< kLabels per node
};

inline PoseLikeData make_pose_like_data(std::size_t width, std::size_t height, unsigned seed) {
  PoseLikeData d;
  d.width = width;
  d.height = height;
  const std::size_t n = width * height;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(0, 1), box(-0.1f, 0.1f);
  std::normal_distribution<float> noise(0, 0.004f);
  d.sx.resize(n);
  d.sy.resize(n);
  d.sz.resize(n);
  d.cx.resize(n * d.kInliers);
  d.cy.resize(n * d.kInliers);
  d.cz.resize(n * d.kInliers);
  d.unary.resize(n * d.kLabels);
  const float pixel = 0.0034f;  // 2x2 pixels at 1 m with f = 575
  for (std::size_t y = 0; y < height; ++y) {
    for (std::size_t x = 0; x < width; ++x) {
      const std::size_t u = y * width + x;
      const float px = (static_cast<float>(x) - width / 2.0f) * pixel, py = (static_cast<float>(y) - height / 2.0f) * pixel;
      d.sx[u] = px;
      d.sy[u] = py;
      d.sz[u] = 1.0f + 0.3f * px + noise(rng);
      // The "object" occupies a window in the middle; its coordinates are the scene point relative to its centre.
      const bool on_object = std::abs(px) < 0.08f && std::abs(py) < 0.08f;
      float p_object = on_object ? 0.5f + 0.5f * unit(rng) : 0.3f * unit(rng);
      for (Label l = 0; l < d.kInliers; ++l) {
        const std::size_t k = u * d.kInliers + l;
        if (on_object && l % 4 == 0) {
          d.cx[k] = px + noise(rng);
          d.cy[k] = py + noise(rng);
          d.cz[k] = d.sz[u] - 1.0f + noise(rng);
        } else {
          d.cx[k] = box(rng);
          d.cy[k] = box(rng);
          d.cz[k] = box(rng);
        }
        d.unary[u * d.kLabels + l] = (1 - p_object) * d.alpha;
      }
      d.unary[u * d.kLabels + d.kInliers] = p_object * d.alpha;  // the paper: sum over the 12 labels of p alpha / 12
    }
  }
  return d;
}

/// The pairwise functor, with the whole-table fill that TRW-S asks for.
struct PosePairwise {
  const PoseLikeData* d;

  float scene_distance(NodeId u, NodeId v) const {
    const float dx = d->sx[u] - d->sx[v], dy = d->sy[u] - d->sy[v], dz = d->sz[u] - d->sz[v];
    return std::sqrt(dx * dx + dy * dy + dz * dz);
  }
  float operator()(NodeId u, NodeId v, Label a, Label b) const {
    constexpr Label o = PoseLikeData::kInliers;
    if (a == o && b == o) return 0.0f;
    if (a == o || b == o) return d->beta * d->gamma;
    const float duv = scene_distance(u, v);
    if (duv > d->diameter) return infinity<float>();
    const std::size_t i = u * o + a, j = v * o + b;
    const float dx = d->cx[i] - d->cx[j], dy = d->cy[i] - d->cy[j], dz = d->cz[i] - d->cz[j];
    return d->beta * std::abs(std::sqrt(dx * dx + dy * dy + dz * dz) - duv);
  }
  /// Rows are labels of u, in either order of u and v (the cost is symmetric in the pair). Squared distances,
  /// then square roots, then the cost, each a flat loop over all 144 inlier pairs, so all three vectorise.
  void table(NodeId u, NodeId v, float* out) const {
    constexpr Label o = PoseLikeData::kInliers, L = PoseLikeData::kLabels;
    const float duv = scene_distance(u, v);
    const float bg = d->beta * d->gamma;
    if (duv > d->diameter) {
      for (Label a = 0; a < o; ++a) {
        for (Label b = 0; b < o; ++b) out[a * L + b] = infinity<float>();
        out[a * L + o] = bg;
      }
    } else {
      const float* ux = &d->cx[u * o];
      const float* uy = &d->cy[u * o];
      const float* uz = &d->cz[u * o];
      const float* vx = &d->cx[v * o];
      const float* vy = &d->cy[v * o];
      const float* vz = &d->cz[v * o];
      float dist[o * o];
      for (Label a = 0; a < o; ++a)
        for (Label b = 0; b < o; ++b) {
          const float dx = ux[a] - vx[b], dy = uy[a] - vy[b], dz = uz[a] - vz[b];
          dist[a * o + b] = dx * dx + dy * dy + dz * dz;
        }
      for (Label i = 0; i < o * o; ++i) dist[i] = std::sqrt(dist[i]);
      const float beta = d->beta;
      for (Label a = 0; a < o; ++a) {
        float* row = out + a * L;
        for (Label b = 0; b < o; ++b) row[b] = beta * std::abs(dist[a * o + b] - duv);
        row[o] = bg;
      }
    }
    for (Label b = 0; b < o; ++b) out[o * L + b] = bg;
    out[o * L + o] = 0.0f;
  }

  /// out[b] = min_a [ h[a] + theta(a, b) ], rows a = labels of `from`, without writing the table. The outlier row
  /// and column are constants, so only the 12 x 12 inlier block needs distances; an inlier a with h[a] no lower than
  /// h[outlier] + beta gamma cannot lower any entry (every entry is at most that) and is skipped.
  void min_convolve(NodeId from, NodeId to, const float* h, float* out) const {
    constexpr Label o = PoseLikeData::kInliers;
    const float duv = scene_distance(from, to);
    const float bg = d->beta * d->gamma;
    // Four running minima (min_value), not one: that is a serial chain of 11 compares, an eighth of the whole run
    // (and a fixed-length fold, min_value_fixed, measured 20 % slower here).
    const float h_inlier_min = gmopt::detail::min_value(h, o);
    const float via_outlier = h[o] + bg;
    out[o] = h_inlier_min + bg < h[o] ? h_inlier_min + bg : h[o];
    float acc[o];
    for (Label b = 0; b < o; ++b) acc[b] = via_outlier;
    if (duv <= d->diameter) {
      const float* vx = &d->cx[to * o];
      const float* vy = &d->cy[to * o];
      const float* vz = &d->cz[to * o];
      const float beta = d->beta;
      for (Label a = 0; a < o; ++a) {
        const float ha = h[a];
        if (!(ha < via_outlier)) continue;
        const std::size_t i = from * o + a;
        const float ax = d->cx[i], ay = d->cy[i], az = d->cz[i];
#pragma GCC unroll 1
        for (Label b = 0; b < o; ++b) {
          const float dx = ax - vx[b], dy = ay - vy[b], dz = az - vz[b];
          const float c = ha + beta * std::abs(std::sqrt(dx * dx + dy * dy + dz * dz) - duv);
          acc[b] = c < acc[b] ? c : acc[b];
        }
      }
    }
    for (Label b = 0; b < o; ++b) out[b] = acc[b];
  }
};

struct PoseUnary {
  const PoseLikeData* d;
  float operator()(NodeId u, Label l) const { return d->unary[u * PoseLikeData::kLabels + l]; }
};

inline auto make_pose_like_model(const PoseLikeData& d) {
  Graph g = grid_graph(d.width, d.height, Stencil::nearest_ring(8, 48));
  return make_functor_model<float>(std::move(g), std::vector<Label>(d.width * d.height, PoseLikeData::kLabels),
                                   PoseUnary{&d}, PosePairwise{&d});
}

}  // namespace gmopt::bench
