#pragma once
// Candidate node sets for the subproblem theorem (Michel et al. 2017, Sec. 4.5).
//
// Given the connected inlier components of a first-stage solution and a compatibility test between nodes (in the
// paper: |x_u - x_v| <= D, i.e. theta_uv(1, 1) < inf), components smaller than min_component are dropped and the
// rest numbered in the order given. For each component f the candidate set is f plus nodes of the later components:
//
//   CandidateRule::paper       every component g > f whose nodes are all compatible with all nodes of f
//                              ("all components with bigger serial number within the distance D from all nodes of f")
//   CandidateRule::guaranteed  every node of a component g > f compatible with at least one node of f
//
// Why the second rule: by Proposition 2 the inliers V^ of an optimum are pairwise compatible. Let f be the first
// component holding one of them, u. Every other inlier lies in f or a later component and is compatible with u, so
// the guaranteed rule's set for f contains V^, and Proposition 1 applies to it: the lifted optimum (and, by the
// corollary, the lifted partial labelling of a partial-optimality method) of that submodel is optimal for the model
// on the kept components. The paper's rule gives smaller sets, with the guarantee only when f holds no node
// incompatible with a later inlier. (If V^ is empty, every candidate contains it.)

#include <cstddef>
#include <vector>

#include "gmopt/core/types.hpp"

namespace gmopt {

enum class CandidateRule { paper, guaranteed };

struct CandidateSet {
  std::size_t component = 0;           ///< index (among the kept components) of the component f that starts it
  std::vector<NodeId> nodes;           ///< f's nodes, then the added ones
  std::vector<std::size_t> components; ///< kept components that contributed nodes, f first
};

/// `compatible(u, v)` must be symmetric. Components are lists of node ids; a node may appear in one component only.
template <class Compatible>
std::vector<CandidateSet> candidate_sets(const std::vector<std::vector<NodeId>>& components, Compatible&& compatible,
                                         CandidateRule rule = CandidateRule::paper, std::size_t min_component = 3) {
  std::vector<const std::vector<NodeId>*> kept;
  for (const auto& c : components)
    if (c.size() >= min_component) kept.push_back(&c);
  std::vector<CandidateSet> out;
  for (std::size_t f = 0; f < kept.size(); ++f) {
    CandidateSet set;
    set.component = f;
    set.nodes = *kept[f];
    set.components.push_back(f);
    for (std::size_t g = f + 1; g < kept.size(); ++g) {
      if (rule == CandidateRule::paper) {
        bool all = true;
        for (NodeId v : *kept[g]) {
          for (NodeId u : *kept[f])
            if (!compatible(u, v)) {
              all = false;
              break;
            }
          if (!all) break;
        }
        if (all) {
          set.nodes.insert(set.nodes.end(), kept[g]->begin(), kept[g]->end());
          set.components.push_back(g);
        }
      } else {
        bool added = false;
        for (NodeId v : *kept[g]) {
          for (NodeId u : *kept[f])
            if (compatible(u, v)) {
              set.nodes.push_back(v);
              added = true;
              break;
            }
        }
        if (added) set.components.push_back(g);
      }
    }
    out.push_back(std::move(set));
  }
  return out;
}

}  // namespace gmopt
