// Real background RGB-D frames: frames.json, the images, and their re-projection to a training camera.

#include "pose/backgrounds.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "data/json_fields.hpp"
#include "pose/error.hpp"

namespace pose {
namespace {

/// Depth in mm per raw value: "depth_unit": "mm" or a positive "depth_scale".
double depth_scale_of(const nlohmann::json& entry, const std::string& path, const std::string& where) {
  if (entry.contains("depth_scale")) {
    const double s = detail::number(entry, "depth_scale", path, where);
    if (!(s > 0 && std::isfinite(s))) throw DataError(path, where + "\"depth_scale\" must be positive");
    return s;
  }
  const std::string unit = detail::text(entry, "depth_unit", path, where);
  if (unit != "mm") throw DataError(path, where + "\"depth_unit\" is \"" + unit + "\"; only \"mm\" is known (or give depth_scale)");
  return 1.0;
}

/// The frame pixel on the ray of target pixel (u, v) under `view`, and the ray's direction in the frame's camera
/// (z = 1 there), or false when the ray points away from the frame's camera.
struct FrameRay {
  double x = 0, y = 0;  ///< frame pixel
  Eigen::Vector3d dir;  ///< frame-camera ray with z = 1
};

bool frame_ray(const BackgroundFrame& frame, const Camera& target, const BackgroundView& view, double u, double v,
               FrameRay& out) {
  Eigen::Vector3d r((u - target.cx) / target.fx, (v - target.cy) / target.fy, 1.0);
  if (view.mirror) r.x() = -r.x();
  const Eigen::Vector3d s = view.rotation.transpose() * r;
  if (!(s.z() > 1e-6)) return false;
  out.dir = s / s.z();
  out.x = frame.camera.fx * out.dir.x() + frame.camera.cx;
  out.y = frame.camera.fy * out.dir.y() + frame.camera.cy;
  return true;
}

}  // namespace

std::set<std::string> BackgroundSet::sources() const {
  std::set<std::string> s;
  for (const BackgroundFrame& f : frames) s.insert(f.source);
  return s;
}

BackgroundSet load_backgrounds(const std::string& dir, const std::set<std::string>& exclude) {
  BackgroundSet set;
  set.root = dir;
  const std::string path = dir + "/frames.json";
  const nlohmann::json j = detail::read_json(path);
  if (!j.is_array()) throw DataError(path, "expected an array of frames");
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string where = "frame " + std::to_string(i) + ": ";
    const nlohmann::json& e = j[i];
    BackgroundFrame f;
    f.name = detail::text(e, "rgb", path, where);
    const std::string depth_name = detail::text(e, "depth", path, where);
    f.source = f.name.substr(0, f.name.find('/'));
    if (exclude.count(f.source)) continue;
    f.camera.fx = detail::number(e, "fx", path, where);
    f.camera.fy = detail::number(e, "fy", path, where);
    f.camera.cx = detail::number(e, "cx", path, where);
    f.camera.cy = detail::number(e, "cy", path, where);
    f.camera.width = detail::integer(e, "width", path, where);
    f.camera.height = detail::integer(e, "height", path, where);
    if (!(f.camera.fx > 0 && f.camera.fy > 0 && std::isfinite(f.camera.fx) && std::isfinite(f.camera.fy) &&
          std::isfinite(f.camera.cx) && std::isfinite(f.camera.cy)) ||
        f.camera.width <= 0 || f.camera.height <= 0)
      throw DataError(path, where + "focal lengths and image size must be positive and finite");
    const double scale = depth_scale_of(e, path, where);
    const std::string rgb_path = dir + "/" + f.name, depth_path = dir + "/" + depth_name;
    f.rgb = read_rgb_png(rgb_path);
    const DepthImage raw = read_depth_png(depth_path);
    const auto check_size = [&](int w, int h, const std::string& file) {
      if (w != f.camera.width || h != f.camera.height)
        throw DataError(file, "image is " + std::to_string(w) + " x " + std::to_string(h) + ", frames.json says " +
                                  std::to_string(f.camera.width) + " x " + std::to_string(f.camera.height));
    };
    check_size(f.rgb.width, f.rgb.height, rgb_path);
    check_size(raw.width, raw.height, depth_path);
    f.depth = raw;
    for (std::uint16_t& d : f.depth.pixels) {
      if (d == 65535) d = 0;  // saturated: no measurement
      if (scale != 1.0 && d != 0) d = static_cast<std::uint16_t>(std::clamp(std::lround(d * scale), 0L, 65534L));
    }
    set.frames.push_back(std::move(f));
  }
  return set;
}

