#pragma once
// The forest's features, shared by prediction (forest.cpp) and training (forest_training.cpp); internal.
//
// At pixel p with depth d(p) in metres, two probes p + o1 / d(p) and p + o2 / d(p):
//   colour:  I(probe1, c1) - I(probe2, c2)   (0 outside the image or without a colour image)
//   depth:   D(probe1) - D(probe2)           mm (a probe outside the image or without depth reads kFarMm)
//   context: P1(probe1, c1)                  the first layer's class probability x 255 (auto-context trees)

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <thread>
#include <vector>

#include "pose/forest.hpp"
#include "pose/image.hpp"

namespace pose::detail {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
static_assert(sizeof(Rgb) == 3, "response_both reads a pixel's channels as three bytes");
constexpr float kFarMm = 10000.0f;  ///< what a depth probe reads outside the image or where depth is missing
/// Largest probe offset a file may hold (pixel x metres): x 1000 / depth_mm keeps probe positions far inside int.
constexpr float kMaxOffset = 1000.0f;

/// `in` blurred by a Gaussian of `sigma` pixels (separable, borders clamped): what the colour features read when the
/// forest smooths colour, in training and in prediction alike.
inline void smooth_colour(const RgbImage& in, float sigma, RgbImage& out) {
  out.width = in.width;
  out.height = in.height;
  out.pixels.resize(in.pixels.size());
  if (!(sigma > 0.01f) || in.pixels.empty()) {  // a hundredth of a pixel blurs nothing (and its kernel would underflow)
    out.pixels = in.pixels;
    return;
  }
  // The kernel reaches 2.5 sigma, and at most across the image (a forest used on a camera of far longer focal length
  // blurs by sigma x fx / f_train): taps beyond that would only read the image's border pixels again.
  const int W = in.width, H = in.height;
  const int r = std::max(1, static_cast<int>(std::min(std::ceil(2.5f * sigma), static_cast<float>(std::max(W, H)))));
  std::vector<float> k(static_cast<std::size_t>(2 * r + 1));
  float sum = 0;
  for (int i = -r; i <= r; ++i) sum += k[static_cast<std::size_t>(i + r)] = std::exp(-0.5f * static_cast<float>(i * i) / (sigma * sigma));
  for (float& v : k) v /= sum;
  std::vector<float> tmp(in.pixels.size() * 3);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      float a[3] = {0, 0, 0};
      for (int i = -r; i <= r; ++i) {
        const Rgb& p = in.pixels[static_cast<std::size_t>(y) * W + std::clamp(x + i, 0, W - 1)];
        const float w = k[static_cast<std::size_t>(i + r)];
        a[0] += w * p.r, a[1] += w * p.g, a[2] += w * p.b;
      }
      for (int c = 0; c < 3; ++c) tmp[(static_cast<std::size_t>(y) * W + x) * 3 + c] = a[c];
    }
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      float a[3] = {0, 0, 0};
      for (int i = -r; i <= r; ++i) {
        const float w = k[static_cast<std::size_t>(i + r)];
        const std::size_t j = (static_cast<std::size_t>(std::clamp(y + i, 0, H - 1)) * W + x) * 3;
        a[0] += w * tmp[j], a[1] += w * tmp[j + 1], a[2] += w * tmp[j + 2];
      }
      out.pixels[static_cast<std::size_t>(y) * W + x] =
          Rgb{static_cast<std::uint8_t>(std::clamp(a[0] + 0.5f, 0.0f, 255.0f)), static_cast<std::uint8_t>(std::clamp(a[1] + 0.5f, 0.0f, 255.0f)),
              static_cast<std::uint8_t>(std::clamp(a[2] + 0.5f, 0.0f, 255.0f))};
    }
}

inline int thread_count(int requested) {
  if (requested > 0) return requested;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw ? static_cast<int>(hw) : 1;
}

/// The images a feature reads: raw depth (mm) and colour, both W x H, and for auto-context trees the first layer's
/// class probabilities (context_map).
struct FeatureImage {
  int width = 0, height = 0;
  const std::uint16_t* depth = nullptr;
  const Rgb* rgb = nullptr;  ///< may be null (no colour): colour probes read 0
  float depth_scale = 1;
  const std::uint8_t* context = nullptr;  ///< context_map's layout; null: context probes read 0
  int classes = 0;                        ///< values per context cell

