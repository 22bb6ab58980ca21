#pragma once
// A diagnostic for real frames: each annotated object's visible pixels replaced by its rendering at the true pose,
// so that a forest's quality on the frame with and without it shows what the sensor's depth or the camera's colour
// costs, against what the scene (background, occlusion) costs (pose_app predict --render-truth).

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "pose/bop.hpp"
#include "pose/frame.hpp"
#include "pose/image.hpp"
#include "pose/mesh.hpp"

namespace pose {

struct TruthRendering {
  bool depth = false;   ///< the rendered depth
  bool sensor = false;  ///< with depth: through the structured-light sensor model (Kinect v1, pose/sensor.hpp)
  bool colour = false;  ///< the mesh's vertex colours, lit evenly (a mesh without colour leaves the colour as it is)
  bool any() const { return depth || colour; }
};

/// "none", "depth", "depth-sensor", "colour" or "both" (depth and colour); std::invalid_argument otherwise.
TruthRendering parse_truth_rendering(const std::string& what);

/// Replaces, for each instance of `gt` whose object `visible` gives a mask for (empty: leave it), the frame's depth
/// and/or colour at the pixels where the mask is set and the rendering of `mesh(obj_id)` at the instance's pose is
/// seen, then derives the frame's points and normals again. The sensor model draws from `seed`.
void render_truth(Frame& frame, const std::vector<GtInstance>& gt, const std::function<const Mesh&(int)>& mesh,
                  const std::function<const Image<std::uint8_t>*(int)>& visible, const TruthRendering& what,
                  unsigned seed = 1);

}  // namespace pose
