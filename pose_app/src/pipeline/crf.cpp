#include "pose/crf.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <optional>
#include <random>
#include <set>
#include <stdexcept>
#include <string>

#include "gmopt/graph/complete_graph.hpp"
#include "gmopt/graph/components.hpp"
#include "gmopt/detail/min_convolution.hpp"
#include "gmopt/graph/grid.hpp"
#include "gmopt/model/functor_model.hpp"
#include "gmopt/optimality/subproblem_qpbo.hpp"
#include "gmopt/solvers/trws.hpp"
#include "pipeline/setting.hpp"
#include "pipeline/stage_three_setting.hpp"

namespace pose {
namespace {

using gmopt::Label;
using gmopt::NodeId;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

constexpr Label kInliers = 12;
constexpr Label kOutlier = kInliers;
constexpr Label kLabels = kInliers + 1;

/// Stage one's nodes (the active 2 x 2 blocks, compactly numbered) in structure-of-arrays form, metres. Per label:
/// candidate coordinate c, scene point x of its pixel, and the pixel; per node 13 unaries.
struct StageOne {
  /// Pixels between neighbouring nodes (2: the paper's 2 x 2 blocks); a node's four pixels are the corners of a
  /// square of side pitch / 2 at its block's top left.
  int pitch = 2;
  int grid_width = 0, grid_height = 0;        ///< the node grid: W / pitch x H / pitch blocks
  std::vector<std::uint8_t> active;           ///< per block
  std::vector<float> cx, cy, cz, sx, sy, sz;  ///< kInliers per node
  std::vector<int> pixel;                     ///< kInliers per node, -1 for an invalid label
  std::vector<float> unary;                   ///< kLabels per node
  std::vector<std::size_t> block;             ///< block (y * grid_width + x) of each node
  float diameter = 0, beta = 0, gamma = 0;
  std::size_t num_nodes() const { return block.size(); }
};

/// The pairwise cost of stage one, beta included (FunctorModel's energy is sum unary + sum pairwise).
struct StageOnePairwise {
  const StageOne* s;

  float operator()(NodeId u, NodeId v, Label a, Label b) const {
    if (a == kOutlier && b == kOutlier) return 0.0f;
    if (a == kOutlier || b == kOutlier) return s->beta * s->gamma;
    const std::size_t i = u * kInliers + a, j = v * kInliers + b;
    const float dsx = s->sx[i] - s->sx[j], dsy = s->sy[i] - s->sy[j], dsz = s->sz[i] - s->sz[j];
    const float ds = std::sqrt(dsx * dsx + dsy * dsy + dsz * dsz);
    if (ds > s->diameter) return gmopt::infinity<float>();
    const float dx = s->cx[i] - s->cx[j], dy = s->cy[i] - s->cy[j], dz = s->cz[i] - s->cz[j];
    return s->beta * std::abs(std::sqrt(dx * dx + dy * dy + dz * dz) - ds);
  }

