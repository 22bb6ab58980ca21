#include <algorithm>
#include <cmath>

#include "pose/render.hpp"

namespace pose {

namespace {

/// Sets `pixels` to W x H copies of `zero`: when it already has that size and is zero outside `box`, by clearing
/// `box` only.
template <class P>
void clear(std::vector<P>& pixels, int W, int H, bool outside_box_is_zero, const PixelBox& box, const P& zero) {
  const std::size_t n = static_cast<std::size_t>(W) * H;
  if (pixels.size() != n || !outside_box_is_zero) {
    pixels.assign(n, zero);
    return;
  }
  if (box.empty()) return;
  for (int y = box.y0; y <= box.y1; ++y) {
    const auto row = pixels.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(y) * W);
    std::fill(row + box.x0, row + box.x1 + 1, zero);
  }
}

/// A vertex on the image: pixel position, camera-frame depth (mm) and its reciprocal.
struct ScreenVertex {
  float x, y, z, inv_z;
};

/// Depth and mask only: what scoring renders, once per hypothesis. The vertices are projected into one 16-byte
/// record each, kept per thread, and a box pixel is tested once its depth is known: the LM-O models' faces cover 0.1
/// to 0.5 pixels each, so boxes are one or two pixels, whether one is inside is a coin toss, and testing that first,
/// before the division, was 10 to 20 % slower on the larger models. Masks are those of rasterise_attributes; depths
/// may differ from that path's in the last bit (the compiler fuses the same products differently).
void rasterise_depth(const Mesh& mesh, const Pose& pose, const Camera& camera, const RenderOptions& options,
                     PixelBox& covered, Rendering& r) {
  const Eigen::Matrix3f R = pose.R.cast<float>();
  const Eigen::Vector3f t = pose.t.cast<float>();
  thread_local std::vector<ScreenVertex> screen;
  screen.resize(mesh.vertices.size());
  for (std::size_t i = 0; i < screen.size(); ++i) {
    const Eigen::Vector3f c = R * mesh.vertices[i] + t;
    const float z = c.z();
    screen[i] = ScreenVertex{static_cast<float>(camera.fx * c.x() / z + camera.cx),
                             static_cast<float>(camera.fy * c.y() / z + camera.cy), z, 1.0f / z};
  }
  const int W = r.depth.width, H = r.depth.height;
  float* const depth = r.depth.pixels.data();
  std::uint8_t* const mask = r.mask.pixels.data();
  std::uint32_t* const face_of = options.face_ids ? r.face.pixels.data() : nullptr;
  for (std::size_t fi = 0; fi < mesh.faces.size(); ++fi) {
    const auto& f = mesh.faces[fi];
    const ScreenVertex &v0 = screen[f[0]], &v1 = screen[f[1]], &v2 = screen[f[2]];
    if (v0.z <= 1.0f || v1.z <= 1.0f || v2.z <= 1.0f) continue;  // behind or at the camera: skip (no clipping)
    const float area = (v1.x - v0.x) * (v2.y - v0.y) - (v2.x - v0.x) * (v1.y - v0.y);
    if (std::abs(area) < 1e-12f) continue;
    // With y pointing down the image, a face turned towards the camera has area < 0 when it is counter-clockwise
    // seen from outside.
    if (static_cast<float>(options.closed_orientation) * area > 0) continue;
    const int x0 = std::max(0, static_cast<int>(std::ceil(std::min({v0.x, v1.x, v2.x}))));
    const int x1 = std::min(W - 1, static_cast<int>(std::floor(std::max({v0.x, v1.x, v2.x}))));
    const int y0 = std::max(0, static_cast<int>(std::ceil(std::min({v0.y, v1.y, v2.y}))));
    const int y1 = std::min(H - 1, static_cast<int>(std::floor(std::max({v0.y, v1.y, v2.y}))));
    if (x0 > x1 || y0 > y1) continue;
    covered.x0 = std::min(covered.x0, x0);  // the face's box: a superset of the pixels it covers
    covered.y0 = std::min(covered.y0, y0);
    covered.x1 = std::max(covered.x1, x1);
    covered.y1 = std::max(covered.y1, y1);
    const float inv_area = 1.0f / area;
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        const float px = static_cast<float>(x), py = static_cast<float>(y);
        // Barycentric weights from edge functions (either winding).
        const float w0 = ((v1.x - px) * (v2.y - py) - (v2.x - px) * (v1.y - py)) * inv_area;
        const float w1 = ((v2.x - px) * (v0.y - py) - (v0.x - px) * (v2.y - py)) * inv_area;
        const float w2 = 1.0f - w0 - w1;
        const float z = 1.0f / (w0 * v0.inv_z + w1 * v1.inv_z + w2 * v2.inv_z);
        const std::size_t k = static_cast<std::size_t>(y) * W + x;
        // Inside the face and nearer than what is there (negations, so that a NaN counts as in the other path).
        if (!(!(w0 < 0) & !(w1 < 0) & !(w2 < 0) & (!mask[k] | !(z >= depth[k])))) continue;
        depth[k] = z;
        mask[k] = 1;
        if (face_of) face_of[k] = static_cast<std::uint32_t>(fi);
      }
    }
  }
}

