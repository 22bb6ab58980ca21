#include "pose/experiment.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <tuple>

#include "pose/error.hpp"
#include "pose/mesh.hpp"
#include "pose/metrics.hpp"
#include "pose/overlay.hpp"
#include "pose/render.hpp"

namespace pose {
namespace {

using Clock = std::chrono::steady_clock;

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// The frame's colour image, or its depth as grey where there is none.
RgbImage base_image(const Frame& f) {
  if (!f.rgb.pixels.empty()) return f.rgb;
  RgbImage im;
  im.width = f.depth.width;
  im.height = f.depth.height;
  im.pixels.resize(f.depth.pixels.size());
  for (std::size_t i = 0; i < im.pixels.size(); ++i) {
    const auto g = static_cast<std::uint8_t>(std::clamp((f.depth.pixels[i] * f.camera.depth_scale - 300.0) / 1500.0 * 255, 0.0, 255.0));
    im.pixels[i] = {g, g, g};
  }
  return im;
}

void write_overlay(const std::string& path, const Frame& frame, const SceneFrame& truth,
                   const std::map<int, ObjectModel>& models, const std::vector<const PoseEstimate*>& estimates) {
  RgbImage im = base_image(frame);
  RenderOptions opt;
  opt.coordinates = false;
  opt.color = false;
  for (const PoseEstimate* e : estimates) {
    const ObjectModel& m = lookup(models, e->obj_id, "the model of object");
    for (const GtInstance& g : truth.gt)
      if (g.obj_id == e->obj_id) draw_contour(im, render(m.mesh, g.pose, frame.camera, opt).mask, Rgb{40, 90, 255}, 2);
    if (e->pose) draw_contour(im, render(m.mesh, *e->pose, frame.camera, opt).mask, Rgb{30, 230, 60}, 2);
    for (const InstanceAnswer& a : e->further)
      draw_contour(im, render(m.mesh, a.pose, frame.camera, opt).mask, Rgb{30, 230, 60}, 2);
    for (const Correspondence& c : e->pixels)  // the pose-consistent pixels, in red
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = c.x + dx, y = c.y + dy;
          if (x >= 0 && y >= 0 && x < im.width && y < im.height) im.at(x, y) = Rgb{255, 40, 40};
        }
  }
  write_rgb_png(path, im);
}

}  // namespace

std::vector<ImageRef> dataset_images(const Dataset& dataset) {
  const std::set<std::pair<int, int>> ids = test_images(dataset);
  std::vector<ImageRef> out;
  for (const auto& [s, im] : ids)
    if (std::filesystem::exists(dataset.depth_path(s, im))) out.push_back({s, im});
  return out;
}

std::vector<ImageRef> shard_images(const std::vector<ImageRef>& images, int index, int count) {
  if (count < 1 || index < 0 || index >= count)
    throw std::invalid_argument("shard " + std::to_string(index) + "/" + std::to_string(count) + " does not exist");
  std::vector<ImageRef> out;
  for (std::size_t k = static_cast<std::size_t>(index); k < images.size(); k += static_cast<std::size_t>(count))
    out.push_back(images[k]);
  return out;
}

