#pragma once
// Colour verification of a pose: how well the model's vertex colours agree with the observed colour image where the
// pose's surface meets the depth, corrected for how often that agreement happens by chance in this frame.
//
// Agreement is measured on chromaticity (rgb / (r + g + b), each channel first raised by an offset so that dark
// pixels, whose chromaticity is noise, tend to grey): it does not change with the light's strength or the surface's
// shading. a(i) = exp(-d^2 / (2 sigma^2)), d the distance of the observed and the model's chromaticities at pixel i.
// A white object agrees with every white wall; what speaks for the pose is agreement beyond what a pixel of the frame
// drawn at random gives, m(c) = the mean of exp(-d^2 / (2 sigma^2)) over the frame's pixels for the model's colour c,
// so a pixel's colour evidence is max(0, a(i) - m(c_i)) / (1 - m(c_i)) in [0, 1], the part of the agreement that
// chance leaves room for: about a(i) for a colour the frame seldom shows, little for one most of the frame has unless
// the match is all but exact (grey on a grey frame with the sensor's noise: under 0.05; the tests check it).

#include <Eigen/Core>
#include <vector>

#include "pose/image.hpp"

namespace pose {

struct ColourMatchParams {
  double sigma = 0.05;  ///< chromaticity distance at which agreement falls to exp(-1/2)
  double offset = 20;   ///< added to every channel (0..255) before the chromaticity
};

/// rgb / (r + g + b) of the colour raised by `offset` in every channel.
inline Eigen::Vector3f chromaticity(const Rgb& c, float offset) {
  const Eigen::Vector3f v(static_cast<float>(c.r) + offset, static_cast<float>(c.g) + offset,
                          static_cast<float>(c.b) + offset);
  return v / v.sum();
}

/// m(c) of one frame, tabulated on a grid over the (r, g) chromaticity plane.
class ColourChance {
 public:
  static constexpr int kBins = 64;
  ColourChance() = default;
  /// From every pixel of `rgb` (empty image: m = 0 everywhere).
  ColourChance(const RgbImage& rgb, const ColourMatchParams& params);
  /// m(c) for the chromaticity c (nearest grid point).
  float at(const Eigen::Vector3f& c) const;
  bool empty() const { return table_.empty(); }

 private:
  std::vector<float> table_;  ///< kBins x kBins, row r, column g
};

/// The colour evidence of one pixel: max(0, a - m) / (1 - m) for observed and model colours (see above).
float colour_evidence(const Rgb& observed, const Rgb& model, const ColourChance& chance, const ColourMatchParams& params);

}  // namespace pose
