#pragma once
// What an RGB-D sensor does to a rendered scene, so that training pixels of rendered objects look like a real
// sensor's: structured-light depth (Kinect v1, Xtion, PrimeSense; active stereo behaves alike) and a colour camera.
// Only the pixels a rendering produced are changed; pixels of real frames keep what their sensor measured.
//
// Depth, per rendered pixel with clean depth z (mm):
//   disparity    d = fb / z (fb = focal length x baseline, px mm); Gaussian noise of sigma_d px on d, then
//                quantisation to steps of disparity_step px: the error grows with z^2 (2.9 mm at 1 m for Kinect v1)
//   lateral      within two pixels of a depth edge, the depth of a random pixel up to lateral_px away (edges wander)
//   shadows      a pixel the projector cannot see (another point nearer the projector on the same epipolar row,
//                projector baseline fb / fx mm to one side) has no depth; only where the pixel or what hides it is
//                rendered
//   missing      at depth edges with probability edge_dropout; on dark surfaces (albedo luminance < dark_luminance)
//                with probability dark_dropout; on saturated highlights with probability 0.5; at grazing angles
//                (|cos| < grazing_cos); and speckle at random
// Colour: per-pixel Phong shading of the albedo under a random light (ambient, diffuse, specular highlight of random
// shininess, light tint), the camera's response (gain per channel, gamma), blur of the object layer with soft edges
// into the background, and sensor noise.

#include <cstdint>
#include <random>

#include "pose/geometry.hpp"
#include "pose/image.hpp"

namespace pose {

struct DepthSensorModel {
  double fb = 43500;              ///< focal length x baseline, px mm (Kinect v1: 580 px x 75 mm)
  double sigma_d = 0.07;          ///< disparity noise, px
  double disparity_step = 0.125;  ///< quantisation of the disparity, px (0: none)
  int projector_side = 1;         ///< +1: projector at +x of the depth camera (shadows left of objects), -1: at -x
  double lateral_px = 1.0;
  double edge_dropout = 0.4;
  double dark_luminance = 30, dark_dropout = 0.8;
  double grazing_cos = 0.15;
  double speckle = 0.002;
};

/// A sensor drawn at random around the structured-light sensors of the background frames (Kinect v1 to RealSense).
DepthSensorModel random_depth_sensor(std::mt19937& rng);

/// Replaces `depth` (mm, 0 = none) at the pixels where `rendered` is non-zero by what the sensor measures there.
/// `albedo` (the rendered surfaces' colour before lighting) and `highlight` (per pixel the specular intensity in
/// [0, 1], may be empty) drive the dropouts on dark and shiny surfaces.
void simulate_depth_sensor(Image<float>& depth, const Image<std::uint8_t>& rendered, const RgbImage& albedo,
                           const Image<float>& highlight, const Camera& camera, const DepthSensorModel& model,
                           std::mt19937& rng);

struct LightModel {
  float light[3] = {0.0f, 0.0f, -1.0f};  ///< towards the light, camera frame, unit
  float tint[3] = {1.0f, 1.0f, 1.0f};    ///< light colour
  float ambient = 0.4f, diffuse = 0.6f, specular = 0.2f, shininess = 20.0f;
};
LightModel random_light(std::mt19937& rng);

/// Shades `albedo` at the rendered pixels with unit `normals` (camera frame, towards the camera) under `light`:
/// colour = albedo x tint x (ambient + diffuse max(0, n.l)) + 255 tint specular max(0, n.h)^shininess, h the half
/// vector between the light and the view direction. `highlight` gets the specular term.
void shade(const RgbImage& albedo, const Image<Eigen::Vector3f>& normals, const Image<Eigen::Vector3f>& points,
           const Image<std::uint8_t>& rendered, const LightModel& light, RgbImage& out, Image<float>& highlight);

struct ColourCameraModel {
  float gain[3] = {1.0f, 1.0f, 1.0f};
  float gamma = 1.0f;
  float blur_sigma = 0.7f;  ///< px, of the rendered layer
  float noise_sigma = 3.0f;
};
ColourCameraModel random_colour_camera(std::mt19937& rng);

/// Composes the rendered layer onto `image`: the layer (colour at pixels where `rendered`) goes through the gain
/// and gamma, is blurred together with its mask so that its edges blend into what lies behind, and gets noise.
void compose_rendered_layer(RgbImage& image, const RgbImage& layer, const Image<std::uint8_t>& rendered,
                            const ColourCameraModel& camera, std::mt19937& rng);

}  // namespace pose
