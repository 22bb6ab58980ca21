#include "pose/ransac.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <string>

#include "pose/inlier_growth.hpp"
#include "pose/render.hpp"
#include "pipeline/setting.hpp"
#include "pipeline/stage_three_setting.hpp"

namespace pose {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

struct Scored {
  Pose pose;
  std::size_t inliers = 0;
};

/// One round of RANSAC: one answer (prm.stage_three.instances is not looked at).
PoseEstimate ransac_round(const Frame& frame, const ObjectPrediction& pred, const ObjectModel& model,
                          const RansacParams& prm) {
  PoseEstimate est;
  est.obj_id = model.obj_id;
  auto t0 = Clock::now();
  const CandidatePool pool(frame, pred, prm.min_probability);
  if (pool.size() < 3) {
    est.reason = "fewer than 3 pixels have depth, a candidate and object probability >= " + std::to_string(prm.min_probability);
    est.times.stage_one_s = seconds_since(t0);
    return est;
  }
  std::mt19937 rng(stream_seed(prm.seed, frame, model.obj_id));
  std::discrete_distribution<std::size_t> first(pool.weights().begin(), pool.weights().end());
  std::uniform_int_distribution<int> slot(0, kCandidates - 1);
  std::uniform_real_distribution<double> unit(0, 1);
  const double D = model.info.diameter, check = prm.check_fraction * D;
  std::vector<Pose> hyps;
  std::size_t draws = 0;
  while (hyps.size() < prm.hypotheses && draws < prm.max_draws) {
    ++draws;
    const CandidatePixel& a = pool[first(rng)];
    // Second and third pixel: uniform in the square of the projected diameter around the first, from the pool.
    const double radius = std::max(2.0, D * frame.camera.fx / a.point.z());
    const CandidatePixel* picked[3] = {&a, nullptr, nullptr};
    for (int j = 1; j < 3; ++j) {
      for (int tries = 0; tries < 8 && !picked[j]; ++tries) {
        const int x = a.x + static_cast<int>(std::lround((2 * unit(rng) - 1) * radius));
        const int y = a.y + static_cast<int>(std::lround((2 * unit(rng) - 1) * radius));
        const int k = pool.index_at(x, y);
        if (k >= 0 && &pool[static_cast<std::size_t>(k)] != picked[0]) picked[j] = &pool[static_cast<std::size_t>(k)];
      }
    }
    if (!picked[1] || !picked[2] || picked[1] == picked[2]) continue;
    Eigen::Vector3f c[3];
    for (int j = 0; j < 3; ++j) c[j] = (*picked[j]->candidates)[static_cast<std::size_t>(slot(rng))];
    if (!c[1].allFinite() || !c[2].allFinite()) continue;
    bool ok = true;
    for (int i = 0; i < 3 && ok; ++i)
      for (int j = i + 1; j < 3 && ok; ++j)
        ok = std::abs((c[i] - c[j]).norm() - (picked[i]->point - picked[j]->point).norm()) < check;
    if (!ok) continue;
    std::vector<Correspondence> tri;
    for (int j = 0; j < 3; ++j) tri.push_back({picked[j]->x, picked[j]->y, c[j], picked[j]->point});
    if (auto k = kabsch_of(tri)) hyps.push_back(*k);
  }
  est.times.stage_one_s = seconds_since(t0);
  est.generated = hyps;
  if (hyps.empty()) {
    est.reason = "no triplet of " + std::to_string(draws) + " passed the geometric check";
    return est;
  }

  // Preliminary scoring on a sample of the pool.
  t0 = Clock::now();
  const std::vector<std::size_t> sample = draw_sample(first, std::min(prm.score_pixels, pool.size()), rng);
  std::vector<Scored> scored;
  for (const Pose& h : hyps) scored.push_back({h, inliers_of(h, pool, sample, prm.inlier_mm).size()});
  std::stable_sort(scored.begin(), scored.end(), [](const Scored& a, const Scored& b) { return a.inliers > b.inliers; });
  scored.resize(std::min(scored.size(), prm.refine));
  est.times.stage_two_s = seconds_since(t0);

  // Refinement and the same stage three as the CRF.
  t0 = Clock::now();
  const ColourChance chance = colour_chance_for(frame, model, prm.stage_three.score);
  std::vector<Hypothesis> refined;
  for (const Scored& s : scored) {
    std::vector<Correspondence> in = grow_inliers(s.pose, pool, sample, prm.inlier_mm, prm.refine_rounds).inliers;
    if (in.size() < 3) continue;
    if (auto h = refine_and_score(std::move(in), frame, pred, model, prm.stage_three, &chance)) refined.push_back(std::move(*h));
  }
  est.hypotheses = refined.size();
  if (refined.empty())
    est.reason = "no hypothesis kept 3 inliers";
  else
    choose_pose(std::move(refined), frame, pred, model, prm.stage_three, est, &chance);
  est.times.stage_three_s = seconds_since(t0);
  return est;
}

/// The prediction without the pixels of the model's silhouette at `pose`: p_c 0 there, so that they leave the
/// candidate pool and support no pose.
void hide_silhouette(ObjectPrediction& pred, const ObjectModel& model, const Pose& pose, const Camera& camera) {
  RenderOptions opt;
  opt.coordinates = false;
  opt.color = false;
  const Rendering r = render(model.mesh, pose, camera, opt);
  for (std::size_t i = 0; i < r.mask.pixels.size() && i < pred.probability.pixels.size(); ++i)
    if (r.mask.pixels[i]) pred.probability.pixels[i] = 0.0f;
}

}  // namespace

