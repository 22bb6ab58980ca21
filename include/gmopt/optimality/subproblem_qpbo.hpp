#pragma once
// Solving the candidate submodels with QPBO and lifting the results (Michel et al. 2017, Sec. 4.4 and 4.5).
//
// For a binary model in normal form and candidate node sets (optimality/candidate_sets.hpp), each induced submodel is
// solved with QPBO and its partial labelling lifted to the whole model, nodes outside the set labelled 0. By
// Proposition 1 and its corollary, every candidate set that contains the inliers of an optimum yields a lifted partial
// labelling that is partially optimal for the whole model; with CandidateRule::guaranteed some candidate always does.

#include <cstddef>
#include <string>
#include <vector>

#include "gmopt/core/error.hpp"
#include "gmopt/model/induced_submodel.hpp"
#include "gmopt/optimality/candidate_sets.hpp"
#include "gmopt/optimality/normal_form.hpp"
#include "gmopt/solvers/qpbo.hpp"

namespace gmopt {

struct SubproblemLabeling {
  std::size_t candidate = 0;     ///< index into the candidate sets
  std::size_t submodel_nodes = 0;
  PartialLabeling partial;       ///< lifted: one entry per node of the whole model
  Labeling labeling;             ///< QPBO's full labelling of the submodel (QPBO-I's with improve_rounds), lifted
                                 ///< with 0 outside it; agrees with `partial` where that is labelled
  std::size_t labeled = 0;       ///< nodes of the submodel QPBO labelled
  std::size_t labeled_ones = 0;  ///< of those, labelled 1 (the inliers)
  double lower_bound = 0;        ///< QPBO's roof dual of the submodel
  double time_s = 0;
};

/// One QPBO per candidate set; the model must be binary and in normal form (ModelError otherwise). `params` go to
/// every QPBO call (e.g. improve_rounds to complete the unlabelled nodes with QPBO-I; the partial labelling, and so
/// the guarantee, is the roof dual's either way).
template <class M>
std::vector<SubproblemLabeling> solve_candidate_submodels(const M& m, const std::vector<CandidateSet>& candidates,
                                                          const QpboParams& params = {}) {
  if (!is_normal_form(m))
    throw ModelError("solve_candidate_submodels: the model must be binary and in normal form (Proposition 1)");
  std::vector<SubproblemLabeling> out;
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    const InducedSubmodel<M> sub(m, candidates[c].nodes);
    const auto r = qpbo(sub, params);
    SubproblemLabeling s;
    s.candidate = c;
    s.submodel_nodes = sub.num_nodes();
    s.partial = sub.lift(r.partial);
    s.labeling = sub.lift(r.labeling);
    s.labeled = r.labeled;
    for (PartialLabel p : r.partial) s.labeled_ones += p == PartialLabel::one ? 1 : 0;
    s.lower_bound = static_cast<double>(r.lower_bound);
    s.time_s = r.time_s;
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace gmopt
