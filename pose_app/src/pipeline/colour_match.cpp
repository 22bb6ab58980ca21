#include "pose/colour_match.hpp"

#include <algorithm>
#include <cmath>

namespace pose {

namespace {

/// The squared distance of two chromaticities given by (r, g); b = 1 - r - g.
float chroma_distance2(float r0, float g0, float r1, float g1) {
  const float dr = r0 - r1, dg = g0 - g1, db = dr + dg;
  return dr * dr + dg * dg + db * db;
}

int bin_of(float x) {
  return std::clamp(static_cast<int>(x * ColourChance::kBins), 0, ColourChance::kBins - 1);
}

}  // namespace

ColourChance::ColourChance(const RgbImage& rgb, const ColourMatchParams& params) {
  if (rgb.pixels.empty()) return;
  constexpr int B = kBins;
  // The frame's chromaticities binned, then the kernel summed over the bins: the same m(c) as over the pixels, up
  // to the bin width (1/64, an eighth of sigma's default).
  std::vector<double> hist(static_cast<std::size_t>(B * B), 0.0);
  const auto offset = static_cast<float>(params.offset);
  for (const Rgb& p : rgb.pixels) {
    const Eigen::Vector3f c = chromaticity(p, offset);
    hist[static_cast<std::size_t>(bin_of(c.x()) * B + bin_of(c.y()))] += 1.0;
  }
  const double n = static_cast<double>(rgb.pixels.size());
  const auto inv_two_sigma2 = static_cast<float>(0.5 / (params.sigma * params.sigma));
  const int reach = static_cast<int>(std::ceil(4 * params.sigma * B)) + 1;  // beyond 4 sigma the kernel is < 4e-4
  table_.assign(static_cast<std::size_t>(B * B), 0.0f);
  for (int r = 0; r < B; ++r)
    for (int g = 0; g + r < B + 1; ++g) {
      const float cr = (static_cast<float>(r) + 0.5f) / B, cg = (static_cast<float>(g) + 0.5f) / B;
      double m = 0;
      for (int r2 = std::max(0, r - reach); r2 <= std::min(B - 1, r + reach); ++r2)
        for (int g2 = std::max(0, g - reach); g2 <= std::min(B - 1, g + reach); ++g2) {
          const double h = hist[static_cast<std::size_t>(r2 * B + g2)];
          if (h == 0) continue;
          const float d2 = chroma_distance2(cr, cg, (static_cast<float>(r2) + 0.5f) / B, (static_cast<float>(g2) + 0.5f) / B);
          m += h * std::exp(-d2 * inv_two_sigma2);
        }
      table_[static_cast<std::size_t>(r * B + g)] = static_cast<float>(m / n);
    }
}

float ColourChance::at(const Eigen::Vector3f& c) const {
  if (table_.empty()) return 0.0f;
  return table_[static_cast<std::size_t>(bin_of(c.x()) * kBins + bin_of(c.y()))];
}

float colour_evidence(const Rgb& observed, const Rgb& model, const ColourChance& chance, const ColourMatchParams& params) {
  const auto offset = static_cast<float>(params.offset);
  const Eigen::Vector3f co = chromaticity(observed, offset), cm = chromaticity(model, offset);
  const float a = std::exp(-(co - cm).squaredNorm() * static_cast<float>(0.5 / (params.sigma * params.sigma)));
  const float m = std::min(chance.at(cm), 0.999f);
  return std::max(0.0f, a - m) / (1.0f - m);
}

}  // namespace pose
