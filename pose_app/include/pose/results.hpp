#pragma once
// BOP results files: CSV with the header scene_id,im_id,obj_id,score,R,t,time, R row-major (9 numbers) and t in mm
// (3 numbers), both space-separated; time in seconds (-1 if unknown).

#include <string>
#include <vector>

#include "pose/geometry.hpp"

namespace pose {

struct Estimate {
  int scene_id = 0, im_id = 0, obj_id = 0;
  double score = 0;
  Pose pose;
  double time_s = -1;
};

std::vector<Estimate> read_results_csv(const std::string& path);
/// `header` false: rows only, for the shards after the first of a sharded run, so that concatenating the shard
/// files in name order gives one valid CSV.
void write_results_csv(const std::string& path, const std::vector<Estimate>& estimates, bool header = true);

}  // namespace pose