  float context_at(int x, int y, int c) const {
    if (!context || x < 0 || y < 0 || x >= width || y >= height) return 0.0f;
    const std::size_t cell = static_cast<std::size_t>(y >> 1) * static_cast<std::size_t>((width + 1) >> 1) + static_cast<std::size_t>(x >> 1);
    return static_cast<float>(context[cell * static_cast<std::size_t>(classes) + static_cast<std::size_t>(c)]);
  }

  float depth_at(int x, int y) const {
    if (x < 0 || y < 0 || x >= width || y >= height) return kFarMm;
    const std::uint16_t d = depth[static_cast<std::size_t>(y) * width + x];
    return d ? static_cast<float>(d) * depth_scale : kFarMm;
  }
  float colour_at(int x, int y, int c) const {
    if (!rgb || x < 0 || y < 0 || x >= width || y >= height) return 0.0f;
    const Rgb& p = rgb[static_cast<std::size_t>(y) * width + x];
    return static_cast<float>(c == 0 ? p.r : c == 1 ? p.g : p.b);
  }
};

/// Rounds half away from zero, inline (std::lround is a library call on the per-pixel path). Offsets beyond a million
/// pixels (a frame's tiny depth scale or huge focal length) are clamped there: far outside any image, and still an
/// int (NaN too).
inline int round_offset(float v) {
  if (!(v > -1e6f && v < 1e6f)) v = v > 0 ? 1e6f : -1e6f;
  return static_cast<int>(v + std::copysign(0.5f, v));
}

/// The feature response of a split node at pixel (x, y); inv_d = 1 / depth in metres.
inline float response(const Forest::Node& n, const FeatureImage& im, int x, int y, float inv_d) {
  const int x1 = x + round_offset(n.o1x * inv_d), y1 = y + round_offset(n.o1y * inv_d);
  const int x2 = x + round_offset(n.o2x * inv_d), y2 = y + round_offset(n.o2y * inv_d);
  if (n.kind == 1) return im.depth_at(x1, y1) - im.depth_at(x2, y2);
  if (n.kind == 3) return im.context_at(x1, y1, n.c1);
  return im.colour_at(x1, y1, n.c1) - im.colour_at(x2, y2, n.c2);
}

/// The same response without a branch on the feature kind (half the nodes are each kind, so that branch is a coin
/// toss for the predictor): both differences are read, one is kept. Requires a colour image.
inline float response_both(const Forest::Node& n, const FeatureImage& im, int x, int y, float inv_d) {
  const int x1 = x + round_offset(n.o1x * inv_d), y1 = y + round_offset(n.o1y * inv_d);
  const int x2 = x + round_offset(n.o2x * inv_d), y2 = y + round_offset(n.o2y * inv_d);
  const bool in1 = static_cast<unsigned>(x1) < static_cast<unsigned>(im.width) && static_cast<unsigned>(y1) < static_cast<unsigned>(im.height);
  const bool in2 = static_cast<unsigned>(x2) < static_cast<unsigned>(im.width) && static_cast<unsigned>(y2) < static_cast<unsigned>(im.height);
  const std::size_t i1 = in1 ? static_cast<std::size_t>(y1) * static_cast<std::size_t>(im.width) + static_cast<std::size_t>(x1) : 0;
  const std::size_t i2 = in2 ? static_cast<std::size_t>(y2) * static_cast<std::size_t>(im.width) + static_cast<std::size_t>(x2) : 0;
  const std::uint16_t r1 = im.depth[i1], r2 = im.depth[i2];
  const float d1 = in1 && r1 ? static_cast<float>(r1) * im.depth_scale : kFarMm;
  const float d2 = in2 && r2 ? static_cast<float>(r2) * im.depth_scale : kFarMm;
  const auto* p1 = reinterpret_cast<const std::uint8_t*>(&im.rgb[i1]);
  const auto* p2 = reinterpret_cast<const std::uint8_t*>(&im.rgb[i2]);
  const float c1 = in1 ? static_cast<float>(p1[n.c1]) : 0.0f, c2 = in2 ? static_cast<float>(p2[n.c2]) : 0.0f;
  return n.kind == 1 ? d1 - d2 : c1 - c2;
}

