#pragma once
// Training scenes that look like a sensor's images: the dataset's objects rendered into real RGB-D frames of
// cluttered scenes (pose/backgrounds.hpp), so that occlusion, background and most of every image are real.
//
// One scene, deterministic for its seed:
//   1. A background frame, re-projected to the dataset's camera (mirrored at random, turned by a few degrees where
//      the frame is wider than the camera's view, the world scaled so that objects land 400 to 1500 mm away).
//   2. One to three objects, each resting on the frame's surface at a random pixel facing the camera, in one of its
//      resting poses (pose/resting_poses.hpp, chosen by probability) or, for a share of them, at a uniformly random
//      rotation touching the surface; turned about the surface normal at random. The model's z axis is taken as up
//      only when asked or when the dataset says its views come from above (orientation "auto"). Depth test
//      against the real depth.
//   3. Distractors, boxes, cylinders and ellipsoids of the objects' size in the objects' own colours, standing on
//      the frame's surfaces (background: colour alone must not make an object). Occluders from real frames: with some
//      probability per object a depth-continuous piece of another frame is moved in front of it, hiding part of it;
//      the other objects occlude each other too.
//   4. The rendered pixels through the sensor model (pose/sensor.hpp): Phong shading under a random light, camera
//      response, blur and noise for the colour; disparity noise and quantisation, edge jitter, projector shadows and
//      dropouts for the depth. Meshes without vertex colour get a random colour per instance.
// Every pixel that is not an object's is a real sensor's pixel, so the forest learns background from real frames.

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "pose/backgrounds.hpp"
#include "pose/bop.hpp"
#include "pose/image.hpp"
#include "pose/mesh.hpp"
#include "pose/resting_poses.hpp"

namespace pose {

struct CompositeParams {
  double min_distance_mm = 400, max_distance_mm = 1500;  ///< of the objects' centres from the camera
  int max_objects = 3;
  /// Each object picked stands 1 to this many times in the scene (uniform), as in datasets of many instances
  /// (T-LESS, IC-BIN); max_objects counts instances. 1: each object at most once.
  int max_instances_per_object = 1;
  /// How objects stand: resting (resting poses from the mesh), upright (model +z up, azimuth free), any
  /// (uniformly random rotation), or auto: upright when the dataset says its views come from above the models' xy
  /// plane (dataset_info.md's elevation range, as LINEMOD's and LM-O's: from -14 to 89 degrees), resting otherwise.
  std::string orientation = "auto";
  double random_rotation_share = 0.15;   ///< with resting or upright: instances at a random rotation instead
  /// Objects stand on surfaces that face up the image or straight at the camera (tables, shelves, floors, desks
  /// seen from above); on others (walls seen at an angle) only with this probability.
  double wall_share = 0.2;
  double occluder_probability = 0.5;     ///< per object, a piece of a real frame in front of it
  int max_distractors = 4;               ///< per scene, shapes in the objects' colours (background)
  /// Meshes of other objects (PLY paths: another dataset's models, say) that stand among the objects as background,
  /// in their own colours, as real clutter holds things that are not primitives. With any, each distractor is one of
  /// them with probability distractor_mesh_share, otherwise a primitive; none: primitives only.
  std::vector<std::string> distractor_meshes;
  double distractor_mesh_share = 0.5;
  double min_visible = 0.3;              ///< an instance must keep this share of its silhouette visible
  int min_visible_pixels = 150;
  double max_world_scale = 2.0;          ///< backgrounds are scaled by factors in [1 / max, max]
};

struct CompositeInstance {
  int obj_id = 0;
  Pose pose;
  Image<std::uint8_t> silhouette;           ///< the object alone
  Image<std::uint8_t> visible;              ///< where it is the nearest surface
  Image<Eigen::Vector3f> coordinates;       ///< model frame, mm, at the silhouette
};

struct CompositeScene {
  Camera camera;  ///< the dataset's; depth in mm (depth_scale 1)
  DepthImage depth;
  RgbImage rgb;
  std::string background;  ///< the frame it is made of
  std::vector<CompositeInstance> instances;
};

class CompositeScenes {
 public:
  /// Reads the dataset's meshes and their resting poses. Throws DataError without background frames or models.
  CompositeScenes(const Dataset& dataset, const BackgroundSet& backgrounds, CompositeParams params = {});
  /// One scene; const and thread-safe, the same for the same seed.
  CompositeScene make(unsigned seed) const;
  /// Whether every mesh has vertex colours (otherwise colour features would learn the renderer's random colours).
  bool all_coloured() const;
  bool any_coloured() const;
  const std::vector<RestingPose>& resting(int obj_id) const { return objects_.at(obj_id).rests; }
  /// The orientation in use (auto resolved) and why.
  const std::string& orientation() const { return params_.orientation; }
  const std::string& orientation_reason() const { return orientation_reason_; }

 private:
  struct Object {
    Mesh mesh;
    ModelInfo info;
    std::vector<RestingPose> rests;
    bool coloured = false;
  };
  struct DistractorMesh {
    Mesh mesh;
    std::vector<RestingPose> rests;
  };
  const BackgroundSet* backgrounds_;
  Camera camera_;
  CompositeParams params_;
  std::map<int, Object> objects_;
  std::vector<DistractorMesh> distractor_meshes_;
  std::vector<double> frame_weight_;  ///< cumulative, per background frame
  std::vector<Rgb> palette_;          ///< vertex colours of the objects, for distractors (random ones without)
  double mean_diameter_ = 0;
  std::string orientation_reason_;
};

}  // namespace pose
