#pragma once
// Global hypothesis generation (Michel et al. 2017, Sec. 4): the pose estimator of the seed paper, on gmopt.
//
// Stage one (Sec. 4.3). Nodes are 2 x 2 pixel blocks. Label k < 12 of a node is candidate k % 3 of its pixel k / 3
// (pixels in the order (0,0), (1,0), (0,1), (1,1) of the block); label 12 is the outlier. Costs, in metres:
//   theta_u(k)   = (1 - p_c(i_k)) alpha                       (+inf if pixel i_k has no depth or no candidate)
//   theta_u(o)   = sum_k p_c(i_k) alpha / 12
//   theta_uv(a, b) = | |l_u(a) - l_v(b)| - |x_u(a) - x_v(b)| |  if |x_u(a) - x_v(b)| <= D, else +inf
//   theta_uv(a, o) = theta_uv(o, b) = gamma,  theta_uv(o, o) = 0,   energy = sum theta_u + beta sum theta_uv
// where x_u(a) is the scene point of label a's pixel (the paper's node point, taken at the pixel the label stands
// for) and D the object's diameter. Each node is tied to its 48 nearest nodes minus the 8 nearest
// (gmopt::Stencil::nearest_ring(8, 48)); TRW-S runs 10 iterations on the functor model, costs computed on the fly.
// Nodes whose pixels all lack depth, or whose pixels all have p_c below min_probability, are left out of the graph,
// and at most max_graph_nodes nodes (the most probable) stay (min_probability = 0 and max_graph_nodes = 0 give the
// paper's whole-image graph; see docs/pose_app.md for why the defaults prune).
//
// Stage two (Sec. 4.4-4.5). Connected components of the inlier nodes (two inlier nodes are adjacent if one is
// among the other's 48 nearest nodes); components under min_component nodes are dropped, the rest numbered by
// decreasing size. The master model is fully connected and binary over the kept nodes: label 1 keeps the node's
// stage-one label, label 0 makes it an outlier; the costs as above with alpha2, beta2 and gamma = 0, which is
// gmopt's normal form. gmopt::candidate_sets builds the candidate submodels (CandidateRule::guaranteed by default,
// so that by Propositions 1 and 2 one of the lifted partial labellings is partially optimal for the master model),
// gmopt::solve_candidate_submodels solves each with QPBO. Every lifted labelling with at least min_inliers nodes
// labelled 1 gives a set of pose-consistent pixels.
//
// Stage three (Sec. 3.3): each set gives a pose by Kabsch, refined by ICP on its pixels only and scored
// (pose/estimator.hpp); the best-scored accepted pose is the answer. With grow_inliers (our addition, on by
// default; false gives the paper's stage three), each set's pose after that ICP also seeds a second hypothesis grown
// as RANSAC's best ones are (pose/inlier_growth.hpp): Kabsch on the pixels of a p_c-weighted sample of the image
// whose candidate the pose explains, repeated while they grow, then the same ICP and scoring on those pixels.

#include <cstddef>

#include <string>

#include "gmopt/optimality/candidate_sets.hpp"
#include "pose/estimator.hpp"
#include "pose/inlier_growth.hpp"