/// response_both, and for an auto-context tree its context features too.
template <bool kContext>
inline float response_fast(const Forest::Node& n, const FeatureImage& im, int x, int y, float inv_d) {
  if constexpr (kContext)
    if (n.kind == 3) return im.context_at(x + round_offset(n.o1x * inv_d), y + round_offset(n.o1y * inv_d), n.c1);
  return response_both(n, im, x, y, inv_d);
}

/// The leaf a pixel reaches in a tree.
inline std::int32_t leaf_of(const Forest::Tree& t, const FeatureImage& im, int x, int y, float inv_d) {
  std::int32_t k = 0;
  for (;;) {
    const Forest::Node& n = t.nodes[static_cast<std::size_t>(k)];
    if (n.kind == 2) return n.child;
    k = n.child + (response(n, im, x, y, inv_d) < n.threshold ? 0 : 1);
  }
}

/// prod[c] = prod over the trees `which` of their leaf's p(c), leaf[t] tree t's leaf; returns sum_c prod[c], the
/// normaliser of p_c (the paper's product of the trees' distributions).
inline double leaf_product(const Forest& f, const std::vector<std::size_t>& which, const std::int32_t* leaf,
                           std::vector<double>& prod) {
  const std::size_t C = f.num_classes();
  std::fill(prod.begin(), prod.end(), 1.0);
  for (std::size_t t : which) {
    const float* dist = &f.trees[t].distribution[static_cast<std::size_t>(leaf[t]) * C];
    for (std::size_t c = 0; c < C; ++c) prod[c] *= dist[c];
  }
  double z = 0;
  for (double v : prod) z += v;
  return z;
}

/// The first layer of auto-context: at pixel (2u, 2v) with depth, p_c of every class (background first) from the
/// probability trees `layer`, as bytes (p x 255), cell (u, v) at ((v * ceil(W / 2)) + u) * classes; 0 without
/// depth. `offset_scale` turns 1 / depth in mm into the probes' 1 / depth (1000 x f / f_train). Rows [v0, v1).
inline void context_rows(const Forest& f, const std::vector<std::size_t>& layer, const FeatureImage& im,
                         float offset_scale, int v0, int v1, std::vector<std::uint8_t>& out) {
  const std::size_t C = f.num_classes();
  const int cw = (im.width + 1) / 2;
  std::vector<double> prod(C);
  std::vector<std::int32_t> leaf(f.trees.size());
  for (int v = v0; v < v1; ++v)
    for (int u = 0; u < cw; ++u) {
      std::uint8_t* cell = &out[(static_cast<std::size_t>(v) * static_cast<std::size_t>(cw) + static_cast<std::size_t>(u)) * C];
      const int x = 2 * u, y = 2 * v;
      const std::uint16_t d = im.depth[static_cast<std::size_t>(y) * static_cast<std::size_t>(im.width) + static_cast<std::size_t>(x)];
      if (d == 0) {
        std::fill(cell, cell + C, std::uint8_t{0});
        continue;
      }
      const float inv_d = offset_scale / (static_cast<float>(d) * im.depth_scale);
      for (std::size_t t : layer) leaf[t] = leaf_of(f.trees[t], im, x, y, inv_d);
      const double z = leaf_product(f, layer, leaf.data(), prod);
      for (std::size_t c = 0; c < C; ++c) cell[c] = static_cast<std::uint8_t>(z > 0 ? std::lround(255.0 * prod[c] / z) : 0);
    }
}

/// The whole map, on `threads` threads; `out` is resized.
inline void context_map(const Forest& f, const std::vector<std::size_t>& layer, const FeatureImage& im,
                        float offset_scale, std::vector<std::uint8_t>& out, int threads) {
  const int ch = (im.height + 1) / 2;
  out.resize(static_cast<std::size_t>(ch) * static_cast<std::size_t>((im.width + 1) / 2) * f.num_classes());
  const int n = std::min(thread_count(threads), std::max(1, ch));
  if (n == 1) {
    context_rows(f, layer, im, offset_scale, 0, ch, out);
    return;
  }
  std::vector<std::thread> pool;
  for (int k = 0; k < n; ++k)
    pool.emplace_back([&, k] { context_rows(f, layer, im, offset_scale, ch * k / n, ch * (k + 1) / n, out); });
  for (auto& t : pool) t.join();
}

}  // namespace pose::detail