namespace {

/// The run's objects (all of the dataset's when options name none), each loaded once.
std::map<int, ObjectModel> load_run_objects(const Dataset& dataset, const RunOptions& options, std::vector<int>& objects) {
  objects = options.objects;
  if (objects.empty())
    for (const auto& [id, info] : dataset.models) objects.push_back(id);
  std::map<int, ObjectModel> models;
  for (int id : objects) models.emplace(id, load_object_model(dataset, id));
  return models;
}

/// RunOptions::instances with 0: per (scene, image, object), the inst_count of the dataset's targets.
using TargetCounts = std::map<std::tuple<int, int, int>, std::size_t>;
TargetCounts target_counts(const Dataset& dataset) {
  TargetCounts counts;
  for (const Target& t : dataset.targets)
    counts[{t.scene_id, t.im_id, t.obj_id}] = static_cast<std::size_t>(std::max(1, t.inst_count));
  return counts;
}

/// RunOptions::instances for one object in one image: as asked, else the target's inst_count, else the image's
/// ground-truth instances of the object, at least 1.
std::size_t instances_to_answer(const TargetCounts& targets, const ImageRef& ref, const SceneFrame& truth, int obj_id,
                                std::size_t asked) {
  if (asked > 0) return asked;
  if (const auto it = targets.find({ref.scene_id, ref.im_id, obj_id}); it != targets.end()) return it->second;
  const auto n = static_cast<std::size_t>(
      std::count_if(truth.gt.begin(), truth.gt.end(), [&](const GtInstance& g) { return g.obj_id == obj_id; }));
  return std::max<std::size_t>(1, n);
}

/// One estimator on one object, answering up to `instances` instances (the parameters are plain values).
PoseEstimate estimate_with(const std::string& method, const Frame& frame, const ObjectPrediction& prediction,
                           const ObjectModel& model, const RunOptions& options, std::size_t instances) {
  if (method == "crf") {
    CrfParams p = options.crf;
    p.stage_three.instances = instances;
    return estimate_crf(frame, prediction, model, p);
  }
  RansacParams p = options.ransac;
  p.stage_three.instances = instances;
  return estimate_ransac(frame, prediction, model, p);
}

}  // namespace

RunResult run_images(const Dataset& dataset, Predictor& predictor, const std::vector<ImageRef>& images,
                     const RunOptions& options) {
  std::vector<int> objects;
  const std::map<int, ObjectModel> models = load_run_objects(dataset, options, objects);
  for (const std::string& m : options.methods)
    if (m != "crf" && m != "ransac") throw std::invalid_argument("unknown method '" + m + "' (crf or ransac)");
  if (!options.overlay_dir.empty()) std::filesystem::create_directories(options.overlay_dir);

  const TargetCounts targets = target_counts(dataset);
  RunResult result;
  result.images = images;
  std::map<int, Scene> scenes;
  std::vector<ObjectPrediction> predictions;  // reused from frame to frame
  for (std::size_t k = 0; k < images.size(); ++k) {
    const ImageRef& ref = images[k];
    auto sit = scenes.find(ref.scene_id);
    if (sit == scenes.end()) sit = scenes.emplace(ref.scene_id, load_scene(dataset, ref.scene_id)).first;
    const Frame frame = load_frame(dataset, sit->second, ref.im_id);
    const SceneFrame& truth = lookup(sit->second.frames, ref.im_id, "the scene_camera entry of image");
    const auto t0 = Clock::now();
    predictor.predict_into(frame, objects, predictions);
    const double predict_s = std::chrono::duration<double>(Clock::now() - t0).count();
    result.predict_s += predict_s;
    const std::size_t first = result.runs.size();
    for (const std::string& method : options.methods)
      for (std::size_t o = 0; o < objects.size(); ++o) {
        ObjectRun r;
        r.scene_id = ref.scene_id;
        r.im_id = ref.im_id;
        r.method = method;
        r.predict_s = predict_s;
        for (const GtInstance& g : truth.gt) r.in_image = r.in_image || g.obj_id == objects[o];
        const ObjectModel& model = lookup(models, objects[o], "the model of object");
        r.estimate = estimate_with(method, frame, predictions[o], model, options,
                                   instances_to_answer(targets, ref, truth, objects[o], options.instances));
        result.runs.push_back(std::move(r));
      }
    if (!options.overlay_dir.empty() && options.overlay_every > 0 && k % static_cast<std::size_t>(options.overlay_every) == 0)
      for (const std::string& method : options.methods) {
        std::vector<const PoseEstimate*> mine;
        for (std::size_t i = first; i < result.runs.size(); ++i)
          if (result.runs[i].method == method) mine.push_back(&result.runs[i].estimate);
        write_overlay(options.overlay_dir + "/" + method + "_" + pad6(ref.scene_id) + "_" + pad6(ref.im_id) + ".png",
                      frame, truth, models, mine);
      }
    if (options.progress) options.progress(k + 1, images.size());
  }
  return result;
}

