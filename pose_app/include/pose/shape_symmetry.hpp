#pragma once
// Rotations under which an object's shape looks the same, found from its mesh: a box turned half a turn about one of
// its axes, a can turned about its own. Depth alone cannot tell such copies of a pose apart, and the forest's
// coordinate trees read depth only, so the pose they give is right at best up to these rotations; where the mesh
// has colour, scoring the copies tells them apart (StageThreeParams::shape_copies). They are not the object's
// symmetries of models_info.json (pose/symmetry.hpp): a printed box has none, its shape four.

#include <vector>

#include "pose/bop.hpp"
#include "pose/geometry.hpp"
#include "pose/mesh.hpp"

namespace pose {

struct ShapeSymmetryParams {
  /// A rotation is a shape symmetry when the surface it moves lies, on average, within this share of the object's
  /// diameter of the unmoved surface (0.02 of a 200 mm box is 4 mm: what a depth sensor and a scanned mesh blur).
  double tolerance = 0.02;
  /// Rotations tried about each principal axis of the surface through its centroid: k x 360 / steps degrees, k = 1 ..
  /// steps - 1 (12: every 30 degrees, which takes in the half turns of a box and the quarter turns of a square).
  int steps = 12;
  int samples = 1500;       ///< surface points moved and measured
  int reference = 10000;    ///< surface points they are measured against (about 3 mm apart on a 200 mm box)
};

/// The shape symmetries of `mesh` (model frame, mm), as transforms S of the model frame: the pose T S shows the same
/// shape as T. Without the identity; empty for a shape with none, or a mesh without faces. Deterministic.
std::vector<Pose> shape_symmetries(const Mesh& mesh, double diameter_mm, const ShapeSymmetryParams& params = {});

/// The shape symmetries that matter for an object: none when models_info.json calls it symmetric (ADI scores its
/// poses up to the shape, and training learns its listed symmetries instead), those of its mesh otherwise. What
/// stage three copies poses by and training canonicalises under.
std::vector<Pose> object_shape_symmetries(const ModelInfo& info, const Mesh& mesh, const ShapeSymmetryParams& params = {});

}  // namespace pose
