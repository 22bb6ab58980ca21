#pragma once
// How a rigid object comes to rest on a plane, from its mesh alone: training scenes stand objects the way they
// stand in the world without assuming which model axis is up.
//
// Resting on a plane whose downward normal is d (a unit vector in the model frame), the object touches the plane
// with its vertices of largest v . d, and its centre of mass c lies U(d) = h(d) - c . d above it, where
// h(d) = max_v v . d is the vertices' support function. The resting orientations are the local minima of U over the
// sphere of directions (Moll and Erdmann, "Manipulation of pose distributions", IJRR 2002, the quasi-static model).
// U is sampled on a Fibonacci grid of the sphere; each grid direction descends to its lowest grid neighbour until
// none is lower, each such minimum descends on on the sphere itself (U's valleys can be narrower than the grid), and
// a resting pose's probability is the share of directions that end in it: the chance that the object, let go in a
// uniformly random orientation, tips into that pose.

#include <Eigen/Core>
#include <vector>

#include "pose/geometry.hpp"
#include "pose/mesh.hpp"

namespace pose {

struct RestingPose {
  Eigen::Vector3d down;    ///< model frame: the plane's normal pointing into the plane
  double support = 0;      ///< h(down): the plane lies at v . down = support
  double probability = 0;  ///< share of the sphere's directions that settle here (the object dropped)
  int surface = 0;         ///< poses on one surface roll into each other without lifting the centre of mass
  /// The chance of being set down so (the object placed by hand): every surface alike, and within a surface its
  /// poses by probability. Dropped, a box lands flat four times in five; set down, it stands on any face.
  double placement = 1;
};

/// The centre of mass of the solid the mesh bounds (uniform density; signed tetrahedra) when it is a closed,
/// consistently wound surface (closed_surface_orientation), otherwise of its surface (uniform area density): an open
/// mesh bounds no solid.
Eigen::Vector3d centre_of_mass(const Mesh& mesh);

/// The resting poses with probability >= min_probability, most probable first, probabilities renormalised over
/// those kept, grouped into surfaces with their placement chances. `directions` grid directions (>= 100). Throws
/// std::invalid_argument for a mesh without vertices.
std::vector<RestingPose> resting_poses(const Mesh& mesh, int directions = 3000, double min_probability = 0.01);

/// A pose that rests the object on a plane through `point` with unit normal `up` (camera frame, pointing out of the
/// plane), turned by `azimuth` radians about `up`: R maps `down` to -up and the support vertices onto the plane.
Pose rest_on_plane(const RestingPose& rest, const Eigen::Vector3d& point, const Eigen::Vector3d& up, double azimuth);

}  // namespace pose
