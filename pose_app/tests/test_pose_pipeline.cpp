// The pose pipeline on synthetic LM-O frames: predictors (oracle, prediction files), the CRF pipeline of Michel et
// al. 2017, the RANSAC baseline, "no pose" cases, sharding, and the estimate / eval commands.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>


#include "pose/bop.hpp"
#include "pose/colour_match.hpp"
#include "pose/crf.hpp"
#include "pose/error.hpp"
#include "pose/experiment.hpp"
#include "pose/forest.hpp"
#include "pose/frame.hpp"
#include "pose/inlier_growth.hpp"
#include "pose/mesh.hpp"
#include "pose/metrics.hpp"
#include "pose/predictor.hpp"
#include "pose/ransac.hpp"
#include "pose/render.hpp"
#include "pose/synth.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace pose;
using pose::test::kLmo;
using pose::test::process_dir;
using pose::test::run;
using pose::test::scaled_camera;

namespace {

/// Two synthetic frames of LM-O scene 2 (frames 3 and 8), made once per test process.
const Dataset& synthetic() {
  static const Dataset d = [] {
    const fs::path dir = process_dir() / "synth";
    SynthParams p;
    p.source = kLmo;
    p.out = dir.string();
    p.frames = 2;
    p.seed = 11;
    synthesize(p);
    return load_dataset(dir.string());
  }();
  return d;
}

const Scene& synthetic_scene() {
  static const Scene s = load_scene(synthetic(), 2);
  return s;
}

/// Stage three as the synthetic frames need it: their plane runs 50 mm behind the objects' centres (synth's
/// lmo-poses kind), through the larger objects, so part of every outline lies inside it and the outline check,
/// made for objects standing in front of what is behind them, is off.
StageThreeParams for_synthetic_frames() {
  StageThreeParams p;
  p.score.min_outline_support = 0;
  return p;
}


bool correct(const Dataset& d, const Scene& s, int im, int obj, const Pose& estimate, const ObjectModel& m) {
  for (const GtInstance& g : s.frames.at(im).gt)
    if (g.obj_id == obj) {
      const double err = d.models.at(obj).symmetric ? adi_error(estimate, g.pose, m.surface.points()) : add_error(estimate, g.pose, m.surface.points());
      return err < 0.1 * d.models.at(obj).diameter;
    }
  return false;
}

/// The oracle at an inlier ratio, its other parameters the defaults.
OraclePredictor oracle_at(double inlier_ratio) {
  OracleParams op;
  op.inlier_ratio = inlier_ratio;
  return OraclePredictor(synthetic(), op);
}

const Pose& true_pose(const Scene& s, int im, int obj) {
  for (const GtInstance& g : s.frames.at(im).gt)
    if (g.obj_id == obj) return g.pose;
  throw std::runtime_error("no ground truth for object " + std::to_string(obj));
}

std::string temp_path(const std::string& name) { return (process_dir() / name).string(); }

/// What a parameter setter (set_crf_param, set_ransac_param) says of a setting: its message, or "accepted".
template <class Params>
std::string rejection(void (*set)(Params&, const std::string&), Params& p, const std::string& setting) {
  try {
    set(p, setting);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "accepted";
}

}  // namespace

TEST(PredictionFile, RoundTripsAndRejectsMalformedFiles) {
  ObjectPrediction p;
  p.obj_id = 5;
  p.probability.width = p.coordinates.width = 7;
  p.probability.height = p.coordinates.height = 5;
  for (int i = 0; i < 35; ++i) {
    p.probability.pixels.push_back(static_cast<float>(i) / 35.0f);
    Candidates c;
    for (int k = 0; k < kCandidates; ++k) c[static_cast<std::size_t>(k)] = Eigen::Vector3f(i, k, -i * 0.5f);
    if (i == 3) c[1] = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
    p.coordinates.pixels.push_back(c);
  }
  const std::string path = temp_path("pose_app_test.pred");
  write_prediction_file(path, p);
  const ObjectPrediction q = read_prediction_file(path, 5);
  ASSERT_EQ(q.probability.width, 7);
  ASSERT_EQ(q.probability.height, 5);
  EXPECT_EQ(q.probability.pixels, p.probability.pixels);
  for (int i = 0; i < 35; ++i)
    for (int k = 0; k < kCandidates; ++k) {
      const auto& a = p.coordinates.pixels[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)];
      const auto& b = q.coordinates.pixels[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)];
      if (i == 3 && k == 1)
        EXPECT_FALSE(b.allFinite());
      else
        EXPECT_EQ(a, b);
    }

  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  auto rejects = [&](const std::string& content, const std::string& what) {
    const std::string bad = temp_path("pose_app_test_bad.pred");
    std::ofstream(bad, std::ios::binary) << content;
    test::expect_rejected([&] { read_prediction_file(bad, 5); }, bad, what);
  };
  rejects("", "no POSEPRED header");
  rejects("PNG\x89 not ours at all", "no POSEPRED header");
  rejects(bytes.substr(0, bytes.size() - 1), "truncated");
  rejects(bytes + "x", "bytes");
  std::string v = bytes;
  v[8] = 2;
  rejects(v, "version 2");
  std::string c = bytes;
  c[20] = 4;
  rejects(c, "3 candidates");
  std::string big = bytes;
  big[12] = '\xff';
  big[13] = '\xff';
  rejects(big, "implausible image size");
  std::string prob = bytes;
  const float two = 2.0f;
  std::memcpy(&prob[24 + 4 * 6], &two, 4);
  rejects(prob, "outside [0, 1]");
  EXPECT_THROW(read_prediction_file(temp_path("pose_app_no_such.pred"), 5), DataError);
}

TEST(Oracle, PlacesTheRequestedShareOfInliersInCoherentPatches) {
  const Dataset& d = synthetic();
  const Frame f = load_frame(d, synthetic_scene(), 3);
  for (double ratio : {0.02, 0.1, 0.5}) {
    OraclePredictor oracle = oracle_at(ratio);
    for (int obj : {5, 9}) {
      const auto truth = oracle.truth(f, obj);
      const ObjectPrediction p = oracle.predict(f, {obj})[0];
      std::size_t visible = 0, inliers = 0, coherent = 0;
      std::vector<std::uint8_t> is_inlier(truth.mask.pixels.size(), 0);
      double p_on = 0, p_off = 0;
      std::size_t off = 0;
      for (std::size_t i = 0; i < truth.mask.pixels.size(); ++i) {
        if (f.depth.pixels[i] == 0) {
          EXPECT_EQ(p.probability.pixels[i], 0.0f);
          continue;
        }
        if (!truth.mask.pixels[i]) {
          p_off += p.probability.pixels[i];
          ++off;
          continue;
        }
        ++visible;
        p_on += p.probability.pixels[i];
        for (const auto& c : p.coordinates.pixels[i])
          if ((c - truth.coordinates.pixels[i]).norm() <= 5.0f) {
            is_inlier[i] = 1;
            ++inliers;
            break;
          }
      }
      ASSERT_GT(visible, 1000u);
      const double share = static_cast<double>(inliers) / static_cast<double>(visible);
      EXPECT_NEAR(share, ratio, 1e-3) << "object " << obj;  // no wrong candidate lands within 5 mm (OracleParams)
      EXPECT_NEAR(p_on / static_cast<double>(visible), 0.7, 0.03);
      EXPECT_NEAR(p_off / static_cast<double>(off), 0.108, 0.01);  // N(0.1, 0.1) clipped at 0 has mean 0.108
      // Patches: an inlier's 4-neighbours are mostly inliers (at ratio r, scattered inliers would give ~4r).
      for (int y = 1; y + 1 < f.depth.height; ++y)
        for (int x = 1; x + 1 < f.depth.width; ++x) {
          const std::size_t i = static_cast<std::size_t>(y) * f.depth.width + x;
          if (!is_inlier[i]) continue;
          coherent += is_inlier[i - 1] + is_inlier[i + 1] + is_inlier[i - f.depth.width] + is_inlier[i + f.depth.width];
        }
      EXPECT_GT(static_cast<double>(coherent) / static_cast<double>(inliers), 1.5) << "ratio " << ratio;
      EXPECT_EQ(prediction_quality(p, truth.mask, truth.coordinates).with_true, inliers);
    }
    // Deterministic for the seed.
    const ObjectPrediction a = oracle.predict(f, {8})[0], b = oracle_at(ratio).predict(f, {8})[0];
    EXPECT_EQ(a.probability.pixels, b.probability.pixels);
  }
  // Each disc holds the patch's pixels, no more: with one pixel per patch the inliers are scattered (a few touch).
  OracleParams single;
  single.inlier_ratio = 0.02;
  single.patch_pixels = 1;
  OraclePredictor scattered(d, single);
  for (int obj : {5, 9}) {
    const auto truth = scattered.truth(f, obj);
    const PredictionQuality q = prediction_quality(scattered.predict(f, {obj})[0], truth.mask, truth.coordinates);
    EXPECT_NEAR(q.true_ratio(), 0.02, 1e-3);
    EXPECT_LT(q.patch_pixels(), 1.5) << "object " << obj;
  }
  EXPECT_THROW(OraclePredictor(d, OracleParams{1.5, 32, 1.5, 1}), DataError);
}