PoseEstimate estimate_ransac(const Frame& frame, const ObjectPrediction& pred, const ObjectModel& model,
                             const RansacParams& prm) {
  RansacParams one = prm;
  one.stage_three.instances = 1;
  PoseEstimate est = ransac_round(frame, pred, model, one);
  if (prm.stage_three.instances <= 1 || !est.pose) return est;
  // Further instances by sequential RANSAC: the preemptive choice of the hypotheses to refine keeps those of most
  // inliers, mostly of one instance, so each next round runs on the pixels outside the answers' silhouettes.
  ObjectPrediction rest = pred;
  std::vector<Pose> answered{*est.pose};
  while (answered.size() < prm.stage_three.instances) {
    hide_silhouette(rest, model, answered.back(), frame.camera);
    PoseEstimate next = ransac_round(frame, rest, model, one);
    est.times.stage_one_s += next.times.stage_one_s;
    est.times.stage_two_s += next.times.stage_two_s;
    est.times.stage_three_s += next.times.stage_three_s;
    est.hypotheses += next.hypotheses;
    est.generated.insert(est.generated.end(), next.generated.begin(), next.generated.end());
    est.refined.insert(est.refined.end(), next.refined.begin(), next.refined.end());
    if (!next.pose || !std::all_of(answered.begin(), answered.end(),
                                   [&](const Pose& a) { return separate_instances(a, *next.pose, model); }))
      break;
    answered.push_back(*next.pose);
    est.further.push_back({*next.pose, next.score});
  }
  std::stable_sort(est.refined.begin(), est.refined.end(),
                   [](const auto& a, const auto& b) { return a.second.evidence > b.second.evidence; });
  return est;
}

void set_ransac_param(RansacParams& params, const std::string& assignment) {
  RansacParams p = params;  // changed only when the whole setting is valid
  const detail::Setting s("--ransac", assignment);
  const std::string& name = s.name;
  if (name == "hypotheses") s.set_count(p.hypotheses);
  else if (name == "max_draws") s.set_count(p.max_draws);
  else if (name == "min_probability") s.set_real(p.min_probability);
  else if (name == "check_fraction") s.set_real(p.check_fraction);
  else if (name == "score_pixels") s.set_count(p.score_pixels);
  else if (name == "inlier_mm") s.set_real(p.inlier_mm);
  else if (name == "refine") s.set_count(p.refine);
  else if (name == "refine_rounds") s.set_count(p.refine_rounds);
  else if (name == "seed") s.set_count(p.seed);
  else if (!detail::set_stage_three_param(p.stage_three, s)) throw s.unknown("pose/ransac.hpp, RansacParams");
  params = p;
}

}  // namespace pose
