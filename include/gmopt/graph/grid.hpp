#pragma once
// Neighbourhood graphs over an image grid. Node id of pixel (x, y) is y * width + x (raster order), so a solver that
// visits nodes in id order sweeps the image row by row.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "gmopt/core/error.hpp"
#include "gmopt/graph/graph.hpp"

namespace gmopt {

/// A grid offset (dx, dy).
struct GridOffset {
  int dx = 0;
  int dy = 0;
};

/// A symmetric neighbourhood stencil, stored as the half of the offsets that come later in raster order
/// (dy > 0, or dy == 0 and dx > 0); every other offset is the negation of one of these.
class Stencil {
 public:
  Stencil() = default;

  /// From any set of offsets; (0, 0) is rejected, an offset and its negation count once.
  explicit Stencil(const std::vector<GridOffset>& offsets) {
    for (GridOffset o : offsets) {
      if (o.dx == 0 && o.dy == 0) throw ModelError("Stencil: the offset (0, 0) would be a self-loop");
      if (o.dy < 0 || (o.dy == 0 && o.dx < 0)) o = GridOffset{-o.dx, -o.dy};
      const bool seen = std::any_of(forward_.begin(), forward_.end(),
                                    [&](const GridOffset& f) { return f.dx == o.dx && f.dy == o.dy; });
      if (!seen) forward_.push_back(o);
    }
    std::sort(forward_.begin(), forward_.end(),
              [](const GridOffset& a, const GridOffset& b) { return a.dy != b.dy ? a.dy < b.dy : a.dx < b.dx; });
  }

  static Stencil four_connected() { return Stencil({{1, 0}, {0, 1}}); }
  static Stencil eight_connected() { return Stencil({{1, 0}, {0, 1}, {1, 1}, {-1, 1}}); }

  /// The `take` nearest grid offsets by Euclidean distance, without the `skip` nearest of them.
  /// The seed paper's stage-one graph (Michel et al. 2017, Sec. 4.3): "each node connected to the 48 closest nodes
  /// excluding the closest 8" is nearest_ring(8, 48): the offsets with 2 < dx^2 + dy^2 <= 16, 40 neighbours.
  /// Both counts must end on a complete distance shell, otherwise "the k nearest" is ambiguous (ModelError).
  static Stencil nearest_ring(std::size_t skip, std::size_t take) {
    if (skip > take) throw ModelError("Stencil::nearest_ring: skip > take");
    std::map<int, std::vector<GridOffset>> shells;  // squared distance -> offsets
    const int r = static_cast<int>(take) + 1;       // generous bound: take offsets fit in this square
    for (int dy = -r; dy <= r; ++dy)
      for (int dx = -r; dx <= r; ++dx)
        if (dx != 0 || dy != 0) shells[dx * dx + dy * dy].push_back({dx, dy});
    std::vector<GridOffset> chosen;
    std::size_t count = 0;
    for (const auto& [d2, offs] : shells) {
      if (count >= take) break;
      const std::size_t next = count + offs.size();
      if ((count < skip && next > skip) || next > take) {
        throw ModelError("Stencil::nearest_ring(" + std::to_string(skip) + ", " + std::to_string(take) +
                         "): a count splits the shell of squared distance " + std::to_string(d2) +
                         "; the nearest nodes are not unique");
      }
      if (count >= skip) chosen.insert(chosen.end(), offs.begin(), offs.end());
      count = next;
    }
    return Stencil(chosen);
  }

  /// All offsets with max(|dx|, |dy|) <= radius (a square window), without (0, 0).
  static Stencil window(int radius) {
    std::vector<GridOffset> offs;
    for (int dy = -radius; dy <= radius; ++dy)
      for (int dx = -radius; dx <= radius; ++dx)
        if (dx != 0 || dy != 0) offs.push_back({dx, dy});
    return Stencil(offs);
  }