bool view_inside(const BackgroundFrame& frame, const Camera& target, const BackgroundView& view) {
  const double W = target.width - 1, H = target.height - 1;
  for (int k = 0; k <= 8; ++k)
    for (const auto& [u, v] : {std::pair{W * k / 8, 0.0}, {W * k / 8, H}, {0.0, H * k / 8}, {W, H * k / 8}}) {
      FrameRay r;
      if (!frame_ray(frame, target, view, u, v, r)) return false;
      if (r.x < -0.5 || r.y < -0.5 || r.x > frame.camera.width - 0.5 || r.y > frame.camera.height - 0.5) return false;
    }
  return true;
}

void view_background(const BackgroundFrame& frame, const Camera& target, const BackgroundView& view,
                     Image<float>& depth_mm, RgbImage& rgb) {
  const int W = target.width, H = target.height, FW = frame.camera.width, FH = frame.camera.height;
  depth_mm = filled_image(W, H, 0.0f);
  rgb = filled_image(W, H, Rgb{});
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      FrameRay r;
      if (!frame_ray(frame, target, view, u, v, r)) continue;
      if (r.x < -0.5 || r.y < -0.5 || r.x >= FW - 0.5 || r.y >= FH - 0.5) continue;
      // Depth: the nearest frame pixel, its point turned into the target camera (a z along the frame's ray).
      const int nx = std::clamp(static_cast<int>(std::lround(r.x)), 0, FW - 1);
      const int ny = std::clamp(static_cast<int>(std::lround(r.y)), 0, FH - 1);
      const std::uint16_t d = frame.depth.at(nx, ny);
      if (d != 0) {
        const Eigen::Vector3d p = view.rotation * (r.dir * static_cast<double>(d));
        if (p.z() > 0) depth_mm.at(u, v) = static_cast<float>(p.z() * view.scale);
      }
      // Colour: bilinear between the four frame pixels around the sample.
      const double fx = std::clamp(r.x, 0.0, FW - 1.0), fy = std::clamp(r.y, 0.0, FH - 1.0);
      const int x0 = std::min(static_cast<int>(fx), std::max(0, FW - 2)), y0 = std::min(static_cast<int>(fy), std::max(0, FH - 2));
      const int x1 = std::min(x0 + 1, FW - 1), y1 = std::min(y0 + 1, FH - 1);
      const double ax = fx - x0, ay = fy - y0;
      const Rgb &a = frame.rgb.at(x0, y0), &b = frame.rgb.at(x1, y0), &c = frame.rgb.at(x0, y1), &e = frame.rgb.at(x1, y1);
      const auto mix = [&](std::uint8_t p, std::uint8_t q, std::uint8_t s, std::uint8_t t) {
        const double m = (1 - ay) * ((1 - ax) * p + ax * q) + ay * ((1 - ax) * s + ax * t);
        return static_cast<std::uint8_t>(std::clamp(std::lround(m), 0L, 255L));
      };
      rgb.at(u, v) = Rgb{mix(a.r, b.r, c.r, e.r), mix(a.g, b.g, c.g, e.g), mix(a.b, b.b, c.b, e.b)};
    }
}

}  // namespace pose
