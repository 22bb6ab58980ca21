// Evaluation of results against ground truth.

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <tuple>

#include "pose/error.hpp"
#include "pose/evaluation.hpp"
#include "pose/mesh.hpp"
#include "pose/metrics.hpp"

namespace pose {

EvaluationReport evaluate(const Dataset& dataset, const std::vector<Estimate>& estimates, const EvaluationScope& scope) {
  using Key = std::tuple<int, int, int>;
  // Every estimate of an object in an image, best score first: a target of n instances takes the best n (BOP).
  std::map<Key, std::vector<const Estimate*>> ranked;
  std::set<std::pair<int, int>> covered;
  for (const Estimate& e : estimates) {
    covered.insert({e.scene_id, e.im_id});
    ranked[Key{e.scene_id, e.im_id, e.obj_id}].push_back(&e);
  }
  for (auto& [k, v] : ranked)
    std::stable_sort(v.begin(), v.end(), [](const Estimate* a, const Estimate* b) { return a->score > b->score; });
  if (!scope.images.empty()) covered = scope.images;
  if (scope.all_targets) covered = test_images(dataset);
  // Targets of the covered images.
  std::vector<Target> targets;
  std::map<int, Scene> scenes;
  auto scene = [&](int id) -> const Scene& {
    auto it = scenes.find(id);
    if (it == scenes.end()) it = scenes.emplace(id, load_scene(dataset, id)).first;
    return it->second;
  };
  if (!dataset.targets.empty()) {
    for (const Target& t : dataset.targets)
      if (covered.count({t.scene_id, t.im_id})) targets.push_back(t);
  } else {  // an object's instances in an image are one target, in the order the ground truth first names them
    for (const auto& [s, im] : covered) {
      const auto fit = scene(s).frames.find(im);
      if (fit == scene(s).frames.end()) continue;
      const std::size_t first = targets.size();
      for (const GtInstance& g : fit->second.gt) {
        auto same = std::find_if(targets.begin() + static_cast<std::ptrdiff_t>(first), targets.end(),
                                 [&](const Target& t) { return t.obj_id == g.obj_id; });
        if (same == targets.end()) targets.push_back(Target{s, im, g.obj_id, 1});
        else ++same->inst_count;
      }
    }
  }
  std::map<int, PoseError> errors;  // per object: its models_eval points, read once
  EvaluationReport r;
  for (const Target& t : targets) {
    if (!scope.objects.empty() && !scope.objects.count(t.obj_id)) continue;
    const Scene& s = scene(t.scene_id);
    auto fit = s.frames.find(t.im_id);
    if (fit == s.frames.end())
      throw DataError(s.dir + "/scene_gt.json", "no ground truth for image " + std::to_string(t.im_id));
    TargetScore ts;
    for (const GtInstance& g : fit->second.gt)
      if (g.obj_id == t.obj_id) ts.truths.push_back(g.pose);
    if (ts.truths.empty())
      throw DataError(s.dir + "/scene_gt.json", "image " + std::to_string(t.im_id) + " has no ground truth for object " +
                                                  std::to_string(t.obj_id));
    auto info = dataset.models.find(t.obj_id);
    if (info == dataset.models.end())
      throw DataError(dataset.root + "/models/models_info.json", "no entry for object " + std::to_string(t.obj_id));
    ts.scene_id = t.scene_id;
    ts.im_id = t.im_id;
    ts.obj_id = t.obj_id;
    ts.symmetric = info->second.symmetric;
    ts.threshold = 0.1 * info->second.diameter;
    ts.instances = std::max(1, t.inst_count);
    ts.truth = ts.truths.front();
    auto est = ranked.find(Key{t.scene_id, t.im_id, t.obj_id});
    if (est != ranked.end()) {
      auto found = errors.find(t.obj_id);
      if (found == errors.end())
        found = errors.emplace(t.obj_id, PoseError(read_ply(dataset.model_path(t.obj_id, true)).vertices, ts.symmetric))
                    .first;
      const PoseError& error = found->second;
      std::vector<bool> taken(ts.truths.size(), false);
      const std::size_t n = std::min(static_cast<std::size_t>(ts.instances), est->second.size());
      for (std::size_t k = 0; k < n; ++k) {  // each estimate to the nearest instance not yet matched
        const Pose& pose = est->second[k]->pose;
        double nearest = INFINITY;
        std::size_t at = 0;
        for (std::size_t i = 0; i < ts.truths.size(); ++i) {
          if (taken[i]) continue;
          const double err = error(pose, ts.truths[i]);
          if (err < nearest) nearest = err, at = i;
        }
        if (k == 0) {
          ts.error = nearest;
          ts.truth = ts.truths[at];
        }
        if (nearest < ts.threshold) {
          taken[at] = true;
          ++ts.matched;
        }
      }
      ts.correct = ts.matched > 0;
    }
    ObjectRecall& o = r.objects[t.obj_id];
    r.names[t.obj_id] = dataset.object_name(t.obj_id);
    o.count += static_cast<std::size_t>(ts.instances);
    o.correct += static_cast<std::size_t>(ts.matched);
    r.targets.push_back(ts);
  }
  double sum = 0;
  for (const auto& [id, o] : r.objects) sum += o.recall();
  r.average_recall = r.objects.empty() ? 0 : sum / static_cast<double>(r.objects.size());
  return r;
}

std::string report_name(const EvaluationReport& report, int obj_id) {
  const auto it = report.names.find(obj_id);
  return it != report.names.end() ? it->second : "obj_" + pad6(obj_id);
}

int name_width(const EvaluationReport& report) {
  std::size_t w = 14;
  for (const auto& [id, o] : report.objects) w = std::max(w, report_name(report, id).size());
  return static_cast<int>(w);
}

std::string format_recall_table(const EvaluationReport& report, const std::string& method) {
  std::string out;
  char buf[256];
  const int w = name_width(report);
  std::snprintf(buf, sizeof buf, "%-*s | %-18s | %8s\n", w, "Object", method.c_str(), "targets");
  out += buf;
  const std::string rule = std::string(static_cast<std::size_t>(w), '-') + "-+-" + std::string(18, '-') + "-+-" + std::string(8, '-') + "\n";
  out += rule;
  for (const auto& [id, o] : report.objects) {
    std::snprintf(buf, sizeof buf, "%-*s | %17.1f%% | %8zu\n", w, report_name(report, id).c_str(), 100.0 * o.recall(), o.count);
    out += buf;
  }
  out += rule;
  std::snprintf(buf, sizeof buf, "%-*s | %17.1f%% |\n", w, "Average", 100.0 * report.average_recall);
  out += buf;
  return out;
}

std::string format_report_json(const EvaluationReport& report) {
  nlohmann::json j;
  j["average_recall"] = report.average_recall;
  j["objects"] = nlohmann::json::object();
  for (const auto& [id, o] : report.objects)
    j["objects"][std::to_string(id)] = {{"name", report_name(report, id)}, {"recall", o.recall()}, {"count", o.count}, {"correct", o.correct}};
  j["estimates"] = nlohmann::json::array();
  for (const TargetScore& t : report.targets) {
    nlohmann::json e = {{"scene_id", t.scene_id}, {"im_id", t.im_id}, {"obj_id", t.obj_id},
                        {"metric", t.symmetric ? "ADI" : "ADD"}, {"threshold_mm", t.threshold}, {"correct", t.correct},
                        {"instances", t.instances}, {"matched", t.matched}};
    e["error_mm"] = t.error ? nlohmann::json(*t.error) : nlohmann::json(nullptr);
    j["estimates"].push_back(e);
  }
  return j.dump(2);
}

void write_report_json(const std::string& path, const EvaluationReport& report) {
  std::ofstream out(path);
  if (!out) throw DataError(path, "cannot open for writing");
  out << format_report_json(report) << "\n";
  if (!out) throw DataError(path, "write error");
}

}  // namespace pose