AbsentFrames AbsentFrames::open(const std::string& dir) {
  AbsentFrames a;
  a.root = dir;
  if (std::filesystem::exists(dir + "/frames.json")) {
    a.backgrounds = true;
    a.set_ = std::make_shared<const BackgroundSet>(load_backgrounds(dir));
    for (const BackgroundFrame& f : a.set_->frames) a.names.push_back(f.name);
  } else if (std::filesystem::exists(dir + "/camera.json")) {
    a.dataset_ = std::make_shared<const Dataset>(load_dataset(dir));
    a.images = dataset_images(*a.dataset_);
    for (const ImageRef& r : a.images) a.names.push_back(pad6(r.scene_id) + "/" + pad6(r.im_id));
  } else {
    throw DataError(dir, "neither a folder of background frames (frames.json) nor a BOP dataset (camera.json)");
  }
  return a;
}

Frame AbsentFrames::load(std::size_t k) const {
  if (backgrounds) {
    const BackgroundFrame& b = set_->frames.at(k);
    Frame f;
    f.scene_id = -1;
    f.im_id = static_cast<int>(k);
    f.camera = b.camera;
    f.depth = b.depth;
    f.rgb = b.rgb;
    derive_geometry(f);
    return f;
  }
  const ImageRef& r = images.at(k);
  return load_frame(*dataset_, load_scene(*dataset_, r.scene_id), r.im_id);
}

std::vector<AbsentRun> run_absent(const Dataset& models, Predictor& predictor, const std::vector<AbsentFrames>& sources,
                                  const RunOptions& options) {
  std::vector<int> objects;
  const std::map<int, ObjectModel> loaded = load_run_objects(models, options, objects);
  if (!options.overlay_dir.empty()) std::filesystem::create_directories(options.overlay_dir);
  std::size_t total = 0, done = 0;
  for (const AbsentFrames& src : sources) total += src.names.size();
  std::vector<AbsentRun> runs;
  std::vector<ObjectPrediction> predictions;
  for (const AbsentFrames& src : sources)
    for (std::size_t k = 0; k < src.names.size(); ++k) {
      const Frame frame = src.load(k);
      predictor.predict_into(frame, objects, predictions);
      for (const std::string& method : options.methods) {
        std::vector<const PoseEstimate*> false_poses;
        const std::size_t first = runs.size();
        for (std::size_t o = 0; o < objects.size(); ++o) {
          const ObjectModel& model = lookup(loaded, objects[o], "the model of object");
          AbsentRun r{src.root + ":" + src.names[k], method,
                      method == "crf" ? estimate_crf(frame, predictions[o], model, options.crf)
                                      : estimate_ransac(frame, predictions[o], model, options.ransac)};
          runs.push_back(std::move(r));
        }
        for (std::size_t i = first; i < runs.size(); ++i)
          if (runs[i].estimate.pose) false_poses.push_back(&runs[i].estimate);
        if (!options.overlay_dir.empty() && !false_poses.empty()) {
          std::string stem = src.names[k];
          if (stem.size() > 4 && stem.compare(stem.size() - 4, 4, ".png") == 0) stem.resize(stem.size() - 4);
          for (char& c : stem)
            if (c == '/') c = '_';
          stem += ".png";
          write_overlay(options.overlay_dir + "/" + method + "_absent_" + stem, frame, SceneFrame{}, loaded, false_poses);
        }
      }
      if (options.progress) options.progress(++done, total);
    }
  return runs;
}

