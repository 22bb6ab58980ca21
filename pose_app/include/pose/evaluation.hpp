#pragma once
// Scoring pose estimates against a BOP dataset's ground truth, with ADD (ADI for symmetric objects) below
// 0.1 x diameter, as in the seed paper's Table 2 and bop_toolkit's ADD(-S) recall.
//
// Targets: the dataset's test_targets_bop19.json entries (else every ground-truth instance) of the images the
// results cover. For each target the estimate with the highest score for its (scene, image, object) is scored; a
// target without an estimate counts as wrong. Recall per object = correct / targets.

#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "pose/bop.hpp"
#include "pose/geometry.hpp"
#include "pose/results.hpp"

namespace pose {

/// A target: an object in an image, with inst_count instances of it there (BOP). Its best inst_count estimates are
/// matched to the instances as bop_toolkit matches them: in order of score, each to the nearest instance not yet
/// matched, if within the threshold.
struct TargetScore {
  int scene_id = 0, im_id = 0, obj_id = 0;
  std::optional<double> error;  ///< mm, of the best estimate to its nearest instance; empty without an estimate
  double threshold = 0;         ///< 0.1 x diameter, mm
  bool symmetric = false;       ///< ADI instead of ADD
  bool correct = false;         ///< an instance is matched (of one instance: the best estimate is right)
  int instances = 1;            ///< inst_count: what the target counts in the object's recall
  int matched = 0;              ///< instances matched, at most `instances`
  Pose truth;                   ///< the instance nearest to the best estimate (the first without an estimate)
  std::vector<Pose> truths;     ///< every instance of the object in the image (for scoring other poses of it)
};

struct ObjectRecall {
  std::size_t count = 0, correct = 0;
  double recall() const { return count ? static_cast<double>(correct) / static_cast<double>(count) : 0.0; }
};

struct EvaluationReport {
  std::vector<TargetScore> targets;
  std::map<int, ObjectRecall> objects;
  std::map<int, std::string> names;  ///< Dataset::object_name of each object
  double average_recall = 0;  ///< mean of the per-object recalls
};

/// Which targets count: those of `images` (empty: the images the results cover) and of `objects` (empty: all).
/// An estimator run names the images it ran on, so an image where it found nothing still counts.
struct EvaluationScope {
  std::set<std::pair<int, int>> images;  ///< (scene_id, im_id); empty: the images the estimates mention
  std::set<int> objects;
  /// Every target of the dataset (test_targets_bop19.json, or without it every ground-truth instance of every test
  /// image), whatever the estimates mention: BOP's rule, a missing estimate is a miss. Overrides images.
  bool all_targets = false;
};

EvaluationReport evaluate(const Dataset& dataset, const std::vector<Estimate>& estimates,
                          const EvaluationScope& scope = {});
/// An object's name as the report holds it (obj_000005 when it holds none), and the width of the widest, at least 14.
std::string report_name(const EvaluationReport& report, int obj_id);
int name_width(const EvaluationReport& report);
/// The table of the paper's Table 2: one row per object, then the average.
std::string format_recall_table(const EvaluationReport& report, const std::string& method);
/// {"average_recall", "objects": {id: {"name", "recall", "count", "correct"}}, "estimates": [{..., "instances", "matched"}]}
std::string format_report_json(const EvaluationReport& report);
void write_report_json(const std::string& path, const EvaluationReport& report);

}  // namespace pose
