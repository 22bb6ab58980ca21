// The sensor model of the training scenes (pose/sensor.hpp).

#include "pose/sensor.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <vector>

#include "pose/depth.hpp"

namespace pose {
namespace {

float uniform(std::mt19937& rng, float lo, float hi) { return std::uniform_real_distribution<float>(lo, hi)(rng); }

/// 1 where a 4-neighbour is missing or farther than max(10 mm, 2 % of z) away.
std::vector<std::uint8_t> depth_edges(const Image<float>& d) {
  std::vector<std::uint8_t> edge(d.pixels.size(), 0);
  for (int y = 0; y < d.height; ++y)
    for (int x = 0; x < d.width; ++x) {
      const float z = d.at(x, y);
      if (z <= 0) continue;
      const float jump = std::max(10.0f, 0.02f * z);
      for (auto [dx, dy] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
        const int xx = x + dx, yy = y + dy;
        if (xx < 0 || yy < 0 || xx >= d.width || yy >= d.height) continue;
        const float zz = d.at(xx, yy);
        if (zz <= 0 || std::abs(zz - z) > jump) edge[static_cast<std::size_t>(y) * d.width + x] = 1;
      }
    }
  return edge;
}

/// Pixels within `radius` (Chebyshev) of a marked one.
std::vector<std::uint8_t> dilate(const std::vector<std::uint8_t>& m, int w, int h, int radius) {
  std::vector<std::uint8_t> out(m.size(), 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (!m[static_cast<std::size_t>(y) * w + x]) continue;
      for (int yy = std::max(0, y - radius); yy <= std::min(h - 1, y + radius); ++yy)
        for (int xx = std::max(0, x - radius); xx <= std::min(w - 1, x + radius); ++xx)
          out[static_cast<std::size_t>(yy) * w + xx] = 1;
    }
  return out;
}

/// Pixels the projector does not light, on each row: seen from the projector, another pixel of the row is in front.
/// With the projector at +x, pixel u meets the projector's image at column u - fb / z; scanning from the right, a
/// pixel is lit only if it lands left of every pixel to its right (nearer points land farther left). Marked only
/// where the pixel or the one that hides it is rendered.
std::vector<std::uint8_t> projector_shadows(const Image<float>& d, const Image<std::uint8_t>& rendered, double fb, int side) {
  std::vector<std::uint8_t> shadow(d.pixels.size(), 0);
  const int W = d.width;
  for (int y = 0; y < d.height; ++y) {
    double front = INFINITY;  // the smallest projector column so far (in the scan's own orientation)
    bool front_rendered = false;
    for (int k = 0; k < W; ++k) {
      const int x = side > 0 ? W - 1 - k : k;
      const std::size_t i = static_cast<std::size_t>(y) * W + x;
      const float z = d.pixels[i];
      if (z <= 0) continue;
      // Projector column, oriented so that "hidden" always means "not below the front".
      const double col = side > 0 ? x - fb / z : -(x + fb / z);
      if (col >= front - 0.25) {
        if (rendered.pixels[i] || front_rendered) shadow[i] = 1;
      } else {
        front = col;
        front_rendered = rendered.pixels[i] != 0;
      }
    }
  }
  return shadow;
}

/// Separable Gaussian blur of `v` (w x h, `channels` interleaved floats) inside box [x0, x1] x [y0, y1].
void blur_box(std::vector<float>& v, int w, int channels, int x0, int y0, int x1, int y1, float sigma) {
  const int r = std::max(1, static_cast<int>(std::ceil(2.5f * sigma)));
  std::vector<float> k(static_cast<std::size_t>(2 * r + 1));
  float sum = 0;
  for (int i = -r; i <= r; ++i) sum += k[static_cast<std::size_t>(i + r)] = std::exp(-0.5f * i * i / (sigma * sigma));
  for (float& x : k) x /= sum;
  std::vector<float> tmp(v.size(), 0.0f);
  const auto at = [&](int x, int y, int c) { return static_cast<std::size_t>((y * w + x) * channels + c); };
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x)
      for (int c = 0; c < channels; ++c) {
        float s = 0;
        for (int i = -r; i <= r; ++i) s += k[static_cast<std::size_t>(i + r)] * v[at(std::clamp(x + i, x0, x1), y, c)];
        tmp[at(x, y, c)] = s;
      }
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x)
      for (int c = 0; c < channels; ++c) {
        float s = 0;
        for (int i = -r; i <= r; ++i) s += k[static_cast<std::size_t>(i + r)] * tmp[at(x, std::clamp(y + i, y0, y1), c)];
        v[at(x, y, c)] = s;
      }
}

}  // namespace

