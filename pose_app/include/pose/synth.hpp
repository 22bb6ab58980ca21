#pragma once
// Synthetic scenes in the BOP format, from a source dataset's models and camera, deterministic by seed:
//   lmo-poses  the source's test scene 2 ground-truth poses (all its frames: LM-O's real occlusion patterns), on a
//              supporting plane with random box and cylinder clutter;
//   random     one scene of random object poses, with clutter placed in front of the objects until roughly the
//              requested fraction of each object is hidden;
//   tabletop   objects standing upright on a tiled desk with clutter, seen from the upper hemisphere, occluded as in
//              random, colour through a camera model;
//   composite  the objects rendered into real RGB-D frames (pose/composite.hpp; the forest's training scenes).
// For the rendered kinds depth is noisy like a structured-light sensor (sigma = noise_k z^2, 1 mm quantisation, missing at depth edges and
// grazing angles); colour is the models' vertex colour under a random light. Alongside the BOP files each frame gets
// the ground truth the CRF needs: mask_visib/IIIIII_KKKKKK.png (visible pixels, 8-bit) and
// coords/IIIIII_KKKKKK.png (object coordinates at the visible pixels: a 16-bit grey PNG 3 W wide whose pixel
// (3x + k, y) is 1 + (c_k - min_k) x 10, i.e. 0.1 mm steps from the models_info min corner; 0 where not visible).

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <set>
#include <string>

#include "pose/composite.hpp"
#include "pose/image.hpp"

namespace pose {

struct SynthParams {
  std::string source;     ///< source BOP dataset (models, models_info, camera; scene 2 for lmo-poses)
  std::string out;        ///< output dataset directory
  std::string kind = "lmo-poses";  ///< lmo-poses, random, tabletop or composite
  int frames = 0;         ///< 0: all of the source scene (lmo-poses) / 50 (random)
  double occlusion = 0.3; ///< random, tabletop: target hidden fraction
  unsigned seed = 1;
  double noise_k = 1.5e-6;  ///< depth noise sigma = noise_k z^2 (mm)
  std::string backgrounds;  ///< composite: folder of real background frames (pose/backgrounds.hpp)
  std::set<std::string> exclude_backgrounds;  ///< composite: background sources left out
  CompositeParams composite;
};

/// The seed of composite scene `index` of a run seeded `seed` (the forest's training and `synth` agree on it).
unsigned composite_seed(unsigned seed, unsigned index);

/// Reads a coords/ image back; `mask` (optional) gets 1 at the pixels that hold a coordinate.
Image<Eigen::Vector3f> read_coords_png(const std::string& path, const Eigen::Vector3d& min, Image<std::uint8_t>* mask = nullptr);

/// Writes the dataset; `progress(done, total)` is called after each frame. Returns the number of frames written.
int synthesize(const SynthParams& params, const std::function<void(int, int)>& progress = {});

}  // namespace pose
