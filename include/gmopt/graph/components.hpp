#pragma once
// Connected components of the subgraph induced by a node subset (e.g. the inlier nodes of a labelling).

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "gmopt/core/error.hpp"
#include "gmopt/core/types.hpp"

namespace gmopt {

/// Components of a node subset. component[u] is the component index of u, or kInvalidNode for nodes outside the
/// subset. Components are numbered in order of their smallest node; members[c] lists component c's nodes ascending.
struct Components {
  std::vector<NodeId> component;
  std::vector<std::vector<NodeId>> members;
  std::size_t size() const noexcept { return members.size(); }
};

/// Components of the subgraph of `graph` induced by the nodes with in_subset[u] != 0. Works for any graph of the
/// graph concept (sparse or complete). Iterative (no recursion), O(nodes + edges of the subset).
template <class GraphT>
Components connected_components(const GraphT& graph, const std::vector<std::uint8_t>& in_subset) {
  const std::size_t n = graph.num_nodes();
  if (in_subset.size() != n) {
    throw ModelError("connected_components: subset mask has " + std::to_string(in_subset.size()) +
                     " entries, graph has " + std::to_string(n) + " nodes");
  }
  Components out;
  out.component.assign(n, kInvalidNode);
  std::vector<NodeId> stack;
  for (std::size_t s = 0; s < n; ++s) {
    if (in_subset[s] == 0 || out.component[s] != kInvalidNode) continue;
    const auto c = static_cast<NodeId>(out.members.size());
    out.members.emplace_back();
    std::vector<NodeId>& mem = out.members.back();
    stack.assign(1, static_cast<NodeId>(s));
    out.component[s] = c;
    while (!stack.empty()) {
      const NodeId u = stack.back();
      stack.pop_back();
      mem.push_back(u);
      for (const auto& nb : graph.neighbours(u)) {
        const NodeId v = nb.node;
        if (in_subset[v] != 0 && out.component[v] == kInvalidNode) {
          out.component[v] = c;
          stack.push_back(v);
        }
      }
    }
    std::sort(mem.begin(), mem.end());
  }
  return out;
}

}  // namespace gmopt