  /// The half of the stencil that points forward in raster order.
  const std::vector<GridOffset>& forward_offsets() const noexcept { return forward_; }
  /// Number of neighbours of an interior node.
  std::size_t size() const noexcept { return 2 * forward_.size(); }

 private:
  std::vector<GridOffset> forward_;
};

/// Graph on a width x height grid with the given stencil. Edges are listed in raster order of their first node, so
/// edge ids are deterministic.
/// If `active` is given (size width * height), nodes with active[id] == 0 keep their id but get no edges: this is
/// how pixels without data (e.g. missing depth) are left out of a model without renumbering.
inline Graph grid_graph(std::size_t width, std::size_t height, const Stencil& stencil,
                        const std::vector<std::uint8_t>* active = nullptr) {
  const std::size_t n = width * height;
  if (active != nullptr && active->size() != n) {
    throw ModelError("grid_graph: mask has " + std::to_string(active->size()) + " entries, grid has " +
                     std::to_string(n) + " nodes");
  }
  std::vector<Edge> edges;
  edges.reserve(n * stencil.forward_offsets().size());
  const auto w = static_cast<long long>(width);
  const auto h = static_cast<long long>(height);
  for (long long y = 0; y < h; ++y) {
    for (long long x = 0; x < w; ++x) {
      const auto u = static_cast<NodeId>(y * w + x);
      if (active != nullptr && (*active)[u] == 0) continue;
      for (const GridOffset& o : stencil.forward_offsets()) {
        const long long xx = x + o.dx;
        const long long yy = y + o.dy;
        if (xx < 0 || xx >= w || yy >= h) continue;
        const auto v = static_cast<NodeId>(yy * w + xx);
        if (active != nullptr && (*active)[v] == 0) continue;
        edges.push_back(Edge{u, v});
      }
    }
  }
  return Graph(n, std::move(edges));
}

/// A grid graph on the active cells only, numbered compactly in raster order: what a model wants when most of a
/// large grid is inactive (pixels without data, or pruned), so that solvers touch only the nodes that take part.
struct CompactGrid {
  Graph graph;
  std::vector<std::size_t> cell;  ///< cell (y * width + x) of each node
  std::vector<NodeId> node;       ///< node of each cell, kInvalidNode for inactive cells
};

/// The stencil's edges between active cells (active.size() == width * height), in raster order of their first node.
inline CompactGrid compact_grid_graph(std::size_t width, std::size_t height, const Stencil& stencil,
                                      const std::vector<std::uint8_t>& active) {
  const std::size_t n = width * height;
  if (active.size() != n) {
    throw ModelError("compact_grid_graph: mask has " + std::to_string(active.size()) + " entries, grid has " +
                     std::to_string(n) + " cells");
  }
  CompactGrid g;
  g.node.assign(n, kInvalidNode);
  for (std::size_t c = 0; c < n; ++c)
    if (active[c] != 0) {
      g.node[c] = static_cast<NodeId>(g.cell.size());
      g.cell.push_back(c);
    }
  std::vector<Edge> edges;
  edges.reserve(g.cell.size() * stencil.forward_offsets().size());
  const auto w = static_cast<long long>(width);
  const auto h = static_cast<long long>(height);
  for (std::size_t u = 0; u < g.cell.size(); ++u) {
    const auto x = static_cast<long long>(g.cell[u] % width), y = static_cast<long long>(g.cell[u] / width);
    for (const GridOffset& o : stencil.forward_offsets()) {
      const long long xx = x + o.dx;
      const long long yy = y + o.dy;
      if (xx < 0 || xx >= w || yy >= h) continue;
      const NodeId v = g.node[static_cast<std::size_t>(yy * w + xx)];
      if (v != kInvalidNode) edges.push_back(Edge{static_cast<NodeId>(u), v});
    }
  }
  g.graph = Graph(g.cell.size(), std::move(edges));
  return g;
}

}  // namespace gmopt