DepthSensorModel random_depth_sensor(std::mt19937& rng) {
  DepthSensorModel m;
  m.fb = uniform(rng, 30000, 50000);
  m.sigma_d = uniform(rng, 0.02f, 0.12f);
  const float q = uniform(rng, 0, 1);
  m.disparity_step = q < 0.5f ? 0.125 : q < 0.8f ? 0.0625 : 0.0;
  m.projector_side = rng() % 2 ? 1 : -1;
  m.lateral_px = uniform(rng, 0.0f, 1.5f);
  m.edge_dropout = uniform(rng, 0.1f, 0.7f);
  m.dark_luminance = uniform(rng, 15, 45);
  m.dark_dropout = uniform(rng, 0.3f, 0.9f);
  m.grazing_cos = uniform(rng, 0.08f, 0.25f);
  m.speckle = uniform(rng, 0.0f, 0.01f);
  return m;
}

void simulate_depth_sensor(Image<float>& depth, const Image<std::uint8_t>& rendered, const RgbImage& albedo,
                           const Image<float>& highlight, const Camera& camera, const DepthSensorModel& m,
                           std::mt19937& rng) {
  const int W = depth.width, H = depth.height;
  const Image<float> clean = depth;
  // Normals of the clean surface, for the grazing angles.
  Image<Eigen::Vector3f> points = filled_image(W, H, Eigen::Vector3f(Eigen::Vector3f::Constant(NAN)));
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const float z = clean.at(x, y);
      if (z > 0)
        points.at(x, y) = Eigen::Vector3f(static_cast<float>((x - camera.cx) * z / camera.fx),
                                          static_cast<float>((y - camera.cy) * z / camera.fy), z);
    }
  const Image<Eigen::Vector3f> normals = depth_normals(points, 1e9f);
  const std::vector<std::uint8_t> edge = depth_edges(clean);
  const std::vector<std::uint8_t> near_edge = dilate(edge, W, H, 2);
  std::uniform_real_distribution<float> unit(0, 1);
  std::normal_distribution<double> gauss(0, 1);
  // Lateral: depth edges wander.
  const int reach = static_cast<int>(std::floor(m.lateral_px + 0.5));
  if (reach > 0) {
    std::uniform_int_distribution<int> off(-reach, reach);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * W + x;
        if (!rendered.pixels[i] || !near_edge[i]) continue;
        const int xx = std::clamp(x + off(rng), 0, W - 1), yy = std::clamp(y + off(rng), 0, H - 1);
        depth.pixels[i] = clean.at(xx, yy);
      }
  }
  const std::vector<std::uint8_t> shadow = projector_shadows(depth, rendered, m.fb, m.projector_side);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * W + x;
      if (shadow[i]) {
        depth.pixels[i] = 0;
        continue;
      }
      if (!rendered.pixels[i] || depth.pixels[i] <= 0) continue;
      const Rgb& a = albedo.pixels[i];
      const float luminance = 0.299f * a.r + 0.587f * a.g + 0.114f * a.b;
      const Eigen::Vector3f& n = normals.pixels[i];
      const bool grazing = n.allFinite() && std::abs(n.dot(points.pixels[i].normalized())) < m.grazing_cos;
      const bool shiny = !highlight.pixels.empty() && highlight.pixels[i] > 0.6f;
      if (grazing || (edge[i] && unit(rng) < m.edge_dropout) || (luminance < m.dark_luminance && unit(rng) < m.dark_dropout) ||
          (shiny && unit(rng) < 0.5f) || unit(rng) < m.speckle) {
        depth.pixels[i] = 0;
        continue;
      }
      double d = m.fb / depth.pixels[i] + m.sigma_d * gauss(rng);
      if (m.disparity_step > 0) d = std::max(m.disparity_step, std::round(d / m.disparity_step) * m.disparity_step);
      depth.pixels[i] = d > 0 ? static_cast<float>(m.fb / d) : 0.0f;
    }
}

LightModel random_light(std::mt19937& rng) {
  LightModel l;
  // Towards the light: from anywhere in front of the scene, mostly from above-ish and the camera's side.
  const Eigen::Vector3f dir = Eigen::Vector3f(uniform(rng, -1, 1), uniform(rng, -1.2f, 0.6f), uniform(rng, -1.5f, -0.2f)).normalized();
  for (int k = 0; k < 3; ++k) l.light[k] = dir[k];
  const float warmth = uniform(rng, -0.12f, 0.12f);
  l.tint[0] = 1 + warmth;
  l.tint[1] = 1 + uniform(rng, -0.04f, 0.04f);
  l.tint[2] = 1 - warmth;
  l.ambient = uniform(rng, 0.25f, 0.6f);
  l.diffuse = uniform(rng, 0.3f, 0.8f);
  l.specular = uniform(rng, 0.0f, 0.5f);
  l.shininess = uniform(rng, 5, 60);
  return l;
}

