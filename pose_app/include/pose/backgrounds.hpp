#pragma once
// Real RGB-D frames that show none of the objects, for training: the forest learns the background from real
// sensors' images, and the training scenes composite rendered objects into them (pose/composite.hpp).
//
// A background folder holds frames.json, an array of one entry per frame:
//   {"rgb": "dir/x_rgb.png", "depth": "dir/x_depth.png", "fx": .., "fy": .., "cx": .., "cy": .., "width": 640,
//    "height": 480, "depth_unit": "mm"}
// paths relative to the folder; colour is 8-bit RGB, depth 16-bit with "depth_unit" "mm" or a "depth_scale" (mm per
// raw value); 0 and 65535 mean no depth. A frame's source is the first component of its rgb path (the recording it
// comes from), so that validation can leave whole recordings out.

#include <set>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "pose/geometry.hpp"
#include "pose/image.hpp"

namespace pose {

struct BackgroundFrame {
  std::string name;    ///< the rgb path as frames.json gives it
  std::string source;  ///< its first path component
  Camera camera;       ///< the frame's intrinsics; depth_scale 1
  DepthImage depth;    ///< mm, 0 = none
  RgbImage rgb;
};

struct BackgroundSet {
  std::string root;
  std::vector<BackgroundFrame> frames;
  /// The sources present, sorted.
  std::set<std::string> sources() const;
};

/// Reads every frame of `dir`/frames.json except those of the sources in `exclude` (DataError naming the file for a
/// malformed entry, a missing or malformed image, or sizes that disagree with the entry).
BackgroundSet load_backgrounds(const std::string& dir, const std::set<std::string>& exclude = {});

/// How a background frame is turned into a training view, each step exact for the geometry: the world mirrored left
/// to right, turned about the camera centre by `rotation` (target camera from frame camera: a target pixel's ray r
/// reads the frame along R^T r, and the point found there is moved by R), and scaled by `scale` about the camera
/// centre (depths x scale, the image unchanged). The target camera's intrinsics and size are its own: a frame of
/// another sensor is re-projected to it.
struct BackgroundView {
  double scale = 1;
  bool mirror = false;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
};

/// Whether every border pixel of the target image reads a pixel of the frame under `view`.
bool view_inside(const BackgroundFrame& frame, const Camera& target, const BackgroundView& view);

/// The frame as `target` sees it under `view`: depth in mm (nearest sample; 0 outside the frame or where it has
/// none) and colour (bilinear; black outside), both target.width x target.height.
void view_background(const BackgroundFrame& frame, const Camera& target, const BackgroundView& view,
                     Image<float>& depth_mm, RgbImage& rgb);

}  // namespace pose
