#pragma once
// The stage-three settings both estimators take on the command line (--crf and --ransac; internal).

#include "pipeline/setting.hpp"
#include "pose/estimator.hpp"

namespace pose::detail {

/// Sets the field of StageThreeParams named by the setting and returns true, or returns false for another name.
inline bool set_stage_three_param(StageThreeParams& p, const Setting& s) {
  const std::string& name = s.name;
  if (name == "score_tolerance_mm") s.set_real(p.score.tolerance_mm);
  else if (name == "free_space_penalty") s.set_real(p.score.free_space_penalty);
  else if (name == "min_seen_pixels") s.set_count(p.score.min_seen_pixels);
  else if (name == "edge_margin_px") s.set_count(p.score.edge_margin_px);
  else if (name == "coordinate_tolerance_mm") s.set_real(p.score.coordinate_tolerance_mm);
  else if (name == "unexplained_weight") s.set_real(p.score.unexplained_weight);
  else if (name == "color_weight") s.set_real_in(p.score.color_weight, 0, 1);
  else if (name == "color_sigma") s.set_real_in(p.score.color_match.sigma, 1e-3, 1);
  else if (name == "color_offset") s.set_real_in(p.score.color_match.offset, 0, 1000);
  else if (name == "min_outline_support") s.set_real_in(p.score.min_outline_support, 0, 1);
  else if (name == "min_outline_pixels") s.set_count(p.score.min_outline_pixels);
  else if (name == "outline_probe_px") s.set_count(p.score.outline_probe_px);
  else if (name == "normal_tolerance_deg") s.set_real_in(p.score.normal_tolerance_deg, 0, 90);
  else if (name == "refine_on_support") s.set_flag(p.refine_on_support);
  else if (name == "refine_top") s.set_count(p.refine_top);
  else if (name == "shape_copies") s.set_count(p.shape_copies);
  else return false;
  return true;
}

}  // namespace pose::detail
