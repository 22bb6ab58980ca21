#pragma once
// What both pose estimators (the CRF pipeline, pose/crf.hpp, and the RANSAC baseline, pose/ransac.hpp) share: the
// object as they need it, the result they return, and stage three -- a hypothesis from pose-consistent pixels,
// refined by ICP on those pixels only (Michel et al. 2017, Sec. 3.3) and scored against the depth image.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "pose/bop.hpp"
#include "pose/colour_match.hpp"
#include "pose/frame.hpp"
#include "pose/geometry.hpp"
#include "pose/image.hpp"
#include "pose/mesh.hpp"
#include "pose/predictor.hpp"
#include "pose/registration.hpp"

namespace pose {

struct ObjectModel {
  int obj_id = 0;
  ModelInfo info;
  Mesh mesh;                            ///< models/ mesh, rendered to score a pose
  int mesh_orientation = 0;             ///< closed_surface_orientation(mesh): when not 0 scoring skips back faces
  /// Per face of mesh, the mean of its vertices' colours (empty without vertex colours): the colour scoring compares
  /// with the image. The models' faces cover a pixel or less, so a face's mean is the colour interpolation would give.
  std::vector<Rgb> face_colours;
  /// Per face of mesh, its unit normal (model frame; the orientation does not matter, scoring compares lines), for
  /// the normal check of score_pose.
  std::vector<Eigen::Vector3f> face_normals;
  IcpModel surface;                     ///< models_eval vertices (at most max_points, evenly picked), indexed for ICP
  /// Rotations that leave the mesh's shape as it is (pose/shape_symmetry.hpp), for StageThreeParams::shape_copies;
  /// none for an object models_info.json calls symmetric, which ADI scores up to its shape anyway.
  std::vector<Pose> shape_symmetries;
};

ObjectModel load_object_model(const Dataset& dataset, int obj_id, std::size_t max_points = 4000);

/// A pose hypothesis is scored by rendering the model at it and comparing with the observed depth, pixel by pixel
/// over the rendered silhouette:
///   |observed - rendered| <= tolerance           + s(i)     (the sensor sees the model's surface where it should)
///   observed > rendered + tolerance              - free_space_penalty  (the sensor sees through the model: the
///                                                 model cannot be there)
///   observed < rendered - tolerance, no depth    0          (occluded or unknown)
/// s(i) is the pixel's support: p_c(i), or with colour (1 - color_weight) p_c(i) + color_weight c(i) (below).
/// A pixel that sees through the model within edge_margin_px of the silhouette's edge counts as unknown, not
/// against the pose: real depth at an object's outline is off by a pixel or two (depth-colour registration, the
/// sensor's edge noise, the mesh's own error), and there the ground-truth pose itself would be contradicted.
/// So a pose earns support from confident pixels and loses it for every pixel it contradicts. Hypotheses of one
/// object are ranked by that sum, the evidence. The score an answer carries is the evidence per seen pixel (the
/// silhouette's pixels not hidden behind something nearer), in [-free_space_penalty, 1]: 1 when every pixel the
/// pose should see has depth where the model's surface is and full support, whatever the object's size, distance
/// and occlusion, so scores compare across objects and frames.
/// The normal check: with normal_tolerance_deg > 0 and the frame's normals, a pixel whose depth agrees but whose
/// observed normal lies more than that angle from the model's surface there counts 0 (seen, not explained): a pose
/// pressed into a table or a box by ICP meets the depth over much of its silhouette, but its surface does not face
/// as the depth's does.
/// The outline check: a silhouette pixel beside one outside the silhouette is an outline pixel, looking out that
/// way (the first of left, right, up, down). Where the object is in front of what lies behind it, the depth steps
/// away just outside its outline; a pose that ICP pressed into a table, a wall or a box has its outline inside that
/// surface. The pixel outline_probe_px beyond the outline pixel tells: farther than the model there by more than
/// the tolerance, the outline lies on a depth edge; within the tolerance, inside a surface; nearer, no depth, or
/// the outline pixel itself occluded: unknown. The outline support is the share of the known ones on a depth edge;
/// an object standing on a surface shows that surface at its lower outline, so a true pose has some of its outline
/// inside a surface too (on held-out composite scenes 3 % of the right answers have less than 0.2 on an edge, 61 %
/// of the false poses of absent objects scoring over 0.2).
/// A pose is accepted only if at least min_seen_pixels are seen, its score is at least min_score and its outline
/// support at least min_outline_support (or fewer than min_outline_pixels are known); otherwise the answer is "no
/// pose" (an absent object, a hallucinated one), not a wrong pose. The answer is the hypothesis of most evidence
/// among those whose outline passes.
struct ScoreParams {
  double tolerance_mm = 15;
  double free_space_penalty = 1.0;
  /// 0.25: on 100 composite LM-O scenes whose backgrounds come from recordings the forest never saw, and on those
  /// recordings' frames alone, the smallest threshold (in steps of 0.05) at which both methods answer a pose for at
  /// most 1 in 10 absent (object, image) pairs (with colour and the outline and normal checks below: CRF 9.8 % in
  /// the scenes, 5.0 % on the frames; RANSAC 2.2 and 0.0 %), keeping 38 % (CRF) and 31 % (RANSAC) of the targets
  /// right.
  double min_score = 0.25;
  std::size_t min_seen_pixels = 30;
  int edge_margin_px = 2;
  /// With a tolerance > 0, a pixel whose depth agrees counts p_c(i) in full only when one of its coordinate
  /// candidates, moved by the pose, lies within coordinate_tolerance_mm of its scene point (the predictor agrees on
  /// where on the object the pixel is), and unexplained_weight x p_c(i) otherwise. 0: candidates are not looked at.
  double coordinate_tolerance_mm = 0;
  double unexplained_weight = 0.5;
  /// Colour verification, for meshes with vertex colours and frames with a colour image: a pixel whose depth agrees
  /// counts (1 - color_weight) p_c(i) + color_weight c(i), c(i) its colour evidence (pose/colour_match.hpp: the
  /// model's and the observed chromaticity agree, beyond what the frame's pixels give by chance). 0: the predictor's
  /// probability alone. 0.5 (chosen before measuring): on the held-out data of min_score, each at the threshold the
  /// rule picks, 79 (CRF) and 64 (RANSAC) targets right against 66 and 61 without colour.
  double color_weight = 0.5;
  ColourMatchParams color_match;
  /// The outline check above; min_outline_support 0: off.
  double min_outline_support = 0.2;
  std::size_t min_outline_pixels = 20;
  int outline_probe_px = 3;
  /// The normal check above; 0: off. Pixels without an observed normal (depth edges, holes) pass. 45: at the true
  /// poses of the real frames (Kinect, Xtion) the normals of a median 4.7 % of the agreeing pixels lie further from
  /// the model's (1.5 to 18 % per object; 7 to 34 % beyond 30 degrees), where rendered depth through the sensor
  /// model gives 0 to 2 %: the tolerance leaves room for a real sensor's noise.
  double normal_tolerance_deg = 45;
};

struct PoseScore {
  double evidence = 0;       ///< the sum above
  std::size_t rendered = 0;  ///< pixels of the silhouette with depth
  std::size_t occluded = 0;  ///< of those, pixels where the sensor sees something nearer
  std::size_t outline_known = 0;  ///< outline pixels on a depth edge or inside a surface
  std::size_t outline_edge = 0;   ///< of those, on a depth edge
  std::size_t seen() const { return rendered - occluded; }
  /// Evidence per seen pixel (0 when nothing is seen).
  double score() const { return seen() ? evidence / static_cast<double>(seen()) : 0.0; }
  /// The share of the known outline on a depth edge (1 when none is known).
  double outline_support() const {
    return outline_known ? static_cast<double>(outline_edge) / static_cast<double>(outline_known) : 1.0;
  }
  bool outline_passes(const ScoreParams& p) const {
    return outline_known < p.min_outline_pixels || outline_support() >= p.min_outline_support;
  }
  bool accepted(const ScoreParams& p) const {
    return seen() >= p.min_seen_pixels && score() >= p.min_score && outline_passes(p);
  }
};

/// With `support`, also collects the scene points that support the pose (silhouette pixels whose depth agrees within
/// the tolerance), from the same rendering. `chance`: the frame's chance agreement of colours for the colour term
/// (uses_colour(); nullptr: none, every agreement counts).
PoseScore score_pose(const Frame& frame, const ObjectPrediction& prediction, const ObjectModel& model, const Pose& pose,
                     const ScoreParams& params, std::vector<Eigen::Vector3f>* support = nullptr,
                     const ColourChance* chance = nullptr);

/// Whether score_pose uses colour for this model and frame: a colour weight, vertex colours, a colour image.
bool uses_colour(const Frame& frame, const ObjectModel& model, const ScoreParams& params);
/// The frame's chance agreement for the colour term when uses_colour(), else an empty table (computed once per frame
/// and object by the estimators: a few milliseconds).
ColourChance colour_chance_for(const Frame& frame, const ObjectModel& model, const ScoreParams& params);

/// A pixel with the object coordinate chosen for it.
struct Correspondence {
  int x = 0, y = 0;
  Eigen::Vector3f coordinate;  ///< model frame, mm
  Eigen::Vector3f point;       ///< camera frame, mm
};

struct Hypothesis {
  Pose initial;  ///< Kabsch on the correspondences
  Pose pose;     ///< after ICP
  PoseScore score;
  std::vector<Correspondence> pixels;
  std::vector<Eigen::Vector3f> support;  ///< scene points supporting `pose` as scored (for the support refinement)
};

/// Stage three's parameters, shared by both estimators.
struct StageThreeParams {
  /// Both ICPs; they stop when the pose moves the model by less than 0.05 mm (far below the 0.1 d of ADD).
  IcpParams icp = [] {
    IcpParams p;
    p.convergence_mm = 0.05;
    return p;
  }();
  ScoreParams score;
  /// The best `refine_top` hypotheses get a second ICP against the scene points that support them (pixels of the
  /// rendered silhouette whose depth agrees within score.tolerance_mm, at most support_points of them evenly picked), kept when
  /// it raises the score: a set of a few dozen pixels in one patch fixes the rotation poorly. false: the paper's
  /// ICP on the pose-consistent pixels only.
  bool refine_on_support = true;
  std::size_t refine_top = 3;
  std::size_t support_points = 600;
  /// Each of the best `shape_copies` hypotheses (after the support refinement) is also scored at its shape copies,
  /// pose S for every shape symmetry S of the model (ObjectModel::shape_symmetries): the coordinate trees read depth
  /// only, so on a box or a can they place a pixel right at best up to such a turn, and the pose they give may be a
  /// copy of the right one. The best-scored copy, when it beats its original, joins the hypotheses (refined on its
  /// support as above). Where the mesh has colour the score tells the copies apart; without, only the depth does
  /// (a mug's handle). On 100 composite YCB-Video scenes in recordings the forest never saw, at min_score 0.25: CRF
  /// 6 -> 11 and RANSAC 6 -> 8 of 194 targets right (docs/pose_app.md, Findings). 0: no copies.
  std::size_t shape_copies = 3;
  /// The most instances of the object to answer in the frame (BOP's inst_count; the experiment runner takes it
  /// from the dataset's targets or ground truth). Beyond the answer, further accepted hypotheses are answers of
  /// other instances (PoseEstimate::further) when they lie apart from every answer before them.
  std::size_t instances = 1;
};

/// Kabsch of the correspondences' candidates onto their scene points (empty if degenerate).
std::optional<Pose> kabsch_of(const std::vector<Correspondence>& c);

/// Kabsch on the correspondences, then ICP of the model against their scene points only, then score_pose. Empty if
/// Kabsch fails (fewer than 3 non-collinear points).
std::optional<Hypothesis> refine_and_score(std::vector<Correspondence> pixels, const Frame& frame,
                                           const ObjectPrediction& prediction, const ObjectModel& model,
                                           const StageThreeParams& params, const ColourChance* chance = nullptr);

struct StageTimes {
  double stage_one_s = 0;    ///< CRF: building the sparse model and TRW-S; RANSAC: sampling
  double stage_two_s = 0;    ///< CRF: components, submodels, QPBO; RANSAC: preliminary scoring
  double stage_three_s = 0;  ///< Kabsch, ICP and scoring of the hypotheses
  double total() const { return stage_one_s + stage_two_s + stage_three_s; }
};

/// A pose answered for one instance of an object, with its score (PoseScore::score()).
struct InstanceAnswer {
  Pose pose;
  double score = 0;
};

/// The result of one estimator on one object in one frame. Without a pose, `reason` says why.
struct PoseEstimate {
  int obj_id = 0;
  std::optional<Pose> pose;
  double score = 0;  ///< PoseScore::score() of the answer (of the best hypothesis when it was not accepted)
  std::string reason;
  std::vector<Correspondence> pixels;  ///< the winning hypothesis's pose-consistent pixels
  /// With StageThreeParams::instances > 1 and a pose, the answers for further instances, most evidence first: the
  /// accepted hypotheses whose model centre lies at least half the model's smallest extent from the centre of
  /// every answer before them (two solid instances are not closer; a hypothesis of an instance already answered,
  /// shifted or turned, is). At most instances - 1 of them.
  std::vector<InstanceAnswer> further;
  /// Every hypothesis as the generation step made it, before any refinement or scoring (CRF: Kabsch on each
  /// pose-consistent set; RANSAC: Kabsch on each triplet that passed the check). Evaluations ask whether this pool
  /// holds a correct pose, which is what the seed paper compares: its Sec. 1 claim is about generating hypotheses.
  std::vector<Pose> generated;
  /// Every hypothesis after stage three's refinement with its score, best evidence first: what the answer was chosen
  /// from (for studying the choice).
  std::vector<std::pair<Pose, PoseScore>> refined;
  // What happened on the way (the CRF fills all, RANSAC the ones that apply):
  std::size_t graph_nodes = 0;         ///< stage one: nodes in the sparse graph
  int node_pitch = 0;                  ///< stage one: pixels between neighbouring nodes (CrfParams::node_pitch_mm)
  std::size_t stage_one_inliers = 0;   ///< nodes TRW-S labelled with an inlier label
  std::size_t components = 0;          ///< connected inlier components of at least min_component nodes
  std::size_t submodels = 0;           ///< candidate submodels solved by QPBO
  std::size_t qpbo_labelled = 0;       ///< nodes QPBO labelled, summed over the submodels
  std::size_t hypotheses = 0;          ///< poses refined and scored
  double trws_lower_bound = 0, trws_energy = 0;
  StageTimes times;
};

/// Whether two poses of a model can be of two instances: their model centres (of models_info's box) lie at least
/// half the model's smallest extent apart (a quarter of its diameter without the box). Two solid instances lie so
/// far apart; a hypothesis of one instance, shifted or turned, mostly nearer.
bool separate_instances(const Pose& a, const Pose& b, const ObjectModel& model);

/// The end of stage three: the support refinement of the best hypotheses, the choice of the best-scored one, and
/// the acceptance test; fills est.pose, score and pixels (and further, StageThreeParams::instances), or est.reason.
void choose_pose(std::vector<Hypothesis> hypotheses, const Frame& frame, const ObjectPrediction& prediction,
                 const ObjectModel& model, const StageThreeParams& params, PoseEstimate& est,
                 const ColourChance* chance = nullptr);

}  // namespace pose
