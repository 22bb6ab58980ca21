#pragma once
// Pictures: pose contours on the RGB image (estimate green, ground truth blue, as in the paper's figures), and
// object coordinates and probabilities as images.

#include <Eigen/Core>
#include <cstdint>

#include "pose/image.hpp"

namespace pose {

/// Draws the boundary of `mask` (pixels of the mask with a 4-neighbour outside it) onto `image`, `thickness` pixels.
void draw_contour(RgbImage& image, const Image<std::uint8_t>& mask, Rgb color, int thickness = 2);

/// Object coordinates mapped to colours: each axis scaled from [min, min + size] to [0, 255]; black outside mask.
RgbImage coordinates_image(const Image<Eigen::Vector3f>& coords, const Image<std::uint8_t>& mask,
                           const Eigen::Vector3f& min, const Eigen::Vector3f& size);

/// A probability map in [0, 1] as a grey image.
RgbImage probability_image(const Image<float>& p);

}  // namespace pose