TEST(Oracle, WrongCandidatesStayOutOfTheirBoundSoTheInlierShareIsExact) {
  const Dataset& d = synthetic();
  const Frame f = load_frame(d, synthetic_scene(), 3);
  for (int obj : {6, 9}) {  // the cat and the duck, small: many chance near-inliers
    // Bounds 0 (uniform on the whole surface), 5 (the default) and 20 (the variant without chance near-inliers).
    const double bounds[3] = {0.0, 5.0, 20.0};
    std::size_t with_true[3] = {0, 0, 0}, near_by_chance[3] = {0, 0, 0}, visible = 0;
    for (int b = 0; b < 3; ++b) {
      OracleParams op;
      op.inlier_ratio = 0.02;
      op.min_wrong_mm = bounds[b];
      OraclePredictor oracle(d, op);
      const auto truth = oracle.truth(f, obj);
      const ObjectPrediction p = oracle.predict(f, {obj})[0];
      visible = 0;
      for (std::size_t i = 0; i < truth.mask.pixels.size(); ++i) {
        if (!truth.mask.pixels[i] || f.depth.pixels[i] == 0) continue;
        ++visible;
        std::size_t within5 = 0, within20 = 0;
        for (const auto& c : p.coordinates.pixels[i]) {
          const float e = (c - truth.coordinates.pixels[i]).norm();
          within5 += e <= 5.0f;
          within20 += e <= 20.0f;
        }
        with_true[b] += within5 > 0;
        // Candidates within 20 mm beyond one planted one.
        near_by_chance[b] += within20 - std::min<std::size_t>(within5, 1);
        if (b > 0) {
          EXPECT_LE(within5, 1u) << obj;  // with a bound, only the planted candidate is within 5 mm
        }
      }
    }
    ASSERT_GT(visible, 500u) << obj;
    const auto share = [&](int b) { return static_cast<double>(with_true[b]) / static_cast<double>(visible); };
    EXPECT_NEAR(share(1), 0.02, 1e-3) << obj;  // the default: exactly the requested share
    EXPECT_EQ(with_true[2], with_true[1]) << obj;  // the same planted patches
    EXPECT_GT(with_true[0], with_true[1]) << obj;  // without a bound, chance adds inliers (about 0.7 to 1 % here)
    EXPECT_EQ(near_by_chance[2], 0u) << obj;  // nothing within 20 mm but the planted candidate
    EXPECT_GT(near_by_chance[1], 20u) << obj;  // the default still has chance candidates between 5 and 20 mm
  }
}

TEST(Crf, FindsThePosesOfMostObjectsAtTenPercentInliersAndReportsItsStages) {
  const Dataset& d = synthetic();
  const Scene& s = synthetic_scene();
  std::size_t found = 0, right = 0;
  for (int im : {3, 8}) {
    const Frame f = load_frame(d, s, im);
    OraclePredictor oracle = oracle_at(0.1);
    CrfParams params;
    params.stage_three = for_synthetic_frames();
    for (int obj : {1, 5, 6, 8, 9, 10, 11, 12}) {
      const ObjectModel m = load_object_model(d, obj);
      const PoseEstimate e = estimate_crf(f, oracle.predict(f, {obj})[0], m, params);
      EXPECT_EQ(e.obj_id, obj);
      EXPECT_GT(e.graph_nodes, 0u);
      EXPECT_LE(e.stage_one_inliers, e.graph_nodes);
      EXPECT_LE(e.trws_lower_bound, e.trws_energy + 1e-3 * std::abs(e.trws_energy));
      EXPECT_GE(e.times.stage_one_s, 0.0);
      if (e.components > 0) {
        EXPECT_EQ(e.submodels, e.components);  // one candidate submodel per kept component
      }
      if (e.pose) {
        ++found;
        EXPECT_TRUE(e.reason.empty());
        EXPECT_GE(e.pixels.size(), 3u);
        EXPECT_GE(e.hypotheses, 1u);
        right += correct(d, s, im, obj, *e.pose, m);
      } else {
        EXPECT_FALSE(e.reason.empty());
      }
    }
  }
  // 16 targets; frame 3 alone gives 6 of 8 correct at this ratio (ape, 20 % visible, and cat fail).
  EXPECT_GE(right, 11u);
  EXPECT_LE(found - right, 2u);  // few wrong poses: a pose is either right or not given
}

namespace {

/// Each pixel repeated 2 x 2.
template <class Pixel>
Image<Pixel> doubled(const Image<Pixel>& im) {
  Image<Pixel> out = filled_image(2 * im.width, 2 * im.height, Pixel{});
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) out.at(x, y) = im.at(x / 2, y / 2);
  return out;
}

/// The frame as a camera of twice the focal length and resolution sees it, each pixel repeated 2 x 2: the even
/// pixels back-project exactly where the original ones do (the principal point doubled, not shifted).
Frame doubled(const Frame& f) {
  Frame g = f;
  g.camera = scaled_camera(f.camera, 2);
  g.depth = doubled(f.depth);
  g.rgb = doubled(f.rgb);
  derive_geometry(g);
  return g;
}

}  // namespace