namespace {

/// Per method and object: pairs with a pose, and all pairs.
std::map<std::string, std::map<int, std::pair<std::size_t, std::size_t>>> absent_counts(const std::vector<AbsentRun>& runs) {
  std::map<std::string, std::map<int, std::pair<std::size_t, std::size_t>>> c;
  for (const AbsentRun& r : runs) {
    auto& n = c[r.method][r.estimate.obj_id];
    n.first += r.estimate.pose.has_value();
    ++n.second;
  }
  return c;
}

}  // namespace

std::string format_absent_table(const Dataset& models, const std::vector<AbsentRun>& runs, const std::vector<std::string>& methods) {
  const auto counts = absent_counts(runs);
  std::size_t w = 14;
  for (const auto& [id, info] : models.models) w = std::max(w, models.object_name(id).size());
  std::string out = "Absent objects: (object, frame) pairs where the object is not in the frame and the method answers with a pose\n";
  char buf[256];
  std::snprintf(buf, sizeof buf, "%-*s", static_cast<int>(w), "Object");
  out += buf;
  for (const std::string& m : methods) {
    std::snprintf(buf, sizeof buf, " | %16s", m == "crf" ? "CRF" : "RANSAC");
    out += buf;
  }
  out += "\n" + std::string(w, '-');
  for (std::size_t k = 0; k < methods.size(); ++k) out += "-+-" + std::string(16, '-');
  out += "\n";
  std::map<std::string, std::pair<std::size_t, std::size_t>> all;
  for (const auto& [id, info] : models.models) {
    std::snprintf(buf, sizeof buf, "%-*s", static_cast<int>(w), models.object_name(id).c_str());
    out += buf;
    for (const std::string& m : methods) {
      const auto mit = counts.find(m);
      std::pair<std::size_t, std::size_t> n{0, 0};
      if (mit != counts.end() && mit->second.count(id)) n = mit->second.at(id);
      all[m].first += n.first;
      all[m].second += n.second;
      std::snprintf(buf, sizeof buf, " | %6zu of %6zu", n.first, n.second);
      out += buf;
    }
    out += "\n";
  }
  out += std::string(w, '-');
  for (std::size_t k = 0; k < methods.size(); ++k) out += "-+-" + std::string(16, '-');
  std::snprintf(buf, sizeof buf, "\n%-*s", static_cast<int>(w), "All");
  out += buf;
  for (const std::string& m : methods) {
    const auto& n = all[m];
    std::snprintf(buf, sizeof buf, " | %5.1f%% of %5zu", n.second ? 100.0 * n.first / n.second : 0.0, n.second);
    out += buf;
  }
  return out + "\n";
}

void write_absent_report(const std::string& path, const Dataset& models, const std::vector<AbsentRun>& runs,
                         const std::vector<std::string>& methods) {
  const auto counts = absent_counts(runs);
  nlohmann::json j;
  j["dataset"] = models.root;
  for (const std::string& m : methods) {
    nlohmann::json mj;
    std::size_t with = 0, pairs = 0;
    const auto mit = counts.find(m);
    if (mit != counts.end())
      for (const auto& [id, n] : mit->second) {
        mj["objects"][std::to_string(id)] = {{"name", models.object_name(id)}, {"with_pose", n.first}, {"pairs", n.second}};
        with += n.first;
        pairs += n.second;
      }
    mj["with_pose"] = with;
    mj["pairs"] = pairs;
    mj["rate"] = pairs ? static_cast<double>(with) / static_cast<double>(pairs) : 0.0;
    mj["poses"] = nlohmann::json::array();
    for (const AbsentRun& r : runs)
      if (r.method == m && r.estimate.pose)
        mj["poses"].push_back({{"frame", r.frame}, {"obj_id", r.estimate.obj_id}, {"score", r.estimate.score}});
    j["methods"][m] = mj;
  }
  std::ofstream out(path);
  if (!out) throw DataError(path, "cannot open for writing");
  out << j.dump(2) << "\n";
  if (!out) throw DataError(path, "write error");
}

