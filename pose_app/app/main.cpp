// pose_app: 6D object pose estimation after Michel et al. (CVPR 2017), on gmopt.
//
//   pose_app estimate --dataset DIR --scene S --frame F [options]     poses of one frame as JSON, and overlays
//   pose_app eval --dataset DIR [options] [--out DIR] [--report FILE]  a whole dataset: BOP CSV, report, table
//       options: --objects 1,5,... --method crf|ransac|both --predictor forest|oracle|file --forest FILE
//                --predictions DIR --inlier-ratio R --oracle-seed S --oracle-patch P --oracle-min-wrong MM --shard i/n
//   pose_app train --dataset DIR --out FOREST [--trees N --depth D --frames N ...]  trains the forest
//   pose_app predict --dataset DIR --forest FOREST [--out DIR] [--oracle-patch P]  prediction quality and inlier
//       layout table (beside the oracle's with --oracle-patch); .pred files with --out
//   pose_app absent --dataset DIR --frames DIR [--frames DIR ...] [options]  false poses on frames without the objects
//   pose_app eval-results --dataset DIR --results FILE.csv [--report FILE.json] [--method NAME]
//       scores a BOP results CSV against the dataset's ground truth (ADD, ADI for symmetric objects, < 0.1 d)
//   pose_app synth --dataset SRC --out DIR --kind lmo-poses|random|tabletop [--frames N] [--occlusion X] --seed S
//       writes a synthetic BOP dataset (see pose/synth.hpp)

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <map>
#include <filesystem>
#include <functional>
#include <iostream>
#include <memory>
#include <string>

#include "pose/bop.hpp"
#include "pose/error.hpp"
#include "pose/evaluation.hpp"
#include "pose/experiment.hpp"
#include "pose/forest.hpp"
#include "pose/frame.hpp"
#include "pose/mesh.hpp"
#include "pose/predictor.hpp"
#include "pose/render_truth.hpp"
#include "pose/results.hpp"
#include "pose/synth.hpp"

namespace {

/// A progress bar on stderr, redrawn only when its percentage changes (a log of a long run stays short).
void progress_bar(const char* what, std::size_t done, std::size_t total) {
  static std::string last_what;
  static long last_percent = -1;
  const long percent = total > 0 ? static_cast<long>(100 * done / total) : 100;
  if (what == last_what && percent == last_percent && done != total) return;
  last_what = what;
  last_percent = percent;
  const std::size_t width = 40, filled = total > 0 ? width * done / total : width;
  std::fprintf(stderr, "\r%s [%s%s] %3ld%% %zu/%zu", what, std::string(filled, '#').c_str(),
               std::string(width - filled, ' ').c_str(), percent, done, total);
  if (done == total) std::fprintf(stderr, "\n");
}

/// The dataset, saying once when it has no models_eval/ (BOP's evaluation meshes): then models/ serves.
pose::Dataset open_dataset(const std::string& dir) {
  pose::Dataset d = pose::load_dataset(dir);
  if (!d.has_models_eval)
    std::cerr << "note: " << dir << " has no models_eval/; scoring and ICP use the meshes of models/\n";
  return d;
}

/// The meshes (models/) of the BOP datasets `dirs`, to stand in training scenes as distractors; says how many.
std::vector<std::string> distractor_meshes(const std::vector<std::string>& dirs) {
  std::vector<std::string> paths;
  for (const std::string& dir : dirs) {
    const pose::Dataset d = pose::load_dataset(dir);
    for (const auto& entry : d.models) paths.push_back(d.model_path(entry.first));
    std::cerr << "note: the " << d.models.size() << " meshes of " << dir
              << " stand in the training scenes as distractors (background)\n";
  }
  return paths;
}

/// --candidate-consensus, for the commands that predict with a forest.
void add_consensus_option(CLI::App* c, float& consensus_mm) {
  c->add_option("--candidate-consensus", consensus_mm,
                "forest: with more coordinate trees than the 3 candidates (train --coordinate-trees 6), take the 3 "
                "modes that most of the trees agree with, a mode's votes the others within this many mm (0: the "
                "first 3 trees', one each)")
      ->check(CLI::Range(0.0f, 1000.0f));
}

/// Says once what --candidate-consensus does with this forest.
void note_consensus(const pose::Forest& forest, const std::string& path, float consensus_mm) {
  if (consensus_mm <= 0) return;
  const std::size_t n = forest.coordinate_tree_count();
  if (n > static_cast<std::size_t>(pose::kCandidates))
    std::cerr << "note: the candidates are the 3 modes of most consensus among the " << n << " coordinate trees of "
              << path << " (within " << consensus_mm << " mm)\n";
  else
    std::cerr << "note: " << path << " has " << n << " coordinate trees, no more than the 3 candidates: "
              << "--candidate-consensus changes nothing\n";
}

struct EstimatorOptions {
  std::string dataset_dir, method = "crf", predictor = "oracle", forest_path, predictions_dir, objects;
  pose::OracleParams oracle;
  std::string shard = "0/1";
  std::vector<std::string> crf_settings, ransac_settings;
  double min_score = pose::ScoreParams{}.min_score;
  std::size_t instances = 0;
  float consensus_mm = 0;