// The node pitch in pixels follows node_pitch_mm x fx / z: on these frames (fx 572, objects about a metre away) 3.5
// mm is the paper's 2 pixels and 7 mm about 4, with fewer nodes; twice the focal length at 3.5 mm
// is the pitch of 7 mm. On the frame seen by a camera of twice the focal length and resolution, 3.5 mm gives 4
// pixels and stage one the same graph and inliers as the paper's 2 pixels on the original frame, and the CRF the
// same right poses (stage three reads every pixel, so its scores may differ a little).
TEST(Crf, NodePitchFollowsTheFocalLengthAndTheDistance) {
  const Dataset& d = synthetic();
  const Scene& s = synthetic_scene();
  const Frame f = load_frame(d, s, 3);
  Frame zoomed = f;
  zoomed.camera.fx *= 2;
  const Frame big = doubled(f);
  OraclePredictor oracle = oracle_at(0.1);
  std::size_t right = 0, right_near = 0, right_big = 0;
  for (int obj : {1, 5, 6, 8, 9, 10, 11, 12}) {
    const ObjectModel m = load_object_model(d, obj);
    ObjectPrediction pred = oracle.predict(f, {obj})[0];
    CrfParams paper, metric, coarse;
    paper.stage_three = metric.stage_three = coarse.stage_three = for_synthetic_frames();
    metric.node_pitch_mm = 3.5f;
    coarse.node_pitch_mm = 7.0f;
    const PoseEstimate a = estimate_crf(f, pred, m, paper);
    EXPECT_EQ(a.node_pitch, 2) << obj;
    right += a.pose && correct(d, s, 3, obj, *a.pose, m);
    if (obj != 1 && obj != 8 && obj != 12) continue;
    // Ape, driller, holepuncher: 1.1, 1.0 and 1.0 m away, where 3.5 mm are 2 pixels of this camera.
    const PoseEstimate b = estimate_crf(f, pred, m, metric);
    const PoseEstimate c = estimate_crf(f, pred, m, coarse);
    const PoseEstimate z = estimate_crf(zoomed, pred, m, metric);
    EXPECT_EQ(b.node_pitch, 2) << obj;
    EXPECT_EQ(b.graph_nodes, a.graph_nodes) << obj;
    EXPECT_EQ(b.stage_one_inliers, a.stage_one_inliers) << obj;
    EXPECT_NEAR(c.node_pitch, 7.0 * f.camera.fx / true_pose(s, 3, obj).t.z(), 1.0) << obj;
    EXPECT_EQ(z.node_pitch, c.node_pitch) << obj;
    EXPECT_LT(c.graph_nodes, a.graph_nodes) << obj;  // (a's are capped at max_graph_nodes)
    // The frame at twice the resolution: twice the pitch in pixels, the same nodes.
    pred.probability = doubled(pred.probability);
    pred.coordinates = doubled(pred.coordinates);
    const PoseEstimate e = estimate_crf(big, pred, m, metric);
    EXPECT_EQ(e.node_pitch, 4) << obj;
    EXPECT_EQ(e.graph_nodes, a.graph_nodes) << obj;
    EXPECT_EQ(e.stage_one_inliers, a.stage_one_inliers) << obj;
    right_near += a.pose && correct(d, s, 3, obj, *a.pose, m);
    right_big += e.pose && correct(d, s, 3, obj, *e.pose, m);
  }
  EXPECT_GE(right, 6u);
  EXPECT_GE(right_big + 1, right_near);
}

TEST(Crf, StageOneKernelGivesWhatTheCachedTablesGive) {
  // Stage one's messages from StageOnePairwise::min_convolve (the default) and from its tables, precomputed: the
  // same TRW-S run, so the same bound, energy and result.
  const Dataset& d = synthetic();
  const Frame f = load_frame(d, synthetic_scene(), 3);
  OraclePredictor oracle = oracle_at(0.1);
  for (int obj : {1, 8, 12}) {
    const ObjectModel m = load_object_model(d, obj);
    const ObjectPrediction pred = oracle.predict(f, {obj})[0];
    CrfParams fused, cached;
    fused.table_cache_bytes = 0;
    cached.table_cache_bytes = std::size_t{1} << 30;
    const PoseEstimate a = estimate_crf(f, pred, m, fused);
    const PoseEstimate b = estimate_crf(f, pred, m, cached);
    ASSERT_GT(a.graph_nodes, 0u) << obj;
    EXPECT_NEAR(a.trws_lower_bound, b.trws_lower_bound, 1e-4 * (1 + std::abs(b.trws_lower_bound))) << obj;
    EXPECT_NEAR(a.trws_energy, b.trws_energy, 1e-4 * (1 + std::abs(b.trws_energy))) << obj;
    EXPECT_EQ(a.stage_one_inliers, b.stage_one_inliers) << obj;
    EXPECT_EQ(a.pose.has_value(), b.pose.has_value()) << obj;
  }
}