std::vector<Estimate> method_estimates(const RunResult& run, const std::string& method) {
  std::map<std::pair<int, int>, double> image_time;
  for (const ObjectRun& r : run.runs)
    if (r.method == method) {
      auto [it, fresh] = image_time.try_emplace({r.scene_id, r.im_id}, r.predict_s);
      it->second += r.estimate.times.total();
    }
  std::vector<Estimate> out;
  for (const ObjectRun& r : run.runs)
    if (r.method == method && r.estimate.pose) {
      const double time = lookup(image_time, std::pair<int, int>{r.scene_id, r.im_id}, "the time of image");
      out.push_back({r.scene_id, r.im_id, r.estimate.obj_id, r.estimate.score, *r.estimate.pose, time});
      for (const InstanceAnswer& a : r.estimate.further)
        out.push_back({r.scene_id, r.im_id, r.estimate.obj_id, a.score, a.pose, time});
    }
  return out;
}

namespace {

struct ObjectStats {
  double hypotheses = 0;  ///< mean per image
  double generated = 0;   ///< mean per image, before refinement and scoring
  double stage[3] = {0, 0, 0}, total = 0;  ///< medians, seconds, over images where the object is present
  std::size_t images = 0;
};

std::map<int, ObjectStats> object_stats(const RunResult& run, const std::string& method) {
  std::map<int, std::vector<const ObjectRun*>> by;
  for (const ObjectRun& r : run.runs)
    if (r.method == method && r.in_image) by[r.estimate.obj_id].push_back(&r);
  std::map<int, ObjectStats> out;
  for (const auto& [id, rs] : by) {
    ObjectStats s;
    s.images = rs.size();
    std::vector<double> t[4];
    for (const ObjectRun* r : rs) {
      s.hypotheses += static_cast<double>(r->estimate.hypotheses) / static_cast<double>(rs.size());
      s.generated += static_cast<double>(r->estimate.generated.size()) / static_cast<double>(rs.size());
      t[0].push_back(r->estimate.times.stage_one_s);
      t[1].push_back(r->estimate.times.stage_two_s);
      t[2].push_back(r->estimate.times.stage_three_s);
      t[3].push_back(r->estimate.times.total());
    }
    for (int k = 0; k < 3; ++k) s.stage[k] = median(t[k]);
    s.total = median(t[3]);
    out[id] = s;
  }
  return out;
}

/// (object, image) pairs of the run where the object is not in the image: how many got a pose, of how many.
std::pair<std::size_t, std::size_t> absent_pairs(const RunResult& run, const std::string& method) {
  std::size_t with = 0, all = 0;
  for (const ObjectRun& r : run.runs)
    if (r.method == method && !r.in_image) {
      ++all;
      with += r.estimate.pose.has_value();
    }
  return {with, all};
}

EvaluationScope scope_of(const RunResult& run) {
  EvaluationScope scope;
  for (const ImageRef& i : run.images) scope.images.insert({i.scene_id, i.im_id});
  for (const ObjectRun& r : run.runs) scope.objects.insert(r.estimate.obj_id);
  return scope;
}

}  // namespace