  /// The whole 13 x 13 table, rows = labels of u. The scene distance depends only on the pixels of the two labels
  /// (4 x 4 pairs), the object distance on all 144 label pairs; flat loops, so that they vectorise.
  void table(NodeId u, NodeId v, float* out) const {
    const float* ux = &s->cx[u * kInliers];
    const float* uy = &s->cy[u * kInliers];
    const float* uz = &s->cz[u * kInliers];
    const float* vx = &s->cx[v * kInliers];
    const float* vy = &s->cy[v * kInliers];
    const float* vz = &s->cz[v * kInliers];
    float scene[4 * 4];
    for (int p = 0; p < 4; ++p)
      for (int q = 0; q < 4; ++q) {
        const std::size_t i = u * kInliers + static_cast<std::size_t>(p * kCandidates);
        const std::size_t j = v * kInliers + static_cast<std::size_t>(q * kCandidates);
        const float ex = s->sx[i] - s->sx[j], ey = s->sy[i] - s->sy[j], ez = s->sz[i] - s->sz[j];
        scene[p * 4 + q] = std::sqrt(ex * ex + ey * ey + ez * ez);
      }
    float obj[kInliers * kInliers];
    for (Label a = 0; a < kInliers; ++a)
      for (Label b = 0; b < kInliers; ++b) {
        const float dx = ux[a] - vx[b], dy = uy[a] - vy[b], dz = uz[a] - vz[b];
        obj[a * kInliers + b] = dx * dx + dy * dy + dz * dz;
      }
    for (Label i = 0; i < kInliers * kInliers; ++i) obj[i] = std::sqrt(obj[i]);
    const float beta = s->beta, bg = s->beta * s->gamma, d = s->diameter;
    for (Label a = 0; a < kInliers; ++a) {
      float* row = out + a * kLabels;
      const float* sd = &scene[(a / kCandidates) * 4];
      for (Label b = 0; b < kInliers; ++b) {
        const float ds = sd[b / kCandidates];
        row[b] = ds > d ? gmopt::infinity<float>() : beta * std::abs(obj[a * kInliers + b] - ds);
      }
      row[kOutlier] = bg;
    }
    for (Label b = 0; b < kInliers; ++b) out[kOutlier * kLabels + b] = bg;
    out[kOutlier * kLabels + kOutlier] = 0.0f;
  }