namespace pose {

struct CrfParams {
  // Stage one (the paper's values: alpha 0.21, beta 23.1, gamma 0.0048, with distances in metres).
  float alpha = 0.21f, beta = 23.1f, gamma = 0.0048f;
  std::size_t trws_iterations = 10;
  /// Stage one's neighbourhood: each node tied to its ring_take nearest nodes minus the ring_skip nearest (the
  /// paper: 48 and 8, "the distance measure between the closest nodes is very noisy").
  std::size_t ring_skip = 8, ring_take = 48;
  /// Stage one's nodes lie about this far apart on the surface, mm: the pitch in pixels is node_pitch_mm x fx / z at
  /// the median depth z of the pixels it may label, rounded, from 2 (the paper's 2 x 2 blocks) to kMaxNodePitch; a
  /// node's four pixels are the corners of a square of half the pitch. So the ring of neighbours spans about the same
  /// part of an object whatever the camera's resolution and the object's distance. 0: always 2 pixels.
  float node_pitch_mm = 0;
  static constexpr int kMaxNodePitch = 16;
  /// Stage one's messages come from the cost's own kernel (min_convolve: the 12 x 12 distances of the sender
  /// labels that can win, nothing stored). With a budget here, the 13 x 13 tables are instead computed once at
  /// TRW-S's setup when both orientations fit (1560 bytes per edge with their row bounds;
  /// gmopt::TrwsParams::functor_table_cache_bytes). The kernel measured as fast or faster on LM-O frame 3 (objects
  /// with 800-1300 nodes: 61 -> 42 ms, 108 -> 61 ms of stage one), and the paper's whole-image graph has 1.5 million
  /// edges, so the default is 0.
  std::size_t table_cache_bytes = 0;
  /// Nodes whose four pixels all have p_c below this are left out. Chosen with the forest on synthetic validation
  /// scenes (docs/pose_app.md): its p_c are low on true pixels it only half recognises; 0.5 left many out.
  float min_probability = 0.3f;
  /// At most this many nodes, those whose best pixel has the highest p_c: a forest with many false positives on a
  /// real background gave stage one 19 000 nodes and 1.7 s of TRW-S. 0: no bound.
  std::size_t max_graph_nodes = 6000;
  /// Divide stage one's pairwise costs by the number of neighbours of a node (40), so that each node pays beta x
  /// the mean of its pairwise costs. Why: with the literal sum, a node among 40 inlier neighbours pays 20 edges x
  /// beta x err against a unary gain of at most alpha, so any inlier set whose pair errors exceed ~0.5 mm costs more
  /// than labelling everything outlier (TRW-S proves the all-outlier labelling optimal on LM-O frame 3 with the
  /// oracle at 50 % inliers: E = 365.4 against 1239.8 for the true inliers). With the mean, gamma becomes the
  /// error threshold the paper describes: an interior node is an inlier iff its mean error < gamma + (2p-1) alpha /
  /// beta (4.8 mm + 3.6 mm at p = 0.7). Stage two keeps the paper's literal sum: there a node stays an inlier only if
  /// its summed error to all other inliers is below (2p - 1) alpha2 / beta2 (4 cm at p = 0.7), which asks for a
  /// small set of very consistent inliers -- what stage two is for. false: the literal sum in stage one too.
  bool normalise_pairwise = true;
  // Stage two (the paper's values: alpha 0.2, beta 2.0, gamma 0).
  float alpha2 = 0.2f, beta2 = 2.0f;
  std::size_t min_component = 3;
  gmopt::CandidateRule candidate_rule = gmopt::CandidateRule::guaranteed;
  /// At most this many master nodes (the paper sees 20 to 500): when stage one keeps more, each component is
  /// thinned evenly. A bound on the quadratic cost of the fully connected stage (QPBO on 700 fully connected nodes
  /// took about a second); stage two needs a few consistent nodes, not all of them. 0: no bound.
  std::size_t max_stage_two_nodes = 300;
  std::size_t min_inliers = 3;
  /// The paper keeps only the nodes QPBO labels 1. When a submodel is frustrated (wrong nodes consistent with
  /// their neighbours but not with the whole), QPBO leaves most nodes unlabelled; with this on, greedy peeling
  /// decides them (all open nodes start as inliers; the one whose removal lowers the energy most goes, until no
  /// removal helps), and the pose-consistent set is QPBO's ones plus the completion's ones. The partially optimal
  /// part is unchanged. (QPBO-I did the job too, but max-flow on dense frustrated graphs of hundreds of nodes took
  /// up to a second per round; peeling is O(n^2) cost evaluations.)
  bool complete_unlabelled = true;
  /// With complete_unlabelled: after the first set, peel again from the open nodes not taken, up to this many sets
  /// per submodel (a second cluster of consistent nodes in the same submodel gives its own hypothesis). 16, not 3:
  /// with the forest's predictions the first sets of a frustrated submodel are often consistent-looking wrong ones
  /// (validation scenes: 3 sets 18.4 % recall, 8 sets 34.2 %, 16 sets 35.8 %, with min_probability 0.3).
  std::size_t sets_per_submodel = 16;
  /// A second hypothesis per set by inlier growth (see above). A set of a few dozen pixels in one patch fixes the
  /// rotation poorly; the pixels elsewhere on the object whose candidates agree with the set's pose fix it better.
  /// Chosen on the forest's validation scenes (docs/pose_app.md: 35.8 -> 46.1 % recall); costs about one more ICP
  /// and rendering per set. The growth's pool takes the pixels with p_c >= 0.3, as stage one does (RANSAC's 0.5:
  /// 44.6 % on the validation scenes).
  bool grow_inliers = true;
  InlierGrowthParams growth = [] {
    InlierGrowthParams g;
    g.min_probability = 0.3f;
    return g;
  }();
  StageThreeParams stage_three;
};

/// Sets one field of p from "name=value" (the field names above, e.g. "gamma=0.006", "normalise_pairwise=false"):
/// the command line's --crf. Throws std::invalid_argument naming the setting for an unknown name or a bad value.
void set_crf_param(CrfParams& p, const std::string& assignment);

PoseEstimate estimate_crf(const Frame& frame, const ObjectPrediction& prediction, const ObjectModel& model,
                          const CrfParams& params = {});

}  // namespace pose