RunEvaluation evaluate_run(const Dataset& dataset, const RunResult& run, const std::vector<std::string>& methods) {
  const EvaluationScope scope = scope_of(run);
  std::map<int, std::vector<Eigen::Vector3f>> points;  // models_eval vertices, as evaluate() scores with
  RunEvaluation out;
  for (const std::string& method : methods) {
    MethodEvaluation& me = out[method];
    me.answers = evaluate(dataset, method_estimates(run, method), scope);
    std::map<std::tuple<int, int, int>, const PoseEstimate*> estimate_of;
    for (const ObjectRun& r : run.runs)
      if (r.method == method) estimate_of[{r.scene_id, r.im_id, r.estimate.obj_id}] = &r.estimate;
    for (const TargetScore& t : me.answers.targets) {
      auto pit = points.find(t.obj_id);
      if (pit == points.end()) pit = points.emplace(t.obj_id, read_ply(dataset.model_path(t.obj_id, true)).vertices).first;
      const auto e = estimate_of.find({t.scene_id, t.im_id, t.obj_id});
      const bool correct = e != estimate_of.end() &&
                           first_within_any(e->second->generated, t.truths, pit->second, t.symmetric, t.threshold) >= 0;
      me.pool_correct.push_back(correct);
      std::ptrdiff_t rank = -1;
      double right_score = 0;
      if (e != estimate_of.end()) {
        std::vector<Pose> refined;
        for (const auto& [pose, score] : e->second->refined) refined.push_back(pose);
        rank = first_within_any(refined, t.truths, pit->second, t.symmetric, t.threshold);
        if (rank >= 0) right_score = e->second->refined[static_cast<std::size_t>(rank)].second.score();
      }
      me.refined_rank.push_back(rank);
      me.refined_right_score.push_back(right_score);
      ObjectRecall& o = me.pool[t.obj_id];
      ++o.count;
      if (correct) ++o.correct;
    }
    double sum = 0;
    for (const auto& [id, o] : me.pool) sum += o.recall();
    me.pool_average = me.pool.empty() ? 0 : sum / static_cast<double>(me.pool.size());
  }
  return out;
}

std::string format_run_table(const RunResult& run, const RunEvaluation& evaluation) {
  std::string out;
  char buf[256];
  // The CRF first, as in the paper's comparison (the map is ordered by name, and "crf" < "ransac").
  for (const auto& [method, me] : evaluation) {
    const EvaluationReport& rep = me.answers;
    const auto stats = object_stats(run, method);
    const int w = name_width(rep);
    std::snprintf(buf, sizeof buf,
                  "%s: ADD/ADI recall (< 0.1 d) of the answer and of the generated pool (any hypothesis correct before "
                  "refinement), hypotheses generated and refined per image, median time per object (ms)\n",
                  method == "crf" ? "CRF pipeline (Michel et al. 2017)" : "RANSAC baseline (Brachmann et al. 2014)");
    out += buf;
    std::snprintf(buf, sizeof buf, "%-*s | %7s | %7s | %7s | %7s | %7s | %8s | %8s | %8s | %8s\n", w, "Object", "recall",
                  "pool", "targets", "gen/img", "ref/img", method == "crf" ? "TRW-S" : "sample",
                  method == "crf" ? "QPBO" : "prescore", "ICP+score", "total");
    out += buf;
    std::string rule = std::string(static_cast<std::size_t>(w), '-');
    for (int k = 0; k < 5; ++k) rule += "-+-" + std::string(7, '-');
    for (int k = 0; k < 4; ++k) rule += "-+-" + std::string(8, '-');
    rule += "\n";
    out += rule;
    double gen = 0, hyp = 0, tot[4] = {0, 0, 0, 0};
    for (const auto& [id, o] : rep.objects) {
      const auto sit = stats.find(id);
      const ObjectStats s = sit == stats.end() ? ObjectStats{} : sit->second;
      const auto pit = me.pool.find(id);
      const double pool = pit == me.pool.end() ? 0.0 : pit->second.recall();
      std::snprintf(buf, sizeof buf, "%-*s | %6.1f%% | %6.1f%% | %7zu | %7.1f | %7.1f | %8.1f | %8.1f | %8.1f | %8.1f\n",
                    w, report_name(rep, id).c_str(), 100.0 * o.recall(), 100.0 * pool, o.count, s.generated, s.hypotheses,
                    1e3 * s.stage[0], 1e3 * s.stage[1], 1e3 * s.stage[2], 1e3 * s.total);
      out += buf;
      gen += s.generated;
      hyp += s.hypotheses;
      for (int k = 0; k < 3; ++k) tot[k] += s.stage[k];
      tot[3] += s.total;
    }
    const double n = rep.objects.empty() ? 1.0 : static_cast<double>(rep.objects.size());
    out += rule;
    std::snprintf(buf, sizeof buf, "%-*s | %6.1f%% | %6.1f%% | %7s | %7.1f | %7.1f | %8.1f | %8.1f | %8.1f | %8.1f\n\n",
                  w, "Average", 100.0 * rep.average_recall, 100.0 * me.pool_average, "", gen / n, hyp / n,
                  1e3 * tot[0] / n, 1e3 * tot[1] / n, 1e3 * tot[2] / n, 1e3 * tot[3] / n);
    out += buf;
    const auto [with_pose, absent] = absent_pairs(run, method);
    if (absent > 0) {
      std::snprintf(buf, sizeof buf, "Absent objects: %zu of %zu (object, image) pairs without the object answered with a pose\n\n",
                    with_pose, absent);
      out += buf;
    }
  }
  return out;
}

