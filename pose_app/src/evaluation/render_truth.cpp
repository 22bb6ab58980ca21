#include "pose/render_truth.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "pose/render.hpp"
#include "pose/sensor.hpp"

namespace pose {

TruthRendering parse_truth_rendering(const std::string& what) {
  TruthRendering t;
  if (what == "none") return t;
  if (what == "depth" || what == "depth-sensor" || what == "both") t.depth = true;
  if (what == "depth-sensor") t.sensor = true;
  if (what == "colour" || what == "both") t.colour = true;
  if (!t.any()) throw std::invalid_argument("'" + what + "' is not none, depth, depth-sensor, colour or both");
  return t;
}

void render_truth(Frame& frame, const std::vector<GtInstance>& gt, const std::function<const Mesh&(int)>& mesh,
                  const std::function<const Image<std::uint8_t>*(int)>& visible, const TruthRendering& what,
                  unsigned seed) {
  if (!what.any()) return;
  const int W = frame.depth.width, H = frame.depth.height;
  const float scale = static_cast<float>(frame.camera.depth_scale);
  std::mt19937 rng(seed);
  for (const GtInstance& g : gt) {
    const Image<std::uint8_t>* mask = visible(g.obj_id);
    if (!mask || mask->pixels.size() != frame.depth.pixels.size()) continue;
    const Mesh& m = mesh(g.obj_id);
    RenderOptions ro;
    ro.coordinates = false;
    ro.ambient = 0.5f;  // even light: the vertex colours hold the light they were captured in
    ro.diffuse = 0.5f;
    const Rendering r = render(m, g.pose, frame.camera, ro);
    Image<std::uint8_t> chosen = filled_image(W, H, std::uint8_t{0});
    Image<float> depth = filled_image(W, H, 0.0f);
    for (std::size_t i = 0; i < chosen.pixels.size(); ++i) {
      chosen.pixels[i] = mask->pixels[i] && r.mask.pixels[i];
      depth.pixels[i] = chosen.pixels[i] ? r.depth.pixels[i] : static_cast<float>(frame.depth.pixels[i]) * scale;
    }
    if (what.depth && what.sensor) simulate_depth_sensor(depth, chosen, r.color, Image<float>{}, frame.camera, DepthSensorModel{}, rng);
    const bool coloured = what.colour && !frame.rgb.pixels.empty() && !m.colors.empty();
    for (std::size_t i = 0; i < chosen.pixels.size(); ++i) {
      if (!chosen.pixels[i]) continue;
      if (what.depth)
        frame.depth.pixels[i] = static_cast<std::uint16_t>(std::clamp(std::lround(depth.pixels[i] / scale), 0L, 65534L));
      if (coloured) frame.rgb.pixels[i] = r.color.pixels[i];
    }
  }
  derive_geometry(frame);
}

}  // namespace pose
