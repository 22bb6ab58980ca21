#include <algorithm>
#include <cmath>

#include "pose/overlay.hpp"

namespace pose {

void draw_contour(RgbImage& image, const Image<std::uint8_t>& mask, Rgb color, int thickness) {
  const int W = std::min(image.width, mask.width), H = std::min(image.height, mask.height);
  auto inside = [&](int x, int y) { return x >= 0 && y >= 0 && x < W && y < H && mask.at(x, y) != 0; };
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      if (!inside(x, y)) continue;
      if (inside(x - 1, y) && inside(x + 1, y) && inside(x, y - 1) && inside(x, y + 1)) continue;
      for (int dy = -((thickness - 1) / 2); dy <= thickness / 2; ++dy)
        for (int dx = -((thickness - 1) / 2); dx <= thickness / 2; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if (xx >= 0 && yy >= 0 && xx < image.width && yy < image.height) image.at(xx, yy) = color;
        }
    }
}

RgbImage coordinates_image(const Image<Eigen::Vector3f>& coords, const Image<std::uint8_t>& mask,
                           const Eigen::Vector3f& min, const Eigen::Vector3f& size) {
  RgbImage out;
  out.width = coords.width;
  out.height = coords.height;
  out.pixels.assign(coords.pixels.size(), Rgb{});
  for (std::size_t i = 0; i < coords.pixels.size(); ++i) {
    if (!mask.pixels[i]) continue;
    std::uint8_t c[3];
    for (int k = 0; k < 3; ++k) {
      const float v = size[k] > 0 ? (coords.pixels[i][k] - min[k]) / size[k] : 0.0f;
      c[k] = static_cast<std::uint8_t>(std::clamp(v, 0.0f, 1.0f) * 255.0f);
    }
    out.pixels[i] = Rgb{c[0], c[1], c[2]};
  }
  return out;
}

RgbImage probability_image(const Image<float>& p) {
  RgbImage out;
  out.width = p.width;
  out.height = p.height;
  out.pixels.resize(p.pixels.size());
  for (std::size_t i = 0; i < p.pixels.size(); ++i) {
    const auto g = static_cast<std::uint8_t>(std::clamp(p.pixels[i], 0.0f, 1.0f) * 255.0f);
    out.pixels[i] = Rgb{g, g, g};
  }
  return out;
}

}  // namespace pose
