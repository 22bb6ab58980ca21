#pragma once
// An object's symmetries as BOP's models_info.json gives them (bop_toolkit docs/bop_datasets_format.md):
// "symmetries_discrete", 4 x 4 row-major transforms of the model frame (translation in mm), and
// "symmetries_continuous", axes {"axis": [x, y, z], "offset": [x, y, z] mm} about which any rotation leaves the
// object as it looks. A transform S is a symmetry when the model seen at pose T and at pose T S looks the same, so the
// object coordinate of a surface point is only defined up to S: under T S the point T y has coordinate S^-1 y.
//
// The forest learns coordinates from training poses. Taken as they come, a symmetric object teaches a leaf two (or a
// circle of) coordinates for one appearance. With `train --symmetries true` training takes every instance's
// coordinates at one canonical copy of its pose instead, T S* with S* the symmetry whose pose rotation R R_S* is
// nearest to the camera's axes (the largest trace; for a continuous axis the angle in closed form), so that an
// appearance maps to one coordinate. A pose found from such coordinates is right up to the symmetry, which is what
// ADI scores. (A leaf's mean-shift mode settles on one copy anyway, so the coordinates measure no better with it;
// docs/pose_app.md, Findings.)

#include <vector>

#include "pose/geometry.hpp"

namespace pose {

struct SymmetryAxis {
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  ///< unit, model frame
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  ///< a point on the axis, mm
};

struct Symmetries {
  std::vector<Pose> discrete;           ///< without the identity; each R a rotation
  std::vector<SymmetryAxis> continuous;

  bool empty() const { return discrete.empty() && continuous.empty(); }
};

/// The rotation by `angle` (radians) about `axis` through its offset, as a transform of the model frame.
Pose about_axis(const SymmetryAxis& axis, double angle);

/// S* above: the symmetry (the identity among them) for which `pose` S* has the rotation of largest trace. With
/// several continuous axes each angle is taken in turn, three rounds (BOP lists at most one per object).
Pose canonical_symmetry(const Pose& pose, const Symmetries& symmetries);

/// The coordinate y under pose T taken at T S: S^-1 y.
inline Eigen::Vector3d coordinate_under(const Pose& s, const Eigen::Vector3d& y) { return s.R.transpose() * (y - s.t); }

/// The distance of coordinate `c` from the nearest symmetric image of the true coordinate `y` (S^-1 y over the
/// discrete symmetries and the identity, each swept about each continuous axis on its own): how far a candidate is
/// from being right for a pose that is right up to the symmetry.
double symmetric_distance(const Symmetries& symmetries, const Eigen::Vector3d& c, const Eigen::Vector3d& y);

}  // namespace pose