void shade(const RgbImage& albedo, const Image<Eigen::Vector3f>& normals, const Image<Eigen::Vector3f>& points,
           const Image<std::uint8_t>& rendered, const LightModel& light, RgbImage& out, Image<float>& highlight) {
  out = albedo;
  highlight = filled_image(albedo.width, albedo.height, 0.0f);
  const Eigen::Vector3f l(light.light[0], light.light[1], light.light[2]);
  for (std::size_t i = 0; i < albedo.pixels.size(); ++i) {
    if (!rendered.pixels[i]) continue;
    Eigen::Vector3f n = normals.pixels[i];
    if (!n.allFinite()) n = -points.pixels[i].normalized();  // no normal (an edge): as if facing the camera
    const Eigen::Vector3f view = -points.pixels[i].normalized();
    const float diffuse = std::max(0.0f, n.dot(l));
    const Eigen::Vector3f h = (l + view).normalized();
    const float spec = diffuse > 0 ? light.specular * std::pow(std::max(0.0f, n.dot(h)), light.shininess) : 0.0f;
    highlight.pixels[i] = spec;
    const float s = light.ambient + light.diffuse * diffuse;
    const Rgb& a = albedo.pixels[i];
    const float c[3] = {static_cast<float>(a.r), static_cast<float>(a.g), static_cast<float>(a.b)};
    std::uint8_t o[3];
    for (int k = 0; k < 3; ++k)
      o[k] = static_cast<std::uint8_t>(std::clamp(light.tint[k] * (c[k] * s + 255.0f * spec), 0.0f, 255.0f));
    out.pixels[i] = Rgb{o[0], o[1], o[2]};
  }
}

ColourCameraModel random_colour_camera(std::mt19937& rng) {
  ColourCameraModel c;
  const float exposure = uniform(rng, 0.65f, 1.35f);
  for (float& g : c.gain) g = exposure * uniform(rng, 0.92f, 1.08f);
  c.gamma = uniform(rng, 0.8f, 1.25f);
  c.blur_sigma = uniform(rng, 0.0f, 1.3f);
  c.noise_sigma = uniform(rng, 1.0f, 6.0f);
  return c;
}

void compose_rendered_layer(RgbImage& image, const RgbImage& layer, const Image<std::uint8_t>& rendered,
                            const ColourCameraModel& cam, std::mt19937& rng) {
  const int W = image.width, H = image.height;
  int x0 = W, y0 = H, x1 = -1, y1 = -1;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      if (rendered.at(x, y)) {
        x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x), y1 = std::max(y1, y);
      }
  if (x1 < 0) return;
  const int margin = static_cast<int>(std::ceil(3 * cam.blur_sigma)) + 1;
  x0 = std::max(0, x0 - margin), y0 = std::max(0, y0 - margin), x1 = std::min(W - 1, x1 + margin), y1 = std::min(H - 1, y1 + margin);
  // Premultiplied colour and coverage, blurred together.
  std::vector<float> v(static_cast<std::size_t>(W) * H * 4, 0.0f);
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * W + x;
      if (!rendered.pixels[i]) continue;
      const Rgb& p = layer.pixels[i];
      const float c[3] = {static_cast<float>(p.r), static_cast<float>(p.g), static_cast<float>(p.b)};
      for (int k = 0; k < 3; ++k) v[4 * i + k] = 255.0f * std::pow(std::clamp(cam.gain[k] * c[k] / 255.0f, 0.0f, 1.0f), cam.gamma);
      v[4 * i + 3] = 1.0f;
    }
  if (cam.blur_sigma > 0.05f) blur_box(v, W, 4, x0, y0, x1, y1, cam.blur_sigma);
  std::normal_distribution<float> noise(0.0f, cam.noise_sigma);
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * W + x;
      const float a = v[4 * i + 3];
      if (a <= 1e-3f) continue;
      Rgb& o = image.pixels[i];
      std::uint8_t* ch[3] = {&o.r, &o.g, &o.b};
      for (int k = 0; k < 3; ++k) {
        const float c = v[4 * i + static_cast<std::size_t>(k)] + (1 - a) * *ch[k] + a * noise(rng);
        *ch[k] = static_cast<std::uint8_t>(std::clamp(std::lround(c), 0L, 255L));
      }
    }
}

}  // namespace pose
