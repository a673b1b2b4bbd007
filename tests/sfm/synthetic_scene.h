#pragma once
// A synthetic nadir survey for the geometry tests: a grid of cameras (strips
// flown in alternating directions) over a bumpy terrain, points observed
// with Gaussian pixel noise. Self-contained (no dependency on mapper/sim).
#include <gtest/gtest.h>

#include <cstdint>

#include "mapper/scene/reconstruction.h"
#include "mapper/scene/scene.h"
#include "mapper/sfm/bundle_adjustment.h"
#include "mapper/sfm/triangulation.h"

namespace deepaat::test {

struct SyntheticSceneOptions {
  int num_strips = 5;
  int images_per_strip = 6;
  double spacing_m = 30.0;  // between images and between strips
  double altitude_m = 100.0;
  double terrain_amplitude_m = 8.0;
  // Cameras pitched forward / backward by this much in turn (0: nadir). A
  // pure nadir block cannot separate focal length from flying height.
  double tilt_deg = 0.0;
  int num_points = 3000;
  double noise_px = 0.5;
  int num_distractors_per_image = 50;  // keypoints in no track
  uint64_t seed = 7;
};

struct SyntheticScene {
  Scene scene;                   // noisy keypoints, one track per point
  Reconstruction ground_truth;   // true poses, cameras, points (ids Point3DIdOfTrack)
  std::vector<ImagePose> poses;  // true poses, indexed like scene.images
  GpsPriors true_centers;        // image_id -> true camera centre (as a prior)
};

SyntheticScene MakeSyntheticScene(const SyntheticSceneOptions& options);

// Copy of `model` with every pose rotated by about rotation_deg around a
// random axis and moved by about translation_m, and every point moved by
// about point_m (Gaussian, deterministic in `seed`).
Reconstruction PerturbModel(const Reconstruction& model, double rotation_deg, double translation_m,
                            double point_m, uint64_t seed);

// A test fixture on the synthetic survey with tilted views (as many UAV
// surveys fly), which make the focal length observable.
class TiltedSyntheticSceneTest : public ::testing::Test {
 protected:
  void SetUp() override {
    SyntheticSceneOptions options;
    options.tilt_deg = 10.0;
    synthetic_ = MakeSyntheticScene(options);
  }
  SyntheticScene synthetic_;
};

}  // namespace deepaat::test