/// With object coordinates or colour: the general path, kept apart from the depth-only one so that the speed-ups
/// of that path (which may change depths in their last bit) never change a training scene.
void rasterise_attributes(const Mesh& mesh, const Pose& pose, const Camera& camera, const RenderOptions& options,
                          PixelBox& covered, Rendering& r) {
  const int W = camera.width, H = camera.height;
  // Vertices in the camera frame and on the image.
  const Eigen::Matrix3f R = pose.R.cast<float>();
  const Eigen::Vector3f t = pose.t.cast<float>();
  std::vector<Eigen::Vector3f> cam(mesh.vertices.size());
  std::vector<Eigen::Vector2f> img(mesh.vertices.size());
  for (std::size_t i = 0; i < cam.size(); ++i) {
    cam[i] = R * mesh.vertices[i] + t;
    const float z = cam[i].z();
    img[i] = Eigen::Vector2f(static_cast<float>(camera.fx * cam[i].x() / z + camera.cx),
                             static_cast<float>(camera.fy * cam[i].y() / z + camera.cy));
  }
  const bool have_normals = mesh.normals.size() == mesh.vertices.size();
  const bool have_colors = mesh.colors.size() == mesh.vertices.size();
  const Eigen::Vector3f light = options.light_direction.normalized();
  std::vector<float> shade;
  if (options.color) {
    shade.resize(mesh.vertices.size(), 1.0f);
    if (have_normals)
      for (std::size_t i = 0; i < shade.size(); ++i)
        shade[i] = options.ambient + options.diffuse * std::max(0.0f, (R * mesh.normals[i]).normalized().dot(light));
  }

  for (std::size_t fi = 0; fi < mesh.faces.size(); ++fi) {
    const auto& f = mesh.faces[fi];
    const Eigen::Vector3f &c0 = cam[f[0]], &c1 = cam[f[1]], &c2 = cam[f[2]];
    if (c0.z() <= 1.0f || c1.z() <= 1.0f || c2.z() <= 1.0f) continue;  // behind or at the camera: skip (no clipping)
    const Eigen::Vector2f &p0 = img[f[0]], &p1 = img[f[1]], &p2 = img[f[2]];
    const float area = (p1.x() - p0.x()) * (p2.y() - p0.y()) - (p2.x() - p0.x()) * (p1.y() - p0.y());
    if (std::abs(area) < 1e-12f) continue;
    if (static_cast<float>(options.closed_orientation) * area > 0) continue;  // turned away (see rasterise_depth)
    const int x0 = std::max(0, static_cast<int>(std::ceil(std::min({p0.x(), p1.x(), p2.x()}))));
    const int x1 = std::min(W - 1, static_cast<int>(std::floor(std::max({p0.x(), p1.x(), p2.x()}))));
    const int y0 = std::max(0, static_cast<int>(std::ceil(std::min({p0.y(), p1.y(), p2.y()}))));
    const int y1 = std::min(H - 1, static_cast<int>(std::floor(std::max({p0.y(), p1.y(), p2.y()}))));
    if (x0 > x1 || y0 > y1) continue;
    covered.x0 = std::min(covered.x0, x0);  // the face's box: a superset of the pixels it covers
    covered.y0 = std::min(covered.y0, y0);
    covered.x1 = std::max(covered.x1, x1);
    covered.y1 = std::max(covered.y1, y1);
    const float iz0 = 1.0f / c0.z(), iz1 = 1.0f / c1.z(), iz2 = 1.0f / c2.z();
    const float inv_area = 1.0f / area;
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        const float px = static_cast<float>(x), py = static_cast<float>(y);
        // Barycentric weights from edge functions (either winding).
        const float w0 = ((p1.x() - px) * (p2.y() - py) - (p2.x() - px) * (p1.y() - py)) * inv_area;
        const float w1 = ((p2.x() - px) * (p0.y() - py) - (p0.x() - px) * (p2.y() - py)) * inv_area;
        const float w2 = 1.0f - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const float iz = w0 * iz0 + w1 * iz1 + w2 * iz2;
        const float z = 1.0f / iz;
        const std::size_t k = static_cast<std::size_t>(y) * W + x;
        if (r.mask.pixels[k] && z >= r.depth.pixels[k]) continue;
        r.depth.pixels[k] = z;
        r.mask.pixels[k] = 1;
        if (options.face_ids) r.face.pixels[k] = static_cast<std::uint32_t>(fi);
        // Perspective-correct weights.
        const float a0 = w0 * iz0 * z, a1 = w1 * iz1 * z, a2 = w2 * iz2 * z;
        if (options.coordinates)
          r.coordinates.pixels[k] = a0 * mesh.vertices[f[0]] + a1 * mesh.vertices[f[1]] + a2 * mesh.vertices[f[2]];
        if (options.color) {
          const float s = a0 * shade[f[0]] + a1 * shade[f[1]] + a2 * shade[f[2]];
          float rgb[3];
          for (int ch = 0; ch < 3; ++ch) {
            const float c = have_colors ? a0 * mesh.colors[f[0]][ch] + a1 * mesh.colors[f[1]][ch] + a2 * mesh.colors[f[2]][ch]
                                        : 180.0f;
            rgb[ch] = std::clamp(c * s, 0.0f, 255.0f);
          }
          r.color.pixels[k] = Rgb{static_cast<std::uint8_t>(rgb[0]), static_cast<std::uint8_t>(rgb[1]),
                                  static_cast<std::uint8_t>(rgb[2])};
        }
      }
    }
  }
}

}  // namespace

