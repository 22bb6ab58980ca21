#include "pose/frame.hpp"

#include <filesystem>
#include <string>

#include "pose/depth.hpp"
#include "pose/error.hpp"

namespace pose {

Image<Eigen::Vector3f> frame_normals(const Image<Eigen::Vector3f>& points) { return depth_normals(points, 30.0f, 3); }

void derive_geometry(Frame& f) {
  f.points = back_project(f.depth, f.camera);
  f.normals = frame_normals(f.points);
}

Frame load_frame(const Dataset& dataset, const Scene& scene, int im_id) {
  const auto it = scene.frames.find(im_id);
  if (it == scene.frames.end())
    throw DataError(dataset.scene_dir(scene.id) + "/scene_camera.json", "no image " + std::to_string(im_id));
  Frame f;
  f.scene_id = scene.id;
  f.im_id = im_id;
  f.camera = it->second.camera;
  const std::string depth_path = dataset.depth_path(scene.id, im_id);
  f.depth = read_depth_png(depth_path);
  for (std::uint16_t& d : f.depth.pixels)
    if (d == 65535) d = 0;  // a saturated value is no measurement (0 is none already)
  if (f.depth.width != f.camera.width || f.depth.height != f.camera.height)
    throw DataError(depth_path, "image is " + std::to_string(f.depth.width) + " x " + std::to_string(f.depth.height) +
                                    ", the camera says " + std::to_string(f.camera.width) + " x " +
                                    std::to_string(f.camera.height));
  const std::string rgb_path = dataset.rgb_path(scene.id, im_id);
  if (std::filesystem::exists(rgb_path)) {
    f.rgb = read_rgb_png(rgb_path);
    if (f.rgb.width != f.depth.width || f.rgb.height != f.depth.height)
      throw DataError(rgb_path, "colour and depth images differ in size");
  }
  derive_geometry(f);
  return f;
}

}  // namespace pose
