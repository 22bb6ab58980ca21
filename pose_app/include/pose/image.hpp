#pragma once
// Images: 16-bit depth and 8-bit RGB, read and written as PNG with libpng.

#include <cstdint>
#include <string>
#include <vector>

namespace pose {

template <class Pixel>
struct Image {
  int width = 0, height = 0;
  std::vector<Pixel> pixels;  ///< row-major
  Pixel& at(int x, int y) { return pixels[static_cast<std::size_t>(y) * width + x]; }
  const Pixel& at(int x, int y) const { return pixels[static_cast<std::size_t>(y) * width + x]; }
};

/// A width x height image with every pixel `value`.
template <class Pixel>
Image<Pixel> filled_image(int width, int height, const Pixel& value) {
  Image<Pixel> im;
  im.width = width;
  im.height = height;
  im.pixels.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), value);
  return im;
}

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
};

using DepthImage = Image<std::uint16_t>;  ///< raw values; 0 = missing
using RgbImage = Image<Rgb>;

/// A 16-bit single-channel PNG (BOP depth). Throws DataError naming the file unless it is exactly that.
DepthImage read_depth_png(const std::string& path);
/// An 8-bit RGB or RGBA PNG (alpha dropped; 8-bit grey expanded).
RgbImage read_rgb_png(const std::string& path);
void write_rgb_png(const std::string& path, const RgbImage& image);
void write_depth_png(const std::string& path, const DepthImage& image);

}  // namespace pose