Rendering render(const Mesh& mesh, const Pose& pose, const Camera& camera, const RenderOptions& options) {
  Rendering r;
  render_into(mesh, pose, camera, options, r);
  return r;
}

void render_into(const Mesh& mesh, const Pose& pose, const Camera& camera, const RenderOptions& options, Rendering& r) {
  const int W = camera.width, H = camera.height;
  // The buffers are zero outside r.covered if the last rendering into them had this size (render_into keeps that
  // true); a box out of range means they came from elsewhere.
  const bool same_size = r.depth.width == W && r.depth.height == H && r.mask.width == W && r.mask.height == H;
  const PixelBox& last = r.covered;
  const bool box_valid = last.empty() || (last.x0 >= 0 && last.y0 >= 0 && last.x1 < W && last.y1 < H);
  const bool reuse = same_size && box_valid;
  clear(r.depth.pixels, W, H, reuse, last, 0.0f);
  clear(r.mask.pixels, W, H, reuse, last, std::uint8_t{0});
  // An attribute not asked for is emptied, so a buffer of the full size was filled by the last rendering.
  if (options.coordinates)
    clear(r.coordinates.pixels, W, H, reuse, last, Eigen::Vector3f::Zero().eval());
  else
    r.coordinates.pixels.clear();
  if (options.color)
    clear(r.color.pixels, W, H, reuse, last, Rgb{});
  else
    r.color.pixels.clear();
  // Face indices are read only where the mask is set, which the rasterisers write together: no clearing.
  if (options.face_ids)
    r.face.pixels.resize(static_cast<std::size_t>(W) * static_cast<std::size_t>(H));
  else
    r.face.pixels.clear();
  r.depth.width = r.mask.width = r.coordinates.width = r.color.width = r.face.width = W;
  r.depth.height = r.mask.height = r.coordinates.height = r.color.height = r.face.height = H;
  PixelBox covered{W, H, -1, -1};

  if (options.coordinates || options.color)
    rasterise_attributes(mesh, pose, camera, options, covered, r);
  else
    rasterise_depth(mesh, pose, camera, options, covered, r);
  r.covered = covered.empty() ? PixelBox{} : covered;
}

}  // namespace pose