void write_run_report(const std::string& path, const Dataset& dataset, const RunResult& run,
                      const RunEvaluation& evaluation, const std::string& predictor) {
  nlohmann::json j;
  j["dataset"] = dataset.root;
  j["predictor"] = predictor;
  j["images"] = run.images.size();
  j["predict_s"] = run.predict_s;
  for (const auto& [method, me] : evaluation) {
    nlohmann::json m = nlohmann::json::parse(format_report_json(me.answers));  // eval-results' report, the same shape
    m["pool_average_recall"] = me.pool_average;
    const auto [with_pose, absent] = absent_pairs(run, method);
    m["absent_pairs"] = absent;
    m["absent_with_pose"] = with_pose;
    for (const auto& [id, o] : me.pool) m["objects"][std::to_string(id)]["pool_recall"] = o.recall();
    for (std::size_t k = 0; k < me.answers.targets.size(); ++k) {
      m["estimates"][k]["pool_correct"] = bool(me.pool_correct[k]);
      m["estimates"][k]["refined_right_rank"] = me.refined_rank[k];
      m["estimates"][k]["refined_right_score"] = me.refined_right_score[k];
    }
    for (const auto& [id, s] : object_stats(run, method))
      m["objects"][std::to_string(id)]["stats"] = {{"images", s.images},
                                                   {"generated_per_image", s.generated},
                                                   {"hypotheses_per_image", s.hypotheses},
                                                   {"median_stage_one_s", s.stage[0]},
                                                   {"median_stage_two_s", s.stage[1]},
                                                   {"median_stage_three_s", s.stage[2]},
                                                   {"median_total_s", s.total}};
    m["runs"] = nlohmann::json::array();
    for (const ObjectRun& r : run.runs) {
      if (r.method != method) continue;
      const PoseEstimate& e = r.estimate;
      nlohmann::json x = {{"scene_id", r.scene_id}, {"im_id", r.im_id}, {"obj_id", e.obj_id},
                          {"in_image", r.in_image}, {"found", e.pose.has_value()}, {"score", e.score},
                          {"graph_nodes", e.graph_nodes}, {"node_pitch", e.node_pitch}, {"stage_one_inliers", e.stage_one_inliers},
                          {"components", e.components}, {"submodels", e.submodels},
                          {"qpbo_labelled", e.qpbo_labelled}, {"generated", e.generated.size()},
                          {"hypotheses", e.hypotheses},
                          {"pose_consistent_pixels", e.pixels.size()},
                          {"stage_one_s", e.times.stage_one_s}, {"stage_two_s", e.times.stage_two_s},
                          {"stage_three_s", e.times.stage_three_s}};
      if (!e.reason.empty()) x["reason"] = e.reason;
      if (!e.further.empty()) {
        x["further_instances"] = nlohmann::json::array();
        for (const InstanceAnswer& a : e.further) x["further_instances"].push_back({{"score", a.score}});
      }
      m["runs"].push_back(x);
    }
    j["methods"][method] = m;
  }
  std::ofstream out(path);
  if (!out) throw DataError(path, "cannot open for writing");
  out << j.dump(2) << "\n";
  if (!out) throw DataError(path, "write error");
}

}  // namespace pose