  /// --instances, for the commands that run on a dataset's test images (estimate, eval).
  void add_instances(CLI::App* c) {
    c->add_option("--instances", instances,
                  "poses to answer at most per object and image, one per instance (default 0: as many as the image "
                  "holds, BOP's inst_count from test_targets_bop19.json, else its ground-truth instances, at least 1)");
  }

  void add(CLI::App* c) {
    c->add_option("--dataset", dataset_dir, "BOP dataset directory")->required();
    c->add_option("--objects", objects, "comma-separated object ids (default: all of the dataset's models)");
    c->add_option("--method", method, "crf (the paper), ransac (the baseline) or both on the same predictions")
        ->check(CLI::IsMember({"crf", "ransac", "both"}));
    c->add_option("--predictor", predictor, "object-coordinate predictor")
        ->check(CLI::IsMember({"forest", "oracle", "file"}));
    c->add_option("--forest", forest_path, "forest file for --predictor forest");
    c->add_option("--predictions", predictions_dir, "directory of .pred files for --predictor file");
    c->add_option("--inlier-ratio", oracle.inlier_ratio, "oracle: share of visible pixels with a true candidate")
        ->check(CLI::Range(0.0, 1.0));
    c->add_option("--oracle-seed", oracle.seed, "oracle: random seed");
    c->add_option("--oracle-patch", oracle.patch_pixels, "oracle: pixels per patch of inliers (default 32)")
        ->check(CLI::PositiveNumber);
    c->add_option("--oracle-min-wrong", oracle.min_wrong_mm,
                  "oracle: wrong candidates of visible pixels farther than this (mm) from the truth (default 5: none is "
                  "right by chance, so the inlier ratio is exact; 20: the variant without chance near-inliers; 0: "
                  "uniform on the whole surface, which adds chance inliers)")
        ->check(CLI::Range(0, 1000000));
    c->add_option("--min-score", min_score,
                  "answers scoring below this are \"no pose\" (score: support per seen pixel of the pose's silhouette, "
                  "-1 to 1, the same scale for every object and frame; pose/estimator.hpp)")
        ->capture_default_str();
    add_consensus_option(c, consensus_mm);
    c->add_option("--crf", crf_settings, "a CRF parameter NAME=VALUE (pose/crf.hpp CrfParams; repeatable), e.g. gamma=0.006");
    c->add_option("--ransac", ransac_settings,
                  "a RANSAC parameter NAME=VALUE (pose/ransac.hpp RansacParams; repeatable), e.g. max_draws=400000");
  }
  pose::CrfParams crf_params() const {
    pose::CrfParams p;
    p.stage_three.score.min_score = min_score;
    for (const std::string& s : crf_settings) pose::set_crf_param(p, s);
    return p;
  }
  pose::RansacParams ransac_params() const {
    pose::RansacParams p;
    p.stage_three.score.min_score = min_score;
    for (const std::string& s : ransac_settings) pose::set_ransac_param(p, s);
    return p;
  }
  std::vector<std::string> methods() const {
    if (method == "both") return {"crf", "ransac"};
    return {method};
  }
  /// The run's methods, objects and parameters, overlays into out/overlays, progress shown as `bar`.
  pose::RunOptions run_options(const std::string& out, const char* bar) const {
    pose::RunOptions ro;
    ro.methods = methods();
    ro.objects = object_ids();
    ro.crf = crf_params();
    ro.ransac = ransac_params();
    ro.instances = instances;
    ro.overlay_dir = out + "/overlays";
    ro.progress = [bar](std::size_t done, std::size_t total) { progress_bar(bar, done, total); };
    return ro;
  }
  std::vector<int> object_ids() const {
    std::vector<int> ids;
    std::size_t pos = 0;
    while (pos < objects.size()) {
      const std::size_t comma = objects.find(',', pos);
      const std::string item = objects.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
      try {
        std::size_t used = 0;
        ids.push_back(std::stoi(item, &used));
        if (used != item.size()) throw std::invalid_argument(item);
      } catch (const std::exception&) {
        throw std::invalid_argument("--objects: '" + item + "' is not an object id");
      }
      pos = comma == std::string::npos ? objects.size() : comma + 1;
    }
    return ids;
  }
  std::unique_ptr<pose::Predictor> make_predictor(const pose::Dataset& d) const {
    if (predictor == "oracle") return std::make_unique<pose::OraclePredictor>(d, oracle);
    if (predictor == "file") {
      if (predictions_dir.empty()) throw std::invalid_argument("--predictor file needs --predictions DIR");
      return std::make_unique<pose::FilePredictor>(predictions_dir);
    }
    if (forest_path.empty()) throw std::invalid_argument("--predictor forest needs --forest FILE (pose_app train makes one)");
    pose::Forest forest = pose::Forest::load(forest_path);
    note_consensus(forest, forest_path, consensus_mm);
    return std::make_unique<pose::ForestPredictor>(std::move(forest), 0, consensus_mm);
  }
  std::pair<int, int> shard_index() const {
    int i = 0, n = 0;
    char extra = 0;
    if (std::sscanf(shard.c_str(), "%d/%d%c", &i, &n, &extra) != 2 || n < 1 || i < 0 || i >= n)
      throw std::invalid_argument("--shard: '" + shard + "' is not i/n with 0 <= i < n");
    return {i, n};
  }
};

/// {"R": row-major 3 x 3, "t_mm", "score"}.
nlohmann::json answer_json(const pose::Pose& pose, double score) {
  std::vector<double> R, t;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R.push_back(pose.R(r, c));
  for (int r = 0; r < 3; ++r) t.push_back(pose.t(r));
  return {{"R", R}, {"t_mm", t}, {"score", score}};
}

nlohmann::json pose_json(const pose::PoseEstimate& e, const pose::Dataset& dataset) {
  nlohmann::json j = {{"obj_id", e.obj_id}, {"name", dataset.object_name(e.obj_id)}, {"found", e.pose.has_value()}};
  if (e.pose) {
    j.update(answer_json(*e.pose, e.score));
    for (const pose::InstanceAnswer& a : e.further) j["further_instances"].push_back(answer_json(a.pose, a.score));
  } else {
    j["reason"] = e.reason;
  }
  j["stats"] = {{"graph_nodes", e.graph_nodes}, {"stage_one_inliers", e.stage_one_inliers},
                {"components", e.components}, {"submodels", e.submodels}, {"qpbo_labelled", e.qpbo_labelled},
                {"generated", e.generated.size()}, {"hypotheses", e.hypotheses},
                {"pose_consistent_pixels", e.pixels.size()},
                {"trws_lower_bound", e.trws_lower_bound}, {"trws_energy", e.trws_energy},
                {"stage_one_s", e.times.stage_one_s}, {"stage_two_s", e.times.stage_two_s},
                {"stage_three_s", e.times.stage_three_s}};
  return j;
}

/// pose_app train: the forest, its training summary, the file.
void train_command(const std::string& train_dataset, const pose::ForestParams& fp, const std::string& train_out) {
  const pose::Dataset dataset = pose::load_dataset(train_dataset);
  const auto t0 = std::chrono::steady_clock::now();
  pose::TrainingSummary summary;
  const pose::Forest forest = pose::train_forest(dataset, fp, [](std::size_t done, std::size_t total) {
    progress_bar("train", done, total);
  }, &summary);
  for (const std::string& note : summary.notes) std::cout << "note: " << note << "\n";
  std::cout << summary.scenes << " training scenes (" << fp.scene_kind << ")";
  if (summary.desk_scenes > 0) std::cout << " and " << summary.desk_scenes << " desk scenes for the coordinate trees";
  std::cout << ", " << summary.channels
            << " features; per tree " << summary.object_samples << " object and " << summary.background_samples
            << " background pixels\n";
  forest.save(train_out);
  std::size_t nodes = 0;
  for (const auto& t : forest.trees) nodes += t.nodes.size();
  std::cout << "trained " << forest.trees.size() << " trees (" << nodes << " nodes) for " << forest.objects.size()
            << " objects in " << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()
            << " s; wrote " << train_out << "\n";
}

/// predict's table: a row per object and one for all (with `oracle_patch` > 0 the oracle's row below each).
void print_quality_table(const pose::Dataset& dataset, const std::map<int, pose::PredictionQuality>& quality,
                         const std::map<int, pose::PredictionQuality>& oracle_quality, int oracle_patch) {
  int w = 14;
  for (const auto& [id, q] : quality) w = std::max(w, static_cast<int>(dataset.object_name(id).size()));
  std::printf("%-*s | %9s | %9s | %9s | %11s | %14s | %13s | %13s | %9s | %7s\n", w, "Object", "visible", "precision",
              "recall", "FP on other", "inliers < 1 cm", "inliers < 5 mm", "< 5 mm, sym.", "px/patch", "ring");
  const auto row = [&](const std::string& name, const pose::PredictionQuality& q) {
    std::printf("%-*s | %9zu | %8.1f%% | %8.1f%% | %10.1f%% | %13.2f%% | %12.2f%% | %12.2f%% | %9.1f | %7.1f\n", w,
                name.c_str(), q.visible, 100 * q.precision(), 100 * q.recall(), 100 * q.confusion(),
                100 * q.inlier_ratio(), 100 * q.true_ratio(), 100 * q.true_image_ratio(), q.patch_pixels(),
                q.ring_support());
  };
  const auto oracle_row = [&](const pose::PredictionQuality& q) {
    std::printf("%-*s | %9s | %9s | %9s | %11s | %14s | %12.2f%% | %12.2f%% | %9.1f | %7.1f\n", w,
                ("  oracle " + std::to_string(oracle_patch)).c_str(), "", "", "", "", "", 100 * q.true_ratio(),
                100 * q.true_image_ratio(), q.patch_pixels(), q.ring_support());
  };
  pose::PredictionQuality all, all_oracle;
  for (const auto& [id, q] : quality) {
    row(dataset.object_name(id), q);
    all.add(q);
    if (oracle_patch > 0) {  // none for an object without a 5 mm inlier in any frame
      const auto o = oracle_quality.find(id);
      const pose::PredictionQuality oracle = o == oracle_quality.end() ? pose::PredictionQuality{} : o->second;
      oracle_row(oracle);
      all_oracle.add(oracle);
    }
  }
  row("All", all);
  if (oracle_patch > 0) oracle_row(all_oracle);
}

/// pose_app predict: the forest on every test image, the quality table per object (with --oracle-patch the oracle's
/// layout at the same share below each), and with --out the prediction files.
struct PredictOptions {
  std::string dataset, forest, out;
  int threads = 0, oracle_patch = 0;
  std::string render_truth = "none";
  float consensus_mm = 0;
};

void predict_command(const PredictOptions& po) {
  const pose::TruthRendering render_truth = pose::parse_truth_rendering(po.render_truth);
  const pose::Dataset dataset = open_dataset(po.dataset);
  const pose::Forest forest = pose::Forest::load(po.forest);
  note_consensus(forest, po.forest, po.consensus_mm);
  if (!po.out.empty()) std::filesystem::create_directories(po.out);
  // The visible masks and true coordinates, and with --oracle-patch the oracle's layout for comparison.
  pose::OracleParams oracle_params;
  if (po.oracle_patch > 0) oracle_params.patch_pixels = po.oracle_patch;
  pose::OraclePredictor truth(dataset, oracle_params);
  const bool compare = po.oracle_patch > 0;
  std::map<int, pose::PredictionQuality> quality, oracle_quality;
  const auto images = pose::dataset_images(dataset);
  std::map<int, pose::Scene> scenes;
  double seconds = 0;
  std::vector<pose::ObjectPrediction> preds;
  std::map<int, pose::Mesh> meshes;  // with --render-truth: the coloured meshes of models/
  const auto mesh = [&](int id) -> const pose::Mesh& {
    auto it = meshes.find(id);
    if (it == meshes.end()) it = meshes.emplace(id, pose::read_ply(dataset.model_path(id))).first;
    return it->second;
  };
  for (std::size_t k = 0; k < images.size(); ++k) {
    auto sit = scenes.find(images[k].scene_id);
    if (sit == scenes.end()) sit = scenes.emplace(images[k].scene_id, pose::load_scene(dataset, images[k].scene_id)).first;
    pose::Frame frame = pose::load_frame(dataset, sit->second, images[k].im_id);
    // The visible pixels of the forest's objects, on the frame as the sensor saw it.
    std::vector<pose::OraclePredictor::Truth> truths;
    for (int id : forest.objects) truths.push_back(truth.truth(frame, id));
    if (render_truth.any())
      pose::render_truth(frame, sit->second.frames.at(images[k].im_id).gt, mesh, [&](int id) -> const pose::Image<std::uint8_t>* {
        const auto it = std::find(forest.objects.begin(), forest.objects.end(), id);
        return it == forest.objects.end() ? nullptr : &truths[static_cast<std::size_t>(it - forest.objects.begin())].mask;
      }, render_truth, static_cast<unsigned>(k + 1));
    const auto t0 = std::chrono::steady_clock::now();
    forest.predict(frame, forest.objects, preds, po.threads, po.consensus_mm);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // Where any of the forest's objects is visible: an object's false positives there lie on another one (its own
    // pixels are no false positives, so one mask serves every object).
    pose::Image<std::uint8_t> objects = truths.empty() ? pose::Image<std::uint8_t>{} : truths.front().mask;
    for (const auto& t : truths)
      for (std::size_t i = 0; i < objects.pixels.size(); ++i) objects.pixels[i] |= t.mask.pixels[i];
    for (std::size_t o = 0; o < preds.size(); ++o) {
      const auto& p = preds[o];
      const auto& t = truths[o];
      // Symmetric objects: also the candidates within 5 mm of a symmetric image of the truth.
      const pose::Symmetries& sym = pose::lookup(dataset.models, p.obj_id, "the models_info entry of object").symmetries;
      const pose::Symmetries* symmetries = sym.empty() ? nullptr : &sym;
      const pose::PredictionQuality q = pose::prediction_quality(p, t.mask, t.coordinates, 10.0f, symmetries, &objects);
      quality[p.obj_id].add(q);
      if (compare && q.with_true > 0) {  // the oracle at this object's and frame's share
        truth.set_inlier_ratio(q.true_ratio());
        oracle_quality[p.obj_id].add(pose::prediction_quality(truth.predict(frame, {p.obj_id})[0], t.mask, t.coordinates, 10.0f, symmetries));
      }
      if (!po.out.empty())
        pose::write_prediction_file(pose::prediction_path(po.out, frame.scene_id, frame.im_id, p.obj_id), p);
    }
    progress_bar("predict", k + 1, images.size());
  }
  if (render_truth.any())
    std::printf("The annotated objects' visible pixels replaced by their rendering at the true pose (%s).\n",
                po.render_truth.c_str());
  std::printf("Forest prediction on %zu images (%.0f ms per image, all %zu objects); \"FP on other\": the share\n"
              "of the false positives (p > 0.5 outside the object) that lie on another of the objects; inliers < 5 mm\n"
              "(the oracle's definition): their share (\"sym.\": within 5 mm of the truth or of a symmetric image of\n"
              "it, for the objects with symmetries in models_info.json), pixels per 8-connected patch, and ring\n"
              "partners holding one per 2 x 2 node holding one (of stage one's 40)%s\n",
              images.size(), images.empty() ? 0.0 : 1e3 * seconds / static_cast<double>(images.size()),
              forest.objects.size(), compare ? "; below each object the oracle at the same share" : "");
  print_quality_table(dataset, quality, oracle_quality, compare ? po.oracle_patch : 0);
}

/// pose_app eval: an estimator over a dataset (or one shard of it): BOP CSV per method, the JSON report, overlays,
/// the table.
void eval_command(const EstimatorOptions& ev_opt, const std::string& ev_out, const std::string& ev_report,
                  int overlay_every) {
  const pose::Dataset dataset = open_dataset(ev_opt.dataset_dir);
  auto predictor = ev_opt.make_predictor(dataset);
  const auto [si, sn] = ev_opt.shard_index();
  const auto images = pose::shard_images(pose::dataset_images(dataset), si, sn);
  if (images.empty()) throw std::invalid_argument("no test image with depth in " + ev_opt.dataset_dir + " (shard " + ev_opt.shard + ")");
  pose::RunOptions ro = ev_opt.run_options(ev_out, "eval");
  ro.overlay_every = overlay_every;
  if (overlay_every <= 0) ro.overlay_dir.clear();
  std::filesystem::create_directories(ev_out);
  const pose::RunResult run = pose::run_images(dataset, *predictor, images, ro);
  const std::string ds_name = std::filesystem::path(dataset.root).filename().string();
  for (const std::string& m : ro.methods) {
    std::string csv = ev_out + "/" + m + "_" + (ds_name.empty() ? "dataset" : ds_name) + "-test";
    if (sn > 1) {
      char buf[64];
      std::snprintf(buf, sizeof buf, ".shard-%03d-of-%03d", si, sn);
      csv += buf;
    }
    csv += ".csv";
    pose::write_results_csv(csv, pose::method_estimates(run, m), /*header=*/si == 0);
    std::cerr << "wrote " << csv << "\n";
  }
  const std::string report = ev_report.empty() ? ev_out + "/report.json" : ev_report;
  const pose::RunEvaluation evaluation = pose::evaluate_run(dataset, run, ro.methods);
  pose::write_run_report(report, dataset, run, evaluation, predictor->name());
  std::cout << pose::format_run_table(run, evaluation);
  std::cerr << "report " << report;
  if (ro.overlay_dir.empty()) std::cerr << ", no overlays (--overlay-every 0)\n";
  else std::cerr << ", overlays in " << ro.overlay_dir << "/\n";
}

/// A subcommand: its options (filled when the command line is parsed) and what it runs.
struct Command {
  CLI::App* app;
  std::function<void()> run;
};

Command add_estimate(CLI::App& app) {
  struct Options {
    EstimatorOptions est;
    int scene_id = 0, frame_id = 0;
    std::string out = "pose_out";
  };
  auto o = std::make_shared<Options>();
  CLI::App* c = app.add_subcommand("estimate", "estimate the poses of one frame (JSON on stdout, overlays)");
  o->est.add(c);
  o->est.add_instances(c);
  c->add_option("--scene", o->scene_id, "scene id")->required();
  c->add_option("--frame", o->frame_id, "image id")->required();
  c->add_option("--out", o->out, "directory for the overlay images");
  return {c, [o] {
            const pose::Dataset dataset = open_dataset(o->est.dataset_dir);
            auto predictor = o->est.make_predictor(dataset);
            pose::RunOptions ro;
            ro.methods = o->est.methods();
            ro.objects = o->est.object_ids();
            ro.crf = o->est.crf_params();
            ro.ransac = o->est.ransac_params();
            ro.instances = o->est.instances;
            ro.overlay_dir = o->out;
            ro.overlay_every = 1;
            const pose::RunResult run = pose::run_images(dataset, *predictor, {{o->scene_id, o->frame_id}}, ro);
            nlohmann::json j = {{"scene_id", o->scene_id}, {"im_id", o->frame_id}, {"predictor", predictor->name()},
                                {"predict_s", run.predict_s}};
            for (const auto& r : run.runs) j["methods"][r.method].push_back(pose_json(r.estimate, dataset));
            std::cout << j.dump(2) << "\n";
            std::cerr << "overlays in " << o->out << "/\n";
          }};
}

Command add_eval(CLI::App& app) {
  struct Options {
    EstimatorOptions est;
    std::string out = "pose_eval", report;
    int overlay_every = 10;
  };
  auto o = std::make_shared<Options>();
  CLI::App* c = app.add_subcommand("eval", "run an estimator over a dataset: BOP CSV, JSON report, overlays, table");
  o->est.add(c);
  o->est.add_instances(c);
  c->add_option("--out", o->out, "output directory (CSV, overlays/)");
  c->add_option("--report", o->report, "JSON report file (default: OUT/report.json)");
  c->add_option("--shard", o->est.shard, "evaluate part i of n (0-based), e.g. 3/16 for a job array");
  c->add_option("--overlay-every", o->overlay_every, "write an overlay for every n-th image (0: none)");
  return {c, [o] { eval_command(o->est, o->out, o->report, o->overlay_every); }};
}

Command add_absent(CLI::App& app) {
  struct Options {
    EstimatorOptions est;
    std::vector<std::string> frames;
    std::string out = "pose_absent";
  };
  auto o = std::make_shared<Options>();
  CLI::App* c = app.add_subcommand(
      "absent", "run the estimators for the dataset's objects on frames that show none of them: how often a pose is "
                "answered for an object that is not there");
  o->est.add(c);
  c->add_option("--frames", o->frames,
                "frames without the objects: a folder with frames.json (background frames) or a BOP dataset of other "
                "objects; repeatable")
      ->required();
  c->add_option("--out", o->out, "output directory (report.json, overlays/ of the frames with a false pose)");
  return {c, [o] {
            const pose::Dataset dataset = open_dataset(o->est.dataset_dir);
            if (o->est.predictor == "oracle")
              throw std::invalid_argument("absent: the oracle knows the truth; use --predictor forest or file");
            auto predictor = o->est.make_predictor(dataset);
            std::vector<pose::AbsentFrames> sources;
            for (const std::string& d : o->frames) sources.push_back(pose::AbsentFrames::open(d));
            const pose::RunOptions ro = o->est.run_options(o->out, "absent");
            std::filesystem::create_directories(o->out);
            const auto runs = pose::run_absent(dataset, *predictor, sources, ro);
            std::cout << pose::format_absent_table(dataset, runs, ro.methods);
            pose::write_absent_report(o->out + "/report.json", dataset, runs, ro.methods);
            std::cerr << "report " << o->out << "/report.json, overlays of the frames with a false pose in "
                      << ro.overlay_dir << "/\n";
          }};
}

Command add_eval_results(CLI::App& app) {
  struct Options {
    std::string dataset, results, report, method = "results";
    bool covered_only = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* c = app.add_subcommand("eval-results", "score a BOP results CSV against the ground truth");
  c->add_option("--dataset", o->dataset, "BOP dataset directory (camera.json, models/, test/)")->required();
  c->add_option("--results", o->results, "results CSV (scene_id,im_id,obj_id,score,R,t,time)")->required();
  c->add_option("--report", o->report, "write a JSON report here");
  c->add_option("--method", o->method, "method name for the table header");
  c->add_flag("--covered-images-only", o->covered_only,
              "count only the targets of images the results mention (for one shard's file); default: every target "
              "of the dataset, a missing estimate counting as wrong, as BOP does");
  return {c, [o] {
            const pose::Dataset dataset = open_dataset(o->dataset);
            const auto estimates = pose::read_results_csv(o->results);
            pose::EvaluationScope scope;
            scope.all_targets = !o->covered_only;
            const pose::EvaluationReport report = pose::evaluate(dataset, estimates, scope);
            std::cout << pose::format_recall_table(report, o->method + " (ADD/ADI)");
            if (!o->report.empty()) pose::write_report_json(o->report, report);
          }};
}

void add_distractor_options(CLI::App* c, std::vector<std::string>& dirs, pose::CompositeParams& composite) {
  c->add_option("--distractors", dirs,
                "composite: BOP datasets whose meshes (models/) stand among the objects as background, in their own "
                "colours (another dataset's objects: real clutter is not all boxes and cylinders)");
  c->add_option("--distractor-mesh-share", composite.distractor_mesh_share,
                "composite, with --distractors: the chance that a distractor is one of their meshes rather than a "
                "primitive")
      ->check(CLI::Range(0.0, 1.0));
}

Command add_synth(CLI::App& app) {
  auto o = std::make_shared<pose::SynthParams>();
  CLI::App* c = app.add_subcommand("synth", "write a synthetic BOP dataset from a source dataset's models and camera");
  c->add_option("--dataset", o->source, "source BOP dataset")->required();
  c->add_option("--out", o->out, "output directory")->required();
  c->add_option("--kind", o->kind,
                "lmo-poses (scene 2's ground-truth poses), random, tabletop (upright on a table) or composite (the "
                "models rendered into real background frames)")
      ->check(CLI::IsMember({"lmo-poses", "random", "tabletop", "composite"}));
  c->add_option("--backgrounds", o->backgrounds, "composite: folder of real RGB-D frames with frames.json");
  c->add_option("--exclude-backgrounds", o->exclude_backgrounds,
                "composite: background sources (first folder of a frame's path) to leave out");
  c->add_option("--orientation", o->composite.orientation,
                "composite: auto, resting (poses from the mesh), upright (model z up) or any rotation")
      ->check(CLI::IsMember({"auto", "resting", "upright", "any"}));
  c->add_option("--frames", o->frames, "number of frames (0: all of scene 2 / 50)");
  c->add_option("--occlusion", o->occlusion, "random, tabletop: fraction of each object to hide");
  c->add_option("--seed", o->seed, "random seed")->required();
  c->add_option("--max-objects", o->composite.max_objects, "composite: object instances per scene, at most (1 to this)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  c->add_option("--instances-per-object", o->composite.max_instances_per_object,
                "composite: each object picked stands 1 to this many times (a dataset of many instances)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  auto distractors = std::make_shared<std::vector<std::string>>();
  add_distractor_options(c, *distractors, o->composite);
  return {c, [o, distractors] {
            o->composite.distractor_meshes = distractor_meshes(*distractors);
            const int n = pose::synthesize(*o, [](int done, int total) {
              progress_bar("synth", static_cast<std::size_t>(done), static_cast<std::size_t>(total));
            });
            std::cout << "wrote " << n << " frames to " << o->out << "\n";
          }};
}

Command add_train(CLI::App& app) {
  struct Options {
    pose::ForestParams fp;
    std::string dataset, out;
    std::vector<std::string> distractors;
  };
  auto o = std::make_shared<Options>();
  CLI::App* c = app.add_subcommand("train", "train the object-coordinate forest on synthetic scenes of the models");
  c->add_option("--dataset", o->dataset, "BOP dataset (its models and camera)")->required();
  c->add_option("--out", o->out, "forest file to write")->required();
  c->add_option("--trees", o->fp.trees, "number of trees (3 candidates per pixel need 3)");
  c->add_option("--depth", o->fp.max_depth, "maximum tree depth");
  c->add_option("--min-samples", o->fp.min_samples_leaf, "minimum training pixels per leaf");
  c->add_option("--class-levels", o->fp.class_levels, "levels from the root that split on the object class alone");
  c->add_option("--probability-offset", o->fp.probability_offset_mm,
                "with --coordinate-trees: the probability trees' largest probe offset, mm (0: --max-offset)");
  c->add_option("--probability-octaves", o->fp.probability_octaves,
                "with --coordinate-trees: each probability-tree feature reaches --probability-offset x 2^-u, u "
                "uniform in [0, this] (0: every feature up to --probability-offset), so that near probes stay as "
                "common as far ones")
      ->check(CLI::Range(0.0, 10.0));
  c->add_option("--colour-sigma", o->fp.colour_sigma,
                "colour features read the image blurred by a Gaussian of this many pixels at the training camera, in "
                "training and prediction (a frame of another focal length fx by this x fx / the training fx)");
  c->add_option("--coordinate-trees", o->fp.coordinate_trees,
                "separate trees for the coordinates (0: every tree gives probability and coordinates)");
  c->add_option("--desk-scenes", o->fp.desk_scenes,
                "with --coordinate-trees: synthetic desk scenes whose object pixels train the coordinate trees too");
  c->add_option("--hard-negatives", o->fp.hard_negatives,
                "composite: false positives per background view trained again as background (0: none)");
  c->add_option("--context-trees", o->fp.context_trees,
                "composite: auto-context trees, a second layer of probability trees that read the first one's "
                "probabilities around the pixel (0: one layer)");
  c->add_option("--context-offset", o->fp.context_offset_mm, "the auto-context features' largest probe offset, mm on the surface");
  c->add_option("--context-frames", o->fp.context_frames, "the auto-context trees' own composite scenes (0: as many as --frames)");
  c->add_option("--cells", o->fp.cells, "cells per axis of an object's bounding box in the joint label the coordinate trees split on")
      ->check(CLI::Range(1, 20));
  c->add_option("--coordinate-channels", o->fp.coordinate_channels, "what the coordinate trees' features read")
      ->check(CLI::IsMember({"both", "depth", "colour"}));
  c->add_option("--features", o->fp.features_per_node, "candidate features per node");
  c->add_option("--max-offset", o->fp.max_offset_mm,
                "largest probe offset, mm on the surface (whatever the camera: 17.5 is 10 px at 1 m for fx 572)");
  c->add_option("--frames", o->fp.train_frames, "synthetic training scenes");
  c->add_option("--scenes", o->fp.scene_kind,
                "kind of training scene: composite (the models rendered into real background frames, the default), "
                "tabletop (upright on a synthetic desk) or random (any rotation over a plane)")
      ->check(CLI::IsMember({"composite", "tabletop", "random"}));
  c->add_option("--backgrounds", o->fp.backgrounds,
                "composite: folder of real RGB-D frames that show none of the objects, with frames.json");
  c->add_option("--exclude-backgrounds", o->fp.exclude_backgrounds, "composite: background sources to leave out");
  c->add_option("--orientation", o->fp.composite.orientation,
                "composite: how objects stand: auto (upright when the dataset's dataset_info.md gives views from "
                "above, else resting), resting (resting poses computed from the mesh), upright (the model's z axis "
                "up) or any rotation")
      ->check(CLI::IsMember({"auto", "resting", "upright", "any"}));
  c->add_option("--distance-min", o->fp.composite.min_distance_mm, "composite: nearest object distance, mm");
  c->add_option("--distance-max", o->fp.composite.max_distance_mm, "composite: farthest object distance, mm");
  c->add_option("--random-rotations", o->fp.composite.random_rotation_share,
                "composite: share of objects at a uniformly random rotation instead of standing")
      ->check(CLI::Range(0.0, 1.0));
  c->add_option("--walls", o->fp.composite.wall_share,
                "composite: chance that a surface facing neither up nor at the camera is stood on")
      ->check(CLI::Range(0.0, 1.0));
  c->add_option("--channels", o->fp.channels,
                "what the features read: auto (depth only when no mesh has vertex colour, else both), both, depth "
                "or colour")
      ->check(CLI::IsMember({"auto", "both", "depth", "colour"}));
  c->add_option("--pixels", o->fp.pixels_per_instance, "training pixels per object instance and tree");
  c->add_option("--coordinate-pixels", o->fp.coordinate_pixels_per_instance,
                "object pixels per instance and coordinate tree (0: as --pixels)")
      ->check(CLI::Range(0, 1000000));
  c->add_option("--background-pixels", o->fp.background_pixels, "background training pixels per scene and tree");
  c->add_option("--symmetries", o->fp.canonical_symmetries,
                "objects with symmetries in models_info.json learn the coordinates of one canonical copy of each "
                "training pose (true) or the coordinates as rendered (false, the default)");
  c->add_option("--shape-symmetries", o->fp.canonical_shapes,
                "objects without symmetries in models_info.json whose shapes have some (a box's half turns) learn the "
                "coordinates of one canonical copy of each training pose under them (true, the default) or as rendered "
                "(false)");
  add_distractor_options(c, o->distractors, o->fp.composite);
  c->add_option("--seed", o->fp.seed, "random seed");
  c->add_option("--threads", o->fp.threads, "threads (0: all cores)");
  return {c, [o] {
            o->fp.composite.distractor_meshes = distractor_meshes(o->distractors);
            train_command(o->dataset, o->fp, o->out);
          }};
}

Command add_predict(CLI::App& app) {
  auto o = std::make_shared<PredictOptions>();
  CLI::App* c = app.add_subcommand("predict", "run the forest on a dataset's test images: quality table, .pred files");
  c->add_option("--dataset", o->dataset, "BOP dataset")->required();
  c->add_option("--forest", o->forest, "forest file")->required();
  c->add_option("--out", o->out, "write <scene>_<image>_<object>.pred files here");
  c->add_option("--threads", o->threads, "threads (0: all cores)");
  c->add_option("--oracle-patch", o->oracle_patch,
                "also lay out the oracle's inliers in patches of this many pixels, at the forest's own share (< 5 mm) "
                "in each object and frame, and print their layout beside the forest's")
      ->check(CLI::PositiveNumber);
  c->add_option("--render-truth", o->render_truth,
                "replace the annotated objects' visible pixels by their rendering at the true pose before predicting: "
                "depth, depth-sensor (the rendered depth through the Kinect v1 sensor model), colour (the meshes' "
                "vertex colours) or both; what the table gains shows what the real depth or colour costs")
      ->check(CLI::IsMember({"none", "depth", "depth-sensor", "colour", "both"}));
  add_consensus_option(c, o->consensus_mm);
  return {c, [o] { predict_command(*o); }};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"pose_app: 6D object pose estimation with global hypothesis generation (Michel et al. 2017)"};
  app.require_subcommand(1);
  const std::vector<Command> commands = {add_estimate(app), add_eval(app),  add_absent(app), add_eval_results(app),
                                         add_synth(app),    add_train(app), add_predict(app)};
  CLI11_PARSE(app, argc, argv);
  try {
    for (const Command& command : commands)
      if (*command.app) command.run();
  } catch (const std::exception& e) {
    std::cerr << "pose_app: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