TEST(Crf, NoPoseWhenTheObjectIsAbsentOrHasNoDepth) {
  const Dataset& d = synthetic();
  Frame f = load_frame(d, synthetic_scene(), 3);
  const ObjectModel m = load_object_model(d, 8);
  OraclePredictor oracle(d, OracleParams{});
  // The object is absent: an image id without ground truth, so the oracle's prediction has no object in it.
  Frame absent = f;
  absent.im_id = 999999;
  std::size_t none = 0;
  for (unsigned seed = 1; seed <= 4; ++seed) {
    OraclePredictor o(d, OracleParams{0.1, 32, 1.5, seed});
    for (int obj : {5, 8, 12}) {
      const ObjectModel mo = load_object_model(d, obj);
      const auto pred = o.predict(absent, {obj})[0];
      const PoseEstimate c = estimate_crf(absent, pred, mo);
      const PoseEstimate r = estimate_ransac(absent, pred, mo);
      EXPECT_FALSE(c.pose) << "CRF invented object " << obj << " (seed " << seed << ")";
      EXPECT_FALSE(r.pose) << "RANSAC invented object " << obj << " (seed " << seed << ")";
      none += !c.pose && !c.reason.empty();
    }
  }
  EXPECT_EQ(none, 12u);
  // No depth at all.
  Frame dark = f;
  std::fill(dark.depth.pixels.begin(), dark.depth.pixels.end(), 0);
  dark.points.pixels.assign(dark.points.pixels.size(), Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  const auto pred = oracle.predict(dark, {8})[0];
  const PoseEstimate c = estimate_crf(dark, pred, m);
  EXPECT_FALSE(c.pose);
  EXPECT_NE(c.reason.find("depth"), std::string::npos) << c.reason;
  const PoseEstimate r = estimate_ransac(dark, pred, m);
  EXPECT_FALSE(r.pose);
  EXPECT_NE(r.reason.find("depth"), std::string::npos) << r.reason;
}

// The chance table: a frame of one colour explains that colour fully and a distant one not at all, so near agreement
// with the frame's colour is little evidence; a colour the frame lacks, matched, is full evidence.
ColourChance none_of(const Rgb& c) {  // a frame in the opposite colour
  return ColourChance(filled_image(64, 48, Rgb{static_cast<std::uint8_t>(255 - c.r), static_cast<std::uint8_t>(0),
                                               static_cast<std::uint8_t>(255 - c.b)}), ColourMatchParams{});
}

TEST(ColourMatch, AgreementCountsOnlyBeyondWhatTheFrameGivesByChance) {
  const ColourMatchParams params;
  const Rgb grey{128, 128, 128}, red{200, 30, 30};
  const ColourChance grey_frame(filled_image(64, 48, grey), params);
  EXPECT_NEAR(grey_frame.at(chromaticity(grey, 20)), 1.0, 0.02);
  EXPECT_LT(grey_frame.at(chromaticity(red, 20)), 1e-3);
  EXPECT_NEAR(colour_evidence(red, red, grey_frame, params), 1.0, 1e-3);
  EXPECT_LT(colour_evidence(Rgb{132, 126, 124}, grey, grey_frame, params), 0.05);  // grey on grey, sensor noise
  EXPECT_GT(colour_evidence(Rgb{132, 126, 124}, grey, none_of(grey), params), 0.9);   // the same where grey is rare
  EXPECT_LT(colour_evidence(red, grey, grey_frame, params), 1e-3);
  const ColourChance none;  // no frame statistics: every agreement counts
  EXPECT_NEAR(colour_evidence(grey, grey, none, params), 1.0, 1e-6);
  // A change of brightness matters little, one of hue a lot.
  EXPECT_GT(colour_evidence(Rgb{160, 24, 24}, red, grey_frame, params), 0.8);
  EXPECT_LT(colour_evidence(Rgb{30, 200, 30}, red, grey_frame, params), 1e-3);
}

// With colour, the true pose scores more where the image shows the model's colours than where it shows a flat
// grey, and with color_weight 0 the colour image is not looked at.
TEST(ColourMatch, TheTruePoseScoresHigherWhereTheColoursAgree) {
  const Dataset& d = synthetic();
  const Frame f = load_frame(d, synthetic_scene(), 3);
  Frame grey = f;
  grey.rgb = filled_image(f.rgb.width, f.rgb.height, Rgb{128, 128, 128});
  OraclePredictor oracle(d, OracleParams{});
  for (int obj : {8, 9}) {  // driller, duck: coloured meshes
    const ObjectModel m = load_object_model(d, obj);
    ASSERT_FALSE(m.face_colours.empty());
    const auto pred = oracle.predict(f, {obj})[0];
    Pose truth;
    for (const GtInstance& g : synthetic_scene().frames.at(3).gt)
      if (g.obj_id == obj) truth = g.pose;
    ScoreParams p;
    p.color_weight = 0;
    EXPECT_EQ(score_pose(f, pred, m, truth, p).evidence, score_pose(grey, pred, m, truth, p).evidence);
    p.color_weight = 0.5;
    const ColourChance chance = colour_chance_for(f, m, p), grey_chance = colour_chance_for(grey, m, p);
    const double right = score_pose(f, pred, m, truth, p, nullptr, &chance).score();
    const double wrong = score_pose(grey, pred, m, truth, p, nullptr, &grey_chance).score();
    EXPECT_GT(right, wrong + 0.2) << "object " << obj;
  }
}

// With the normal check, the true pose keeps most of its score where the frame's normals are the depth's own, and
// loses it where they are turned by 60 degrees (as a surface facing otherwise would be); off, normals are not read.
TEST(Score, TheNormalCheckKeepsTheTruePoseAndRejectsASurfaceFacingOtherwise) {
  const Dataset& d = synthetic();
  const Frame f = load_frame(d, synthetic_scene(), 3);
  ASSERT_EQ(f.normals.pixels.size(), f.points.pixels.size());
  Frame turned = f;
  const Eigen::Matrix3f turn = Eigen::AngleAxisf(60.0f * 3.14159265f / 180.0f, Eigen::Vector3f::UnitX()).toRotationMatrix();
  for (Eigen::Vector3f& n : turned.normals.pixels) n = turn * n;
  OraclePredictor oracle(d, OracleParams{});
  // Can, driller, duck: most of their agreeing pixels have a normal (of the ape's few pixels, most lie within 3
  // pixels of a depth edge or hole, where there is none and the check passes them).
  for (int obj : {5, 8, 9}) {
    const ObjectModel m = load_object_model(d, obj);
    ASSERT_EQ(m.face_normals.size(), m.mesh.faces.size());
    const auto pred = oracle.predict(f, {obj})[0];
    const Pose& truth = true_pose(synthetic_scene(), 3, obj);
    ScoreParams p;
    p.normal_tolerance_deg = 0;
    const double plain = score_pose(f, pred, m, truth, p).score();
    EXPECT_EQ(plain, score_pose(turned, pred, m, truth, p).score()) << "object " << obj;
    p.normal_tolerance_deg = 30;
    const double checked = score_pose(f, pred, m, truth, p).score();
    const double against = score_pose(turned, pred, m, truth, p).score();
    EXPECT_GT(checked, 0.8 * plain) << "object " << obj;
    EXPECT_LT(checked, plain + 1e-9) << "object " << obj;
    EXPECT_LT(against, 0.5 * plain) << "object " << obj;
  }
}

/// A frame of the object alone at `pose`, seen in front of a wall 300 mm behind it; with band > 0, the wall is
/// brought to the object's depth for `band` pixels around its silhouette (each such pixel takes the depth of the
/// silhouette beside it), as if the object were pressed into a surface, its outline no longer a depth edge.
Frame object_before_a_wall(const Frame& like, const ObjectModel& m, const Pose& pose, int band) {
  RenderOptions opt;
  opt.coordinates = false;
  opt.color = false;
  const Rendering r = render(m.mesh, pose, like.camera, opt);
  Image<float> depth = r.depth;
  Image<std::uint8_t> filled = r.mask;
  for (int pass = 0; pass < band; ++pass) {
    const Image<std::uint8_t> before = filled;
    const Image<float> was = depth;
    for (int y = 1; y + 1 < like.camera.height; ++y)
      for (int x = 1; x + 1 < like.camera.width; ++x) {
        if (before.at(x, y)) continue;
        for (const auto& [nx, ny] : {std::pair{x - 1, y}, {x + 1, y}, {x, y - 1}, {x, y + 1}})
          if (before.at(nx, ny)) {
            depth.at(x, y) = was.at(nx, ny);
            filled.at(x, y) = 1;
            break;
          }
      }
  }
  const float wall = *std::max_element(r.depth.pixels.begin(), r.depth.pixels.end()) + 300.0f;
  Frame out = like;
  for (std::size_t i = 0; i < depth.pixels.size(); ++i)
    out.depth.pixels[i] = static_cast<std::uint16_t>(std::lround((filled.pixels[i] ? depth.pixels[i] : wall) / like.camera.depth_scale));
  derive_geometry(out);
  return out;
}

// The outline check: an object in front of a wall has its outline on depth edges and is accepted; where a surface
// continues the object's depth beyond its outline the outline lies inside that surface and the pose is not
// accepted, unless the check is off.
TEST(Score, TheOutlineCheckTellsAnObjectInFrontFromOnePressedIntoASurface) {
  const Dataset& d = synthetic();
  const Frame f = load_frame(d, synthetic_scene(), 3);
  OraclePredictor oracle(d, OracleParams{});
  for (int obj : {5, 8, 9}) {
    const ObjectModel m = load_object_model(d, obj);
    const auto pred = oracle.predict(f, {obj})[0];
    const Pose& truth = true_pose(synthetic_scene(), 3, obj);
    ScoreParams p;
    p.min_score = 0;
    const PoseScore in_front = score_pose(object_before_a_wall(f, m, truth, 0), pred, m, truth, p);
    EXPECT_GT(in_front.outline_known, p.min_outline_pixels) << "object " << obj;
    EXPECT_GT(in_front.outline_support(), 0.99) << "object " << obj;
    EXPECT_TRUE(in_front.accepted(p)) << "object " << obj;
    const PoseScore pressed = score_pose(object_before_a_wall(f, m, truth, 5), pred, m, truth, p);
    EXPECT_GT(pressed.outline_known, p.min_outline_pixels) << "object " << obj;
    EXPECT_LT(pressed.outline_support(), 0.05) << "object " << obj;
    EXPECT_FALSE(pressed.accepted(p)) << "object " << obj;
    p.min_outline_support = 0;  // off
    EXPECT_TRUE(pressed.accepted(p)) << "object " << obj;
  }
}

TEST(Crf, StageOneKeepsAtMostMaxGraphNodesOfTheMostProbableNodes) {
  const Dataset& d = synthetic();
  const Frame f = load_frame(d, synthetic_scene(), 3);
  const ObjectModel m = load_object_model(d, 9);
  ObjectPrediction p = OraclePredictor(d, OracleParams{}).predict(f, {9})[0];
  // A predictor that sees the object everywhere: p = 0.6 on every pixel with depth, 0.9 on a 40 x 40 square.
  for (int y = 0; y < f.depth.height; ++y)
    for (int x = 0; x < f.depth.width; ++x)
      if (f.depth.at(x, y) != 0) p.probability.at(x, y) = (x >= 300 && x < 340 && y >= 200 && y < 240) ? 0.9f : 0.6f;
  CrfParams prm;
  prm.max_graph_nodes = 1000;
  prm.trws_iterations = 2;
  const PoseEstimate capped = estimate_crf(f, p, m, prm);
  EXPECT_EQ(capped.graph_nodes, 1000u);
  prm.max_graph_nodes = 300;  // fewer than the square's 400 nodes: only square nodes remain, in one blob
  const PoseEstimate square = estimate_crf(f, p, m, prm);
  EXPECT_EQ(square.graph_nodes, 300u);
  prm.max_graph_nodes = 0;
  prm.trws_iterations = 1;
  const PoseEstimate all = estimate_crf(f, p, m, prm);
  EXPECT_GT(all.graph_nodes, 20000u);
}

TEST(Crf, ParametersSetByNameAndBadSettingsRejectedWithTheirName) {
  CrfParams p;
  set_crf_param(p, "gamma=0.006");
  set_crf_param(p, "normalise_pairwise=false");
  set_crf_param(p, "max_graph_nodes=0");
  set_crf_param(p, "ring_take=80");
  set_crf_param(p, "grow_inliers=false");
  set_crf_param(p, "growth_inlier_mm=8");
  EXPECT_FALSE(p.grow_inliers);
  EXPECT_DOUBLE_EQ(p.growth.inlier_mm, 8.0);
  EXPECT_FLOAT_EQ(p.gamma, 0.006f);
  EXPECT_FALSE(p.normalise_pairwise);
  EXPECT_EQ(p.max_graph_nodes, 0u);
  EXPECT_EQ(p.ring_take, 80u);
  const auto message = [&](const std::string& s) { return rejection(set_crf_param, p, s); };
  EXPECT_NE(message("gama=1").find("gama"), std::string::npos);
  EXPECT_NE(message("gamma=-1").find("gamma"), std::string::npos);
  EXPECT_NE(message("gamma=1x").find("gamma"), std::string::npos);
  EXPECT_NE(message("gamma=nan").find("gamma"), std::string::npos);
  EXPECT_NE(message("max_graph_nodes=-5").find("max_graph_nodes"), std::string::npos);
  EXPECT_NE(message("normalise_pairwise=maybe").find("normalise_pairwise"), std::string::npos);
  EXPECT_NE(message("gamma").find("NAME=VALUE"), std::string::npos);
  EXPECT_NE(message("ring_skip=90").find("ring_take"), std::string::npos);
  EXPECT_NE(message("growth_rounds=-2").find("growth_rounds"), std::string::npos);
  EXPECT_FLOAT_EQ(p.gamma, 0.006f);  // a rejected setting leaves the parameters as they were
  EXPECT_EQ(p.ring_skip, 8u);
}

TEST(InlierGrowth, PoolSampleAndInliersAreWhatTheyClaim) {
  const Dataset& d = synthetic();
  const Frame f = load_frame(d, synthetic_scene(), 3);
  const ObjectPrediction pred = oracle_at(0.5).predict(f, {8})[0];
  const float min_p = 0.5f;
  const CandidatePool pool(f, pred, min_p);
  std::size_t expected = 0;
  for (int y = 0; y < f.depth.height; ++y)
    for (int x = 0; x < f.depth.width; ++x) {
      const bool in = std::isfinite(f.points.at(x, y).z()) && pred.probability.at(x, y) >= min_p &&
                      pred.probability.at(x, y) > 0 && pred.coordinates.at(x, y)[0].allFinite();
      const int k = pool.index_at(x, y);
      ASSERT_EQ(in, k >= 0) << x << "," << y;
      if (!in) continue;
      ++expected;
      EXPECT_EQ(pool[static_cast<std::size_t>(k)].x, x);
      EXPECT_EQ(pool[static_cast<std::size_t>(k)].y, y);
      EXPECT_DOUBLE_EQ(pool.weights()[static_cast<std::size_t>(k)], pred.probability.at(x, y));
    }
  EXPECT_EQ(pool.size(), expected);
  EXPECT_GT(expected, 500u);
  EXPECT_EQ(pool.index_at(-1, 0), -1);
  EXPECT_EQ(pool.index_at(f.depth.width, 0), -1);

  // The sample follows the weights: the mean p_c of a p_c-weighted draw is E[p^2] / E[p], not E[p].
  std::mt19937 rng(5);
  std::discrete_distribution<std::size_t> draw(pool.weights().begin(), pool.weights().end());
  const std::vector<std::size_t> sample = draw_sample(draw, 4000, rng);
  ASSERT_EQ(sample.size(), 4000u);
  double mean_p = 0, mean_sampled = 0;
  for (double w : pool.weights()) mean_p += w / static_cast<double>(pool.size());
  for (std::size_t i : sample) {
    ASSERT_LT(i, pool.size());
    mean_sampled += pool.weights()[i] / 4000.0;
  }
  double mean_square = 0;
  for (double w : pool.weights()) mean_square += w * w / static_cast<double>(pool.size());
  ASSERT_GT(mean_square / mean_p - mean_p, 0.015);  // the oracle's p_c vary enough to tell the two draws apart
  EXPECT_NEAR(mean_sampled, mean_square / mean_p, 0.008);

  // inliers_of against a direct reading of its definition, under the true pose.
  const Pose truth = true_pose(synthetic_scene(), 3, 8);
  const std::vector<Correspondence> in = inliers_of(truth, pool, sample, 10.0);
  std::size_t k = 0;
  for (std::size_t i : sample) {
    const CandidatePixel& p = pool[i];
    double best = 10.0;
    int which = -1;
    for (int c = 0; c < kCandidates; ++c) {
      const Eigen::Vector3f& cand = (*p.candidates)[static_cast<std::size_t>(c)];
      if (!cand.allFinite()) continue;
      const double dist = (truth.apply(cand.cast<double>()) - p.point.cast<double>()).norm();
      if (dist < best) best = dist, which = c;
    }
    if (which < 0) continue;
    ASSERT_LT(k, in.size());
    EXPECT_EQ(in[k].x, p.x);
    EXPECT_EQ(in[k].y, p.y);
    EXPECT_EQ(in[k].coordinate, (*p.candidates)[static_cast<std::size_t>(which)]);
    ++k;
  }
  EXPECT_EQ(k, in.size());
  EXPECT_GT(in.size(), sample.size() / 3);  // half the pixels have a true candidate
}

TEST(InlierGrowth, GrowsFromATurnedPoseBackToTheTruth) {
  const Dataset& d = synthetic();
  const Scene& s = synthetic_scene();
  const Frame f = load_frame(d, s, 3);
  OraclePredictor oracle = oracle_at(0.5);
  // The synthetic scene is made per test process and its occlusions differ between compilers (floating-point
  // contraction), so the objects are the ones well in view: at least 1000 pool pixels.
  std::size_t tried = 0;
  for (int obj : {1, 5, 6, 8, 9, 10, 11, 12}) {
    const ObjectModel m = load_object_model(d, obj);
    const ObjectPrediction pred = oracle.predict(f, {obj})[0];
    const CandidatePool pool(f, pred, 0.5f);
    if (pool.size() < 1000) continue;
    ++tried;
    std::vector<std::size_t> sample(pool.size());
    for (std::size_t i = 0; i < sample.size(); ++i) sample[i] = i;
    const Pose truth = true_pose(s, 3, obj);
    // The truth turned by 15 degrees about an axis through the model's origin: pixels far from the axis are no
    // longer explained, so the first inlier set is a part of the object, and it must grow.
    Pose start = truth;
    start.R = truth.R * Eigen::AngleAxisd(15.0 * M_PI / 180.0, Eigen::Vector3d(1, 2, 0.5).normalized()).toRotationMatrix();
    const std::size_t first = inliers_of(start, pool, sample, 10.0).size();
    const GrownInliers g = grow_inliers(start, pool, sample, 10.0, 10);
    EXPECT_GT(g.inliers.size(), first + first / 4) << obj;
    EXPECT_EQ(g.inliers.size(), inliers_of(g.pose, pool, sample, 10.0).size()) << obj;
    const double before = add_error(start, truth, m.surface.points()), after = add_error(g.pose, truth, m.surface.points());
    EXPECT_LT(after, 0.5 * before) << obj;  // 9-21 mm before, 0.3-3 mm after (the oracle's noise remains)
    EXPECT_LT(after, 0.03 * m.info.diameter) << obj;
    // No rounds: the start and its inliers.
    const GrownInliers none = grow_inliers(start, pool, sample, 10.0, 0);
    EXPECT_EQ(none.inliers.size(), first);
    EXPECT_EQ(none.pose.R, start.R);
  }
  EXPECT_GE(tried, 3u);
}

TEST(Crf, InlierGrowthAddsAtMostOneHypothesisPerSetAndCanBeSwitchedOff) {
  const Dataset& d = synthetic();
  const Scene& s = synthetic_scene();
  const Frame f = load_frame(d, s, 3);
  OraclePredictor oracle = oracle_at(0.1);
  std::size_t grown = 0, right_paper = 0, right_grown = 0;
  for (int obj : {1, 5, 6, 8, 9, 10, 11, 12}) {
    const ObjectModel m = load_object_model(d, obj);
    const ObjectPrediction pred = oracle.predict(f, {obj})[0];
    CrfParams grow, paper;
    grow.stage_three = paper.stage_three = for_synthetic_frames();
    paper.grow_inliers = false;
    const PoseEstimate a = estimate_crf(f, pred, m, paper);
    const PoseEstimate b = estimate_crf(f, pred, m, grow);
    // The same sets, so the same generated pool; without growth one hypothesis per set, with it at most two.
    ASSERT_EQ(a.generated.size(), b.generated.size()) << obj;
    for (std::size_t i = 0; i < a.generated.size(); ++i) EXPECT_EQ(a.generated[i].t, b.generated[i].t) << obj;
    EXPECT_EQ(a.hypotheses, a.generated.size()) << obj;
    EXPECT_GE(b.hypotheses, b.generated.size()) << obj;
    EXPECT_LE(b.hypotheses, 2 * b.generated.size()) << obj;
    grown += b.hypotheses - b.generated.size();
    if (a.pose) right_paper += correct(d, s, 3, obj, *a.pose, m);
    if (b.pose) right_grown += correct(d, s, 3, obj, *b.pose, m);
  }
  EXPECT_GT(grown, 8u);
  EXPECT_GE(right_grown, right_paper);
  EXPECT_GE(right_grown, 6u);
}

TEST(Ransac, FindsThePosesAtHalfInliers) {
  const Dataset& d = synthetic();
  const Scene& s = synthetic_scene();
  const Frame f = load_frame(d, s, 3);
  OraclePredictor oracle = oracle_at(0.5);
  // The synthetic scene's occlusions differ between compilers (InlierGrowth above), so the targets are the objects
  // well in view, at least 1000 visible pixels: clang's frame 3 shows 223 pixels of the holepuncher, g++'s more.
  std::size_t tried = 0, right = 0;
  for (int obj : {1, 5, 6, 8, 9, 10, 11, 12}) {
    const auto truth = oracle.truth(f, obj);
    if (std::count(truth.mask.pixels.begin(), truth.mask.pixels.end(), 1) < 1000) continue;
    ++tried;
    const ObjectModel m = load_object_model(d, obj);
    RansacParams params;
    params.stage_three = for_synthetic_frames();
    const PoseEstimate e = estimate_ransac(f, oracle.predict(f, {obj})[0], m, params);
    ASSERT_TRUE(e.pose) << "object " << obj << ": " << e.reason;
    right += correct(d, s, 3, obj, *e.pose, m);
  }
  EXPECT_GE(tried, 4u);
  EXPECT_EQ(right, tried);
}

namespace {

/// A frame of `camera` holding LM-O's duck at each of `poses` in front of a wall 1.2 m away, and the
/// predictor's view of it: p_c 0.9 on the ducks' pixels and 0.02 elsewhere, and every duck pixel's true
/// coordinate among its candidates (the other candidates, and the wall's, random points of the model).
struct DuckFrame {
  Frame frame;
  ObjectPrediction prediction;
};

DuckFrame ducks_at(const ObjectModel& duck, const Camera& camera, const std::vector<Pose>& poses) {
  DuckFrame d;
  d.frame.camera = camera;
  d.frame.depth = filled_image<std::uint16_t>(camera.width, camera.height, 1200);
  d.prediction.obj_id = duck.obj_id;
  d.prediction.probability = filled_image(camera.width, camera.height, 0.02f);
  std::mt19937 rng(5);
  const auto& surface = duck.mesh.vertices;
  std::uniform_int_distribution<std::size_t> any(0, surface.size() - 1);
  const auto random_candidates = [&] {
    Candidates c;
    for (auto& v : c) v = surface[any(rng)];
    return c;
  };
  d.prediction.coordinates = filled_image(camera.width, camera.height, Candidates{});
  for (auto& c : d.prediction.coordinates.pixels) c = random_candidates();
  std::vector<float> nearest(d.frame.depth.pixels.size(), 1e9f);
  for (const Pose& pose : poses) {
    const Rendering r = render(duck.mesh, pose, camera);
    for (std::size_t i = 0; i < r.mask.pixels.size(); ++i) {
      if (!r.mask.pixels[i] || r.depth.pixels[i] >= nearest[i]) continue;
      nearest[i] = r.depth.pixels[i];
      d.frame.depth.pixels[i] = static_cast<std::uint16_t>(std::lround(r.depth.pixels[i]));
      d.prediction.probability.pixels[i] = 0.9f;
      Candidates c = random_candidates();
      c[i % kCandidates] = r.coordinates.pixels[i];
      d.prediction.coordinates.pixels[i] = c;
    }
  }
  derive_geometry(d.frame);
  return d;
}

/// Which of `truths` the pose is right for (ADD < 0.1 d), or -1.
int instance_of(const Pose& pose, const std::vector<Pose>& truths, const ObjectModel& m) {
  for (std::size_t k = 0; k < truths.size(); ++k)
    if (add_error(pose, truths[k], m.surface.points()) < 0.1 * m.info.diameter) return static_cast<int>(k);
  return -1;
}

/// LM-O's duck standing as in LM-O frame 3, at two places of one frame (left, right), made once.
struct TwoDucks {
  ObjectModel duck;
  Pose left, right;
  DuckFrame frame;
};

const TwoDucks& two_ducks() {
  static const TwoDucks t = [] {
    const Dataset lmo = load_dataset(kLmo);
    TwoDucks d;
    d.duck = load_object_model(lmo, 9);
    d.left = d.right = true_pose(load_scene(lmo, 2), 3, 9);
    d.left.t = Eigen::Vector3d(-110, 20, 850);
    d.right.t = Eigen::Vector3d(100, -10, 900);
    // LM-O's camera at half its resolution: the ducks cover a few thousand pixels, enough for both estimators.
    d.frame = ducks_at(d.duck, scaled_camera(lmo.camera, 0.5), {d.left, d.right});
    return d;
  }();
  return t;
}

}  // namespace

// StageThreeParams::instances: with two ducks in the frame, two asked answers give both, each right for its own duck;
// one asked gives one; more asked than there are gives no third answer and never the same duck twice, and with
// one duck in the frame two asked give one answer, not a shifted or turned copy of it. Both estimators.
TEST(Instances, EachInstanceIsAnsweredOnceUpToTheCountAsked) {
  const TwoDucks& ducks = two_ducks();
  const ObjectModel& duck = ducks.duck;
  const Pose &left = ducks.left, &right = ducks.right;
  const DuckFrame& two = ducks.frame;
  const DuckFrame one = ducks_at(duck, two.frame.camera, {right});
  for (const std::string method : {"crf", "ransac"}) {
    SCOPED_TRACE(method);
    const auto answer = [&](const DuckFrame& d, std::size_t instances) {
      if (method == "crf") {
        CrfParams p;
        p.stage_three.instances = instances;
        return estimate_crf(d.frame, d.prediction, duck, p);
      }
      RansacParams p;
      p.stage_three.instances = instances;
      return estimate_ransac(d.frame, d.prediction, duck, p);
    };
    for (std::size_t asked : {1, 2, 3}) {
      SCOPED_TRACE("instances " + std::to_string(asked));
      const PoseEstimate e = answer(two, asked);
      ASSERT_TRUE(e.pose) << e.reason;
      std::vector<int> found{instance_of(*e.pose, {left, right}, duck)};
      for (const InstanceAnswer& a : e.further) {
        found.push_back(instance_of(a.pose, {left, right}, duck));
        EXPECT_GE(a.score, ScoreParams{}.min_score);
      }
      EXPECT_EQ(found.size(), std::min<std::size_t>(asked, 2));
      EXPECT_EQ(std::count(found.begin(), found.end(), -1), 0);              // every answer right ...
      EXPECT_EQ(std::set<int>(found.begin(), found.end()).size(), found.size());  // ... for a duck of its own
    }
    const PoseEstimate single = answer(one, 2);
    ASSERT_TRUE(single.pose) << single.reason;
    EXPECT_EQ(instance_of(*single.pose, {right}, duck), 0);
    EXPECT_TRUE(single.further.empty());
  }
}

namespace {

/// The same prediction for every frame.
class FixedPredictor final : public Predictor {
 public:
  explicit FixedPredictor(ObjectPrediction p) : p_(std::move(p)) {}
  std::string name() const override { return "fixed"; }
  void predict_into(const Frame&, const std::vector<int>&, std::vector<ObjectPrediction>& out) override { out = {p_}; }

 private:
  ObjectPrediction p_;
};

/// A BOP dataset of one image (scene 1, image 0): the depth of `d`, LM-O's duck as object 9 at each of `poses`.
std::string write_duck_dataset(const std::string& root, const DuckFrame& d, const std::vector<Pose>& poses) {
  const Dataset lmo = load_dataset(kLmo);
  fs::create_directories(root + "/models");
  fs::create_directories(root + "/test/000001/depth");
  fs::copy_file(lmo.model_path(9), root + "/models/obj_000009.ply", fs::copy_options::overwrite_existing);
  const ModelInfo& m = lmo.models.at(9);
  nlohmann::json info;
  info["9"] = {{"diameter", m.diameter}, {"min_x", m.min.x()}, {"min_y", m.min.y()}, {"min_z", m.min.z()},
               {"size_x", m.size.x()},   {"size_y", m.size.y()}, {"size_z", m.size.z()}};
  std::ofstream(root + "/models/models_info.json") << info.dump();
  const Camera& c = d.frame.camera;
  std::ofstream(root + "/camera.json") << nlohmann::json{{"fx", c.fx}, {"fy", c.fy}, {"cx", c.cx}, {"cy", c.cy},
                                                         {"width", c.width}, {"height", c.height}, {"depth_scale", 1.0}}.dump();
  std::ofstream(root + "/test/000001/scene_camera.json")
      << nlohmann::json{{"0", {{"cam_K", {c.fx, 0.0, c.cx, 0.0, c.fy, c.cy, 0.0, 0.0, 1.0}}, {"depth_scale", 1.0}}}}.dump();
  nlohmann::json gt = nlohmann::json::array();
  for (const Pose& p : poses)
    gt.push_back({{"obj_id", 9},
                  {"cam_R_m2c", {p.R(0, 0), p.R(0, 1), p.R(0, 2), p.R(1, 0), p.R(1, 1), p.R(1, 2), p.R(2, 0), p.R(2, 1), p.R(2, 2)}},
                  {"cam_t_m2c", {p.t.x(), p.t.y(), p.t.z()}}});
  std::ofstream(root + "/test/000001/scene_gt.json") << nlohmann::json{{"0", gt}}.dump();
  write_depth_png(root + "/test/000001/depth/000000.png", d.frame.depth);
  return root;
}

}  // namespace

// eval's runner asks each estimator for as many instances as the image holds (its ground truth here, there being no
// test_targets_bop19.json), writes a result row for each, and BOP's matching finds both ducks; asked for one, one.
TEST(Instances, TheRunnerAnswersAsManyInstancesAsTheImageHolds) {
  const TwoDucks& ducks = two_ducks();
  const Pose &left = ducks.left, &right = ducks.right;
  const DuckFrame& two = ducks.frame;
  const Dataset d = load_dataset(write_duck_dataset(temp_path("two_ducks"), two, {left, right}));
  FixedPredictor predictor(two.prediction);
  for (std::size_t asked : {0, 1}) {
    SCOPED_TRACE("instances " + std::to_string(asked));
    RunOptions options;
    options.methods = {"crf", "ransac"};
    options.instances = asked;
    const RunResult run = run_images(d, predictor, dataset_images(d), options);
    const RunEvaluation ev = evaluate_run(d, run, options.methods);
    for (const std::string& method : options.methods) {
      SCOPED_TRACE(method);
      ASSERT_EQ(ev.at(method).answers.targets.size(), 1u);
      const TargetScore& t = ev.at(method).answers.targets[0];
      EXPECT_EQ(t.instances, 2);
      EXPECT_EQ(t.matched, asked == 0 ? 2 : 1);
      EXPECT_EQ(method_estimates(run, method).size(), asked == 0 ? 2u : 1u);
    }
  }
}

TEST(Ransac, ParametersSetByNameAndBadSettingsRejectedWithTheirName) {
  RansacParams p;
  set_ransac_param(p, "max_draws=400000");
  set_ransac_param(p, "check_fraction=0.1");
  set_ransac_param(p, "refine_rounds=3");
  set_ransac_param(p, "seed=7");
  EXPECT_EQ(p.max_draws, 400000u);
  EXPECT_DOUBLE_EQ(p.check_fraction, 0.1);
  EXPECT_EQ(p.refine_rounds, 3);
  EXPECT_EQ(p.seed, 7u);
  const auto message = [&](const std::string& s) { return rejection(set_ransac_param, p, s); };
  EXPECT_NE(message("max_draw=1").find("max_draw"), std::string::npos);
  EXPECT_NE(message("max_draws=-1").find("max_draws"), std::string::npos);
  EXPECT_NE(message("refine_rounds=99999999999").find("refine_rounds"), std::string::npos);  // more than an int
  EXPECT_NE(message("min_probability=1e50").find("min_probability"), std::string::npos);    // more than a float
  EXPECT_NE(message("inlier_mm=inf").find("inlier_mm"), std::string::npos);
  EXPECT_NE(message("=5").find("NAME=VALUE"), std::string::npos);
  EXPECT_EQ(p.max_draws, 400000u);  // a rejected setting leaves the parameters as they were
  EXPECT_EQ(p.refine_rounds, 3);
}

TEST(Experiment, ShardsAreDisjointAndCoverTheImages) {
  std::vector<ImageRef> images;
  for (int i = 0; i < 23; ++i) images.push_back({2, 3 * i});
  std::set<int> seen;
  for (int k = 0; k < 4; ++k)
    for (const ImageRef& r : shard_images(images, k, 4)) EXPECT_TRUE(seen.insert(r.im_id).second);
  EXPECT_EQ(seen.size(), images.size());
  EXPECT_THROW(shard_images(images, 4, 4), std::invalid_argument);
  EXPECT_THROW(shard_images(images, 0, 0), std::invalid_argument);
}

TEST(Experiment, PoolRecallCountsATargetWhenAnyGeneratedHypothesisIsCorrect) {
  const Dataset& d = synthetic();
  const Scene& s = synthetic_scene();
  OraclePredictor oracle = oracle_at(0.3);
  RunOptions ro;
  ro.methods = {"crf", "ransac"};
  ro.objects = {5, 8};
  RunResult run = run_images(d, oracle, dataset_images(d), ro);
  ASSERT_EQ(run.runs.size(), 8u);  // 2 frames x 2 objects x 2 methods
  std::map<int, std::vector<Eigen::Vector3f>> pts;
  for (int obj : ro.objects) pts[obj] = read_ply(d.model_path(obj, true)).vertices;
  auto check = [&](const RunEvaluation& ev) -> std::size_t {
    std::size_t pooled = 0;
    for (const auto& [method, me] : ev) {
      EXPECT_EQ(me.pool_correct.size(), me.answers.targets.size());
      for (std::size_t k = 0; k < std::min(me.pool_correct.size(), me.answers.targets.size()); ++k) {
        const TargetScore& t = me.answers.targets[k];
        bool any = false;  // the definition, pose by pose with the plain metrics
        for (const ObjectRun& r : run.runs)
          if (r.method == method && r.im_id == t.im_id && r.estimate.obj_id == t.obj_id)
            for (const Pose& g : r.estimate.generated) {
              const Pose truth = true_pose(s, t.im_id, t.obj_id);
              any = any || (t.symmetric ? adi_error(g, truth, pts[t.obj_id]) : add_error(g, truth, pts[t.obj_id])) < t.threshold;
            }
        EXPECT_EQ(me.pool_correct[k], any) << method << " image " << t.im_id << " object " << t.obj_id;
        pooled += any;
      }
    }
    return pooled;
  };
  for (const ObjectRun& r : run.runs) {
    if (r.method == "crf") {
      // One generated pose per set; refined, each set's own and at most one grown from it.
      EXPECT_GE(r.estimate.hypotheses, r.estimate.generated.size());
      EXPECT_LE(r.estimate.hypotheses, 2 * r.estimate.generated.size());
    } else {
      EXPECT_LE(r.estimate.hypotheses, r.estimate.generated.size());  // RANSAC refines the best of them
    }
  }
  EXPECT_GE(check(evaluate_run(d, run, ro.methods)), 4u);  // of 8 targets at 30 % inliers
  // A pool made of the truth alone is correct, an empty one is not, whatever the answer was.
  run.runs[0].estimate.generated = {true_pose(s, run.runs[0].im_id, run.runs[0].estimate.obj_id)};
  run.runs[1].estimate.generated.clear();
  const RunEvaluation planted = evaluate_run(d, run, ro.methods);
  check(planted);
  const auto& crf = planted.at("crf");
  for (std::size_t k = 0; k < crf.answers.targets.size(); ++k) {
    const TargetScore& t = crf.answers.targets[k];
    if (t.im_id == run.runs[0].im_id && t.obj_id == run.runs[0].estimate.obj_id) {
      EXPECT_TRUE(crf.pool_correct[k]);
    }
    if (t.im_id == run.runs[1].im_id && t.obj_id == run.runs[1].estimate.obj_id) {
      EXPECT_FALSE(crf.pool_correct[k]);
    }
  }
  const std::string table = format_run_table(run, planted);
  EXPECT_NE(table.find("pool"), std::string::npos) << table;
  EXPECT_NE(table.find("gen/img"), std::string::npos) << table;
}

TEST(Cli, EstimateAndShardedEvalWriteJsonCsvReportAndOverlays) {
  const Dataset& d = synthetic();
  const std::string exe = POSE_APP_EXE, out = temp_path("pose_app_cli_eval");
  fs::remove_all(out);
  int rc = 0;
  const std::string est = run(exe + " estimate --dataset " + d.root + " --scene 2 --frame 3 --objects 5,8 --method both --inlier-ratio 0.3 --ransac max_draws=50000 --out " + out + "/one", &rc);
  ASSERT_EQ(rc, 0) << est;
  const auto j = nlohmann::json::parse(est.substr(est.find('{'), est.rfind('}') - est.find('{') + 1));
  ASSERT_EQ(j["methods"]["crf"].size(), 2u);
  ASSERT_EQ(j["methods"]["ransac"].size(), 2u);
  EXPECT_TRUE(j["methods"]["crf"][0]["found"].get<bool>());
  EXPECT_EQ(j["methods"]["crf"][0]["R"].size(), 9u);
  EXPECT_TRUE(fs::exists(out + "/one/crf_000002_000003.png"));

  for (int k = 0; k < 2; ++k) {
    const std::string shard = std::to_string(k) + "/2";
    const std::string table = run(exe + " eval --dataset " + d.root + " --objects 5,8 --method both --inlier-ratio 0.3 --shard " + shard + " --out " + out, &rc);
    ASSERT_EQ(rc, 0) << table;
    EXPECT_NE(table.find("CRF pipeline"), std::string::npos) << table;
    EXPECT_NE(table.find("RANSAC baseline"), std::string::npos) << table;
    EXPECT_NE(table.find("Average"), std::string::npos) << table;
  }
  // The shard CSVs concatenate into one BOP results file: one header, one row per found pose.
  const std::string all = out + "/all.csv";
  run("cat " + out + "/crf_*shard-*.csv > " + all);
  const auto rows = read_results_csv(all);
  EXPECT_GE(rows.size(), 2u);
  std::set<int> ims;
  for (const auto& r : rows) ims.insert(r.im_id);
  EXPECT_EQ(ims, (std::set<int>{3, 8}));
  const auto rep = nlohmann::json::parse(std::ifstream(out + "/report.json"));
  EXPECT_TRUE(rep["methods"].contains("crf"));
  EXPECT_TRUE(rep["methods"]["crf"]["objects"]["5"].contains("stats"));
  EXPECT_TRUE(rep["methods"]["crf"]["runs"][0].contains("stage_one_s"));
  EXPECT_TRUE(rep["methods"]["ransac"]["runs"][0].contains("generated"));
  EXPECT_TRUE(rep["methods"]["crf"].contains("pool_average_recall"));
  EXPECT_TRUE(rep["methods"]["crf"]["objects"]["8"].contains("pool_recall"));
  EXPECT_TRUE(rep["methods"]["crf"]["estimates"][0].contains("pool_correct"));

  const std::string bad = run(exe + " eval --dataset " + d.root + " --shard 2/2 --out " + out, &rc);
  EXPECT_NE(rc, 0);
  EXPECT_NE(bad.find("--shard"), std::string::npos) << bad;
  const std::string bad_ransac = run(exe + " estimate --dataset " + d.root + " --scene 2 --frame 3 --ransac max_draw=5", &rc);
  EXPECT_NE(rc, 0);
  EXPECT_NE(bad_ransac.find("max_draw"), std::string::npos) << bad_ransac;
  const std::string bad_obj = run(exe + " estimate --dataset " + d.root + " --scene 2 --frame 3 --objects 5,x", &rc);
  EXPECT_NE(rc, 0);
  EXPECT_NE(bad_obj.find("not an object id"), std::string::npos) << bad_obj;
  const std::string no_frame = run(exe + " estimate --dataset " + d.root + " --scene 2 --frame 4", &rc);
  EXPECT_NE(rc, 0);
  EXPECT_NE(no_frame.find("no image 4"), std::string::npos) << no_frame;
}
