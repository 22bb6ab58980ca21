// A functor model whose pairwise callable computes TRW-S's messages itself (min_convolve), checked against the same
// model without it. Each node of a 30 x 20 grid picks one of 4 candidate depths or "none": two candidates cost
// their depth difference, "none" costs a constant next to anything else.
// [trws_message_kernel]
#include <gmopt/gmopt.hpp>

#include <cmath>
#include <iostream>
#include <random>
#include <vector>

constexpr gmopt::Label kCandidates = 4, kNone = kCandidates, kLabels = kCandidates + 1;

struct DepthCost {
  const std::vector<float>* depth;  // kCandidates per node
  float none_cost;

  float operator()(gmopt::NodeId u, gmopt::NodeId v, gmopt::Label a, gmopt::Label b) const {
    if (a == kNone && b == kNone) return 0.0f;
    if (a == kNone || b == kNone) return none_cost;
    return std::abs((*depth)[u * kCandidates + a] - (*depth)[v * kCandidates + b]);
  }
  // out[b] = min over a of h[a] + theta(x_from = a, x_to = b). Every entry is at most h[none] + none_cost, so a
  // candidate a with h[a] at or above that cannot lower any entry and is skipped; no table is ever written.
  void min_convolve(gmopt::NodeId from, gmopt::NodeId to, const float* h, float* out) const {
    const float via_none = h[kNone] + none_cost;
    float best = h[0];
    for (gmopt::Label a = 1; a < kCandidates; ++a) best = std::min(best, h[a]);
    for (gmopt::Label b = 0; b < kCandidates; ++b) out[b] = via_none;
    for (gmopt::Label a = 0; a < kCandidates; ++a) {
      if (!(h[a] < via_none)) continue;
      for (gmopt::Label b = 0; b < kCandidates; ++b)
        out[b] = std::min(out[b], h[a] + (*this)(from, to, a, b));  // symmetric in the pair: either order
    }
    out[kNone] = std::min(h[kNone], best + none_cost);
  }
};

// The same costs without the kernel: TRW-S then asks for one cost at a time.
struct DepthCostPlain {
  DepthCost cost;
  float operator()(gmopt::NodeId u, gmopt::NodeId v, gmopt::Label a, gmopt::Label b) const { return cost(u, v, a, b); }
};

int main() {
  const std::size_t w = 30, h = 20, n = w * h;
  std::mt19937 rng(4);
  std::normal_distribution<float> noise(0.0f, 0.05f);
  std::uniform_real_distribution<float> anywhere(0.0f, 2.0f);
  std::vector<float> depth(n * kCandidates), unary(n * kLabels);
  for (std::size_t u = 0; u < n; ++u) {
    const float surface = 1.0f + 0.02f * static_cast<float>(u % w);  // a tilted plane
    for (gmopt::Label a = 0; a < kCandidates; ++a) {
      depth[u * kCandidates + a] = a == 0 ? surface + noise(rng) : anywhere(rng);  // one good candidate
      unary[u * kLabels + a] = 0.1f * static_cast<float>(a);
    }
    unary[u * kLabels + kNone] = 0.3f;
  }
  auto un = [&](gmopt::NodeId u, gmopt::Label l) { return unary[u * kLabels + l]; };
  const DepthCost cost{&depth, 0.2f};
  const std::vector<gmopt::Label> labels(n, kLabels);
  const auto fused = gmopt::make_functor_model<float>(gmopt::grid_graph(w, h, gmopt::Stencil::four_connected()),
                                                      labels, un, cost);
  const auto plain = gmopt::make_functor_model<float>(gmopt::grid_graph(w, h, gmopt::Stencil::four_connected()),
                                                      labels, un, DepthCostPlain{cost});
  static_assert(decltype(fused)::has_min_convolve && !decltype(plain)::has_min_convolve);

  gmopt::TrwsParams params;
  params.max_iterations = 30;
  const auto a = gmopt::trws<float>(fused, params);
  const auto b = gmopt::trws<float>(plain, params);
  std::cout << "with min_convolve: energy " << a.energy << ", bound " << a.lower_bound << "\n"
            << "without:           energy " << b.energy << ", bound " << b.lower_bound << "\n";
  // The same algorithm on the same costs: the same bound (up to float rounding) and the same labelling.
  return std::abs(a.lower_bound - b.lower_bound) <= 1e-4f * (1 + std::abs(b.lower_bound)) && a.labeling == b.labeling ? 0 : 1;
}
// [trws_message_kernel]