  /// The message TRW-S sends from `from` to `to`: out[b] = min_a [h[a] + theta(a, b)], without the table. Every
  /// entry is at most h[outlier] + beta gamma (the outlier row), so a sender inlier label with h[a] at or above that
  /// cannot lower any entry and its 12 distances are not computed (exact when the costs are >= 0, beta >= 0).
  void min_convolve(NodeId from, NodeId to, const float* h, float* out) const {
    const float bg = s->beta * s->gamma, beta = s->beta, diameter = s->diameter;
    const float via_outlier = h[kOutlier] + bg;
    const bool prune = beta >= 0;  // the skip needs costs >= 0
    // Four running minima (min_value), not one: that is a serial chain of 11 compares, an eighth of the whole run
    // (and a fixed-length fold, min_value_fixed, measured 20 % slower here).
    const float h_inlier_min = gmopt::detail::min_value(h, kInliers);
    out[kOutlier] = h_inlier_min + bg < h[kOutlier] ? h_inlier_min + bg : h[kOutlier];
    float acc[kInliers];
    for (Label b = 0; b < kInliers; ++b) acc[b] = via_outlier;
    const std::size_t v0 = to * kInliers;
    const float* vx = &s->cx[v0];
    const float* vy = &s->cy[v0];
    const float* vz = &s->cz[v0];
    for (int p = 0; p < 4; ++p) {
      // The scene distances of this sender pixel to the receiver's 4 pixels, spread over the receiver's labels.
      const std::size_t i0 = from * kInliers + static_cast<std::size_t>(p * kCandidates);
      float ds[kInliers];
      bool any_near = false;
      for (int q = 0; q < 4; ++q) {
        const std::size_t j = v0 + static_cast<std::size_t>(q * kCandidates);
        const float ex = s->sx[i0] - s->sx[j], ey = s->sy[i0] - s->sy[j], ez = s->sz[i0] - s->sz[j];
        const float d = std::sqrt(ex * ex + ey * ey + ez * ez);
        any_near = any_near || d <= diameter;
        for (int k = 0; k < kCandidates; ++k) ds[q * kCandidates + k] = d;
      }
      if (!any_near) continue;  // the whole row block is +inf
      for (int k = 0; k < kCandidates; ++k) {
        const Label a = static_cast<Label>(p * kCandidates + k);
        const float ha = h[a];
        if (prune && !(ha < via_outlier)) continue;
        const std::size_t i = from * kInliers + a;
        const float ax = s->cx[i], ay = s->cy[i], az = s->cz[i];
#pragma GCC unroll 1
        for (Label b = 0; b < kInliers; ++b) {
          const float dx = ax - vx[b], dy = ay - vy[b], dz = az - vz[b];
          const float c = ds[b] > diameter ? gmopt::infinity<float>() : beta * std::abs(std::sqrt(dx * dx + dy * dy + dz * dz) - ds[b]);
          const float x = ha + c;
          acc[b] = x < acc[b] ? x : acc[b];
        }
      }
    }
    for (Label b = 0; b < kInliers; ++b) out[b] = acc[b];
  }
};

struct StageOneUnary {
  const StageOne* s;
  float operator()(NodeId u, Label l) const { return s->unary[u * kLabels + l]; }
};

/// The block offsets of a node's four pixels, in label order.
constexpr int kBlock[4][2] = {{0, 0}, {1, 0}, {0, 1}, {1, 1}};

bool valid_point(const Eigen::Vector3f& p) { return std::isfinite(p.z()) && p.z() > 0; }

/// A pixel the CRF may label: depth, a candidate, and p_c >= min_probability.
bool usable(const Frame& frame, const ObjectPrediction& pred, int x, int y, float min_probability) {
  return valid_point(frame.points.at(x, y)) && pred.probability.at(x, y) >= min_probability &&
         pred.coordinates.at(x, y)[0].allFinite();
}

/// The node pitch in pixels (CrfParams::node_pitch_mm): node_pitch_mm on the surface at the median depth of the
/// usable pixels (read every second pixel of every second row), at least 2.
int node_pitch(const Frame& frame, const ObjectPrediction& pred, const CrfParams& prm) {
  if (!(prm.node_pitch_mm > 0)) return 2;
  std::vector<float> z;
  for (int y = 0; y < frame.depth.height; y += 2)
    for (int x = 0; x < frame.depth.width; x += 2)
      if (usable(frame, pred, x, y, prm.min_probability)) z.push_back(frame.points.at(x, y).z());
  if (z.empty()) return 2;
  std::nth_element(z.begin(), z.begin() + static_cast<std::ptrdiff_t>(z.size() / 2), z.end());
  const double px = prm.node_pitch_mm * frame.camera.fx / static_cast<double>(z[z.size() / 2]);
  if (!(px < CrfParams::kMaxNodePitch)) return CrfParams::kMaxNodePitch;  // NaN too
  return std::max(2, static_cast<int>(std::lround(px)));
}

StageOne build_stage_one(const Frame& frame, const ObjectPrediction& pred, const ObjectModel& model, const CrfParams& prm) {
  const int W = frame.depth.width, H = frame.depth.height;
  StageOne s;
  s.pitch = node_pitch(frame, pred, prm);
  const int step = s.pitch / 2;  // between a node's pixels
  s.grid_width = W / s.pitch;
  s.grid_height = H / s.pitch;
  s.diameter = static_cast<float>(model.info.diameter / 1000.0);
  // The pairwise sum per node as a mean over its neighbours (see CrfParams::normalise_pairwise).
  s.beta = prm.normalise_pairwise ? prm.beta / static_cast<float>(gmopt::Stencil::nearest_ring(prm.ring_skip, prm.ring_take).size()) : prm.beta;
  s.gamma = prm.gamma;
  // A block takes part if one of its pixels has depth, a candidate and p_c >= min_probability; its score is the
  // largest such p_c. Beyond max_graph_nodes blocks, the ones with the highest scores are kept.
  s.active.assign(static_cast<std::size_t>(s.grid_width) * s.grid_height, 0);
  std::vector<float> score(s.active.size(), -1.0f);
  std::vector<float> scores;
  for (int ny = 0; ny < s.grid_height; ++ny)
    for (int nx = 0; nx < s.grid_width; ++nx) {
      float best = -1.0f;
      for (const auto& o : kBlock) {
        const int x = s.pitch * nx + step * o[0], y = s.pitch * ny + step * o[1];
        if (usable(frame, pred, x, y, prm.min_probability)) best = std::max(best, pred.probability.at(x, y));
      }
      score[static_cast<std::size_t>(ny) * s.grid_width + nx] = best;
      if (best >= 0) scores.push_back(best);
    }
  float cut = -0.5f;  // keeps every block with a score
  std::size_t ties = scores.size();  // blocks allowed at exactly the cut score
  if (prm.max_graph_nodes > 0 && scores.size() > prm.max_graph_nodes) {
    std::nth_element(scores.begin(), scores.begin() + static_cast<std::ptrdiff_t>(prm.max_graph_nodes - 1), scores.end(),
                     std::greater<float>());
    cut = scores[prm.max_graph_nodes - 1];
    ties = static_cast<std::size_t>(std::count_if(scores.begin(), scores.begin() + static_cast<std::ptrdiff_t>(prm.max_graph_nodes),
                                                  [&](float v) { return v == cut; }));
  }
  for (std::size_t b = 0; b < score.size(); ++b) {
    if (score[b] < 0 || score[b] < cut) continue;
    if (score[b] == cut) {
      if (ties == 0) continue;
      --ties;
    }
    s.active[b] = 1;
    s.block.push_back(b);
  }
  const std::size_t n = s.block.size();
  for (auto* v : {&s.cx, &s.cy, &s.cz, &s.sx, &s.sy, &s.sz}) v->assign(n * kInliers, 0.0f);
  s.pixel.assign(n * kInliers, -1);
  s.unary.assign(n * kLabels, gmopt::infinity<float>());
  for (std::size_t u = 0; u < n; ++u) {
    const int nx = static_cast<int>(s.block[u] % static_cast<std::size_t>(s.grid_width));
    const int ny = static_cast<int>(s.block[u] / static_cast<std::size_t>(s.grid_width));
    float* un = &s.unary[u * kLabels];
    float psum = 0;
    Eigen::Vector3f fallback = Eigen::Vector3f::Zero();  // a valid scene point of the node, for invalid labels
    for (const auto& o : kBlock) {
      const Eigen::Vector3f& p = frame.points.at(s.pitch * nx + step * o[0], s.pitch * ny + step * o[1]);
      if (valid_point(p)) fallback = p / 1000.0f;
    }
    for (int q = 0; q < 4; ++q) {
      const int x = s.pitch * nx + step * kBlock[q][0], y = s.pitch * ny + step * kBlock[q][1];
      const Eigen::Vector3f& point = frame.points.at(x, y);
      const bool has_depth = valid_point(point);
      const float p = has_depth ? pred.probability.at(x, y) : 0.0f;
      const Candidates& cand = pred.coordinates.at(x, y);
      const Eigen::Vector3f sp = has_depth ? Eigen::Vector3f(point / 1000.0f) : fallback;
      for (int k = 0; k < kCandidates; ++k) {
        const std::size_t l = u * kInliers + static_cast<std::size_t>(q * kCandidates + k);
        s.sx[l] = sp.x();
        s.sy[l] = sp.y();
        s.sz[l] = sp.z();
        psum += p;  // every label counts in the outlier cost, valid or not (the paper's sum over the 12)
        const Eigen::Vector3f& c = cand[static_cast<std::size_t>(k)];
        if (!has_depth || !c.allFinite()) continue;
        s.cx[l] = c.x() / 1000.0f;
        s.cy[l] = c.y() / 1000.0f;
        s.cz[l] = c.z() / 1000.0f;
        s.pixel[l] = y * W + x;
        un[q * kCandidates + k] = (1.0f - p) * prm.alpha;
      }
    }
    un[kOutlier] = psum * prm.alpha / static_cast<float>(kInliers);
  }
  return s;
}

/// One master node of stage two: a stage-one inlier node with its label.
struct MasterNode {
  int pixel = 0;
  Eigen::Vector3f coordinate, point;  ///< metres
  float probability = 0, outlier_unary = 0;
};

/// Decides the nodes QPBO left open in a normal-form binary model (only theta(1, 1) non-zero), the labelled ones
/// fixed: all open nodes start as inliers, then the open inlier whose removal lowers the energy most is made an
/// outlier, one at a time, until no removal helps (greedy peeling; each node keeps the sum of its costs to the
/// current inliers, so the whole descent is O(n^2) cost evaluations); a last pass takes back any outlier whose
/// return would lower the energy. `ones` gets the open nodes that end as inliers.
template <class Unary, class Pairwise>
void complete_by_peeling(std::vector<NodeId>& ones, const std::vector<NodeId>& open, const Unary& unary,
                         const Pairwise& pairwise) {
  std::vector<NodeId> all = ones;
  all.insert(all.end(), open.begin(), open.end());
  const std::size_t n = all.size(), fixed = ones.size();
  std::vector<double> cost(n, 0.0);  // unary(1) - unary(0) + sum of theta(1, 1) to the current inliers
  std::vector<std::uint8_t> on(n, 1);
  for (std::size_t i = 0; i < n; ++i) {
    cost[i] = static_cast<double>(unary(all[i], 1)) - static_cast<double>(unary(all[i], 0));
    for (std::size_t j = 0; j < n; ++j)
      if (j != i) cost[i] += static_cast<double>(pairwise(all[i], all[j], 1, 1));
  }
  for (;;) {
    std::size_t worst = n;
    for (std::size_t i = fixed; i < n; ++i)
      if (on[i] && cost[i] > 0 && (worst == n || cost[i] > cost[worst])) worst = i;
    if (worst == n) break;
    on[worst] = 0;
    for (std::size_t j = 0; j < n; ++j)
      if (j != worst) cost[j] -= static_cast<double>(pairwise(all[j], all[worst], 1, 1));
    // inf - inf: a node that conflicted with the removed one and with another; recompute it.
    for (std::size_t j = 0; j < n; ++j)
      if (std::isnan(cost[j])) {
        cost[j] = static_cast<double>(unary(all[j], 1)) - static_cast<double>(unary(all[j], 0));
        for (std::size_t k = 0; k < n; ++k)
          if (k != j && on[k]) cost[j] += static_cast<double>(pairwise(all[j], all[k], 1, 1));
      }
  }
  for (std::size_t i = fixed; i < n; ++i)
    if (!on[i] && cost[i] < 0) {
      on[i] = 1;
      for (std::size_t j = 0; j < n; ++j)
        if (j != i) cost[j] += static_cast<double>(pairwise(all[j], all[i], 1, 1));
    }
  for (std::size_t i = fixed; i < n; ++i)
    if (on[i]) ones.push_back(all[i]);
}

/// Stage one: TRW-S on the sparse model of the nodes (the ring from ring_skip to ring_take nearest, by default the 48
/// nearest minus the 8 nearest); its labelling, a label per node (kOutlier or the candidate kept).
std::vector<Label> solve_stage_one(const StageOne& s, const CrfParams& prm, PoseEstimate& est) {
  const auto gw = static_cast<std::size_t>(s.grid_width), gh = static_cast<std::size_t>(s.grid_height);
  gmopt::CompactGrid grid = gmopt::compact_grid_graph(gw, gh, gmopt::Stencil::nearest_ring(prm.ring_skip, prm.ring_take), s.active);
  est.graph_nodes = s.num_nodes();
  const auto model1 = gmopt::make_functor_model<float>(std::move(grid.graph), std::vector<Label>(s.num_nodes(), kLabels),
                                                      StageOneUnary{&s}, StageOnePairwise{&s});
  gmopt::TrwsParams tp;
  tp.max_iterations = prm.trws_iterations;
  tp.keep_history = false;
  tp.functor_table_cache_bytes = prm.table_cache_bytes;  // 0 (default): StageOnePairwise::min_convolve per message
  auto r1 = gmopt::trws<float>(model1, tp);
  est.trws_lower_bound = r1.lower_bound;
  est.trws_energy = r1.energy;
  return std::move(r1.labeling);
}

/// Stage two, first step: the connected components (over all 48 nearest) of the nodes stage one labelled inlier,
/// those of at least min_component nodes, largest first, thinned evenly when together they exceed
/// max_stage_two_nodes (every k-th node in raster order) so that the fully connected stage stays bounded.
std::vector<std::vector<NodeId>> inlier_components(const StageOne& s, const std::vector<Label>& labels,
                                                   const CrfParams& prm, PoseEstimate& est) {
  std::vector<std::uint8_t> inlier(s.num_nodes(), 0);
  for (std::size_t u = 0; u < s.num_nodes(); ++u)
    if (labels[u] != kOutlier) {
      inlier[u] = 1;
      ++est.stage_one_inliers;
    }
  // Same active set, so the same node ids; the stencil now holds all 48 nearest.
  const auto gw = static_cast<std::size_t>(s.grid_width), gh = static_cast<std::size_t>(s.grid_height);
  const gmopt::CompactGrid near = gmopt::compact_grid_graph(gw, gh, gmopt::Stencil::nearest_ring(0, 48), s.active);
  gmopt::Components comps = gmopt::connected_components(near.graph, inlier);
  std::vector<std::vector<NodeId>> kept;
  for (auto& m : comps.members)
    if (m.size() >= prm.min_component) kept.push_back(std::move(m));
  std::stable_sort(kept.begin(), kept.end(), [](const auto& a, const auto& b) { return a.size() > b.size(); });
  std::size_t total = 0;
  for (const auto& c : kept) total += c.size();
  if (prm.max_stage_two_nodes > 0 && total > prm.max_stage_two_nodes) {
    const std::size_t stride = (total + prm.max_stage_two_nodes - 1) / prm.max_stage_two_nodes;
    std::vector<std::vector<NodeId>> thinned;
    for (const auto& c : kept) {
      std::vector<NodeId> t;
      for (std::size_t i = 0; i < c.size(); i += stride) t.push_back(c[i]);
      if (t.size() >= prm.min_component) thinned.push_back(std::move(t));
    }
    kept = std::move(thinned);
  }
  est.components = kept.size();
  return kept;
}

/// The master model's nodes: every node of the kept components with the candidate stage one chose; `components`
/// gets each component's master node ids.
std::vector<MasterNode> master_nodes(const StageOne& s, const std::vector<Label>& labels,
                                     const std::vector<std::vector<NodeId>>& kept, const CrfParams& prm,
                                     std::vector<std::vector<NodeId>>& components) {
  std::vector<MasterNode> master;
  for (const auto& comp : kept) {
    components.emplace_back();
    for (NodeId u : comp) {
      const Label a = labels[u];
      const std::size_t l = u * kInliers + a;
      MasterNode m;
      m.pixel = s.pixel[l];
      m.coordinate = {s.cx[l], s.cy[l], s.cz[l]};
      m.point = {s.sx[l], s.sy[l], s.sz[l]};
      m.probability = 1.0f - s.unary[u * kLabels + a] / prm.alpha;
      m.outlier_unary = s.unary[u * kLabels + kOutlier] / prm.alpha * prm.alpha2;
      components.back().push_back(static_cast<NodeId>(master.size()));
      master.push_back(m);
    }
  }
  return master;
}

/// Stage two proper: the fully connected binary master model (Proposition 1's normal form), its candidate
/// submodels solved by QPBO, what QPBO leaves open decided by peeling, and up to sets_per_submodel pose-consistent
/// sets of at least min_inliers master nodes per submodel (sorted node ids, each set once).
std::set<std::vector<NodeId>> pose_consistent_sets(const std::vector<MasterNode>& master,
                                                   const std::vector<std::vector<NodeId>>& components, float diameter,
                                                   const CrfParams& prm, PoseEstimate& est) {
  const float D = diameter, alpha2 = prm.alpha2;
  const float beta2 = prm.beta2;
  auto unary2 = [&](NodeId i, Label l) { return l == 1 ? (1.0f - master[i].probability) * alpha2 : master[i].outlier_unary; };
  auto pairwise2 = [&](NodeId i, NodeId j, Label a, Label b) {
    if (a == 0 || b == 0) return 0.0f;  // gamma = 0: the normal form of Proposition 1
    const float ds = (master[i].point - master[j].point).norm();
    if (ds > D) return gmopt::infinity<float>();
    return beta2 * std::abs((master[i].coordinate - master[j].coordinate).norm() - ds);
  };
  const auto model2 = gmopt::make_functor_model<float>(gmopt::CompleteGraph(master.size()),
                                                      std::vector<Label>(master.size(), 2), unary2, pairwise2);
  auto compatible = [&](NodeId i, NodeId j) { return (master[i].point - master[j].point).norm() <= D; };
  const auto sets = gmopt::candidate_sets(components, compatible, prm.candidate_rule, prm.min_component);
  const auto solved = gmopt::solve_candidate_submodels(model2, sets);
  est.submodels = solved.size();
  std::set<std::vector<NodeId>> pixel_sets;
  for (std::size_t c = 0; c < solved.size(); ++c) {
    const auto& r = solved[c];
    est.qpbo_labelled += r.labeled;
    std::vector<NodeId> ones, open;
    for (NodeId i : sets[c].nodes) {
      if (r.partial[i] == gmopt::PartialLabel::one) ones.push_back(i);
      if (r.partial[i] == gmopt::PartialLabel::unlabeled && prm.complete_unlabelled) open.push_back(i);
    }
    if (!open.empty()) complete_by_peeling(ones, open, unary2, pairwise2);
    // Further sets from what the first left open: peel again without the nodes already taken (another cluster of
    // consistent nodes in the same submodel, e.g. when stage one merged a true patch with a spurious one).
    for (std::size_t round = 0;; ++round) {
      if (ones.size() >= prm.min_inliers) {
        std::vector<NodeId> sorted = ones;
        std::sort(sorted.begin(), sorted.end());
        pixel_sets.insert(std::move(sorted));
      }
      if (round + 1 >= prm.sets_per_submodel || open.empty()) break;
      std::vector<NodeId> rest;
      for (NodeId i : open)
        if (std::find(ones.begin(), ones.end(), i) == ones.end()) rest.push_back(i);
      if (rest.size() < prm.min_inliers || rest.size() == open.size()) break;
      open = std::move(rest);
      ones.clear();
      complete_by_peeling(ones, open, unary2, pairwise2);
    }
  }
  return pixel_sets;
}

/// Stage three: a pose per pose-consistent set (Kabsch, ICP on its pixels, scoring), with grow_inliers a second
/// hypothesis per set from the pixels whose candidates agree with its pose; the best becomes the answer.
void stage_three(const std::set<std::vector<NodeId>>& pixel_sets, const std::vector<MasterNode>& master,
                 const Frame& frame, const ObjectPrediction& pred, const ObjectModel& model, const CrfParams& prm,
                 PoseEstimate& est) {
  const int W = frame.depth.width;
  const ColourChance chance = colour_chance_for(frame, model, prm.stage_three.score);
  std::optional<CandidatePool> pool;
  std::vector<std::size_t> sample;
  if (prm.grow_inliers) {
    pool.emplace(frame, pred, prm.growth.min_probability);
    if (pool->size() >= 3) {
      std::mt19937 rng(stream_seed(prm.growth.seed, frame, model.obj_id));
      std::discrete_distribution<std::size_t> draw(pool->weights().begin(), pool->weights().end());
      sample = draw_sample(draw, std::min(prm.growth.sample_pixels, pool->size()), rng);
    }
  }
  std::vector<Hypothesis> hyps;
  for (const auto& ones : pixel_sets) {
    std::vector<Correspondence> pixels;
    for (NodeId i : ones) {
      const MasterNode& m = master[i];
      pixels.push_back({m.pixel % W, m.pixel / W, m.coordinate * 1000.0f, frame.points.pixels[static_cast<std::size_t>(m.pixel)]});
    }
    auto h = refine_and_score(std::move(pixels), frame, pred, model, prm.stage_three, &chance);
    if (!h) continue;
    est.generated.push_back(h->initial);
    const Pose seed = h->pose;  // after ICP (the Kabsch pose as seed: 41.7 against 44.6 % on the validation scenes)
    hyps.push_back(std::move(*h));
    if (sample.empty()) continue;
    std::vector<Correspondence> grown = grow_inliers(seed, *pool, sample, prm.growth.inlier_mm, prm.growth.rounds).inliers;
    if (grown.size() < 3) continue;
    if (auto g = refine_and_score(std::move(grown), frame, pred, model, prm.stage_three, &chance)) hyps.push_back(std::move(*g));
  }
  est.hypotheses = hyps.size();
  choose_pose(std::move(hyps), frame, pred, model, prm.stage_three, est, &chance);
}

}  // namespace

PoseEstimate estimate_crf(const Frame& frame, const ObjectPrediction& pred, const ObjectModel& model, const CrfParams& prm) {
  PoseEstimate est;
  est.obj_id = model.obj_id;

  auto t0 = Clock::now();
  const StageOne s = build_stage_one(frame, pred, model, prm);
  est.node_pitch = s.pitch;
  if (s.num_nodes() == 0) {
    est.reason = "no pixel has depth, a candidate and object probability >= " + std::to_string(prm.min_probability);
    est.times.stage_one_s = seconds_since(t0);
    return est;
  }
  const std::vector<Label> labels = solve_stage_one(s, prm, est);
  est.times.stage_one_s = seconds_since(t0);

  t0 = Clock::now();
  const std::vector<std::vector<NodeId>> kept = inlier_components(s, labels, prm, est);
  if (kept.empty()) {
    est.reason = "stage one found no inlier component of " + std::to_string(prm.min_component) + " nodes";
    est.times.stage_two_s = seconds_since(t0);
    return est;
  }
  std::vector<std::vector<NodeId>> components;
  const std::vector<MasterNode> master = master_nodes(s, labels, kept, prm, components);
  const std::set<std::vector<NodeId>> pixel_sets = pose_consistent_sets(master, components, s.diameter, prm, est);
  est.times.stage_two_s = seconds_since(t0);
  if (pixel_sets.empty()) {
    est.reason = "QPBO labelled fewer than " + std::to_string(prm.min_inliers) + " inliers in every submodel";
    return est;
  }

  t0 = Clock::now();
  stage_three(pixel_sets, master, frame, pred, model, prm, est);
  est.times.stage_three_s = seconds_since(t0);
  return est;
}

void set_crf_param(CrfParams& params, const std::string& assignment) {
  CrfParams p = params;  // changed only when the whole setting is valid
  const detail::Setting s("--crf", assignment);
  const std::string& name = s.name;
  if (name == "alpha") s.set_real(p.alpha);
  else if (name == "beta") s.set_real(p.beta);
  else if (name == "gamma") s.set_real(p.gamma);
  else if (name == "trws_iterations") s.set_count(p.trws_iterations);
  else if (name == "ring_skip") s.set_count(p.ring_skip);
  else if (name == "ring_take") s.set_count(p.ring_take);
  else if (name == "table_cache_bytes") s.set_count(p.table_cache_bytes);
  else if (name == "min_probability") s.set_real(p.min_probability);
  else if (name == "node_pitch_mm") s.set_real_in(p.node_pitch_mm, 0, 100);
  else if (name == "max_graph_nodes") s.set_count(p.max_graph_nodes);
  else if (name == "normalise_pairwise") s.set_flag(p.normalise_pairwise);
  else if (name == "alpha2") s.set_real(p.alpha2);
  else if (name == "beta2") s.set_real(p.beta2);
  else if (name == "min_component") s.set_count(p.min_component);
  else if (name == "max_stage_two_nodes") s.set_count(p.max_stage_two_nodes);
  else if (name == "min_inliers") s.set_count(p.min_inliers);
  else if (name == "complete_unlabelled") s.set_flag(p.complete_unlabelled);
  else if (name == "sets_per_submodel") s.set_count(p.sets_per_submodel);
  else if (name == "grow_inliers") s.set_flag(p.grow_inliers);
  else if (name == "growth_min_probability") s.set_real(p.growth.min_probability);
  else if (name == "growth_sample_pixels") s.set_count(p.growth.sample_pixels);
  else if (name == "growth_inlier_mm") s.set_real(p.growth.inlier_mm);
  else if (name == "growth_rounds") s.set_count(p.growth.rounds);
  else if (name == "growth_seed") s.set_count(p.growth.seed);
  else if (!detail::set_stage_three_param(p.stage_three, s)) throw s.unknown("pose/crf.hpp, CrfParams");
  if (p.ring_take <= p.ring_skip) throw std::invalid_argument("--crf " + name + ": ring_take must be larger than ring_skip");
  params = p;
}

}  // namespace pose
