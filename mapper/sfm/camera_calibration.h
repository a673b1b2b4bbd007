#pragma once
// Radial distortion of the scene's cameras from their pairs, without any
// pose (as GLOMAP's view-graph calibration does for focal lengths). COLMAP's
// feature extractor writes k = 0 when nothing calibrates the lens, and every
// later stage -- the pairs' rotations of the classical start and of the
// rotation guard, the network's K^-1 inputs, the first triangulation -- sees
// the images through the scene's cameras. On a wide lens that is degrees:
// a simulated 90-degree survey (true k = -0.054) had its pairs 3.3 deg off
// through k = 0 and 0.55 deg through the true k, and the BA slid from that
// start into a bogus focal length (no model) where `colmap mapper`
// registered every image. The mapper calibrates after a run that lost most
// of its images and keeps the better run (mapper.h): on blocks that work the
// fit moved models by little either way and cost up to 2.6 s of pair refits.
//
// A camera whose radial terms are all 0 (SIMPLE_RADIAL or RADIAL) takes the
// k1 that best fits the epipolar geometry of its strongest pairs (robust
// Sampson distance, each pair's relative pose refitted with it), unless it
// fits worse than k = 0; any other camera is kept as the database has it.
// Focal length and principal point stay: pairs of a near-nadir survey hardly
// fix them, and the BA refines all three.
#include <cstdint>
#include <string>
#include <vector>

#include "mapper/scene/scene.h"

namespace deepaat {

struct CameraCalibrationOptions {
  bool skip = false;
  // The mapper calibrates after a run that registered fewer than this
  // fraction of its initialised images.
  double min_registered_fraction = 0.9;
  int max_pairs = 60;              // strongest pairs of a camera (one per image at most)
  int max_matches_per_pair = 150;  // spread evenly over the pair's common tracks
  int min_pair_matches = 50;
  double loss_scale_px = 2.0;  // Cauchy scale of the Sampson distance
  // k1 is taken when the pairs' median Sampson distance with it is at most
  // this fraction of the median with k1 = 0 (the keep-the-better run decides
  // the rest).
  double max_error_ratio = 1.0;
  int num_threads = -1;

  // Throws InvalidOptionError (colmap_ext/util/option_check.h) naming the
  // first field with a bad value.
  void Check() const;
};

struct CameraCalibration {
  uint32_t camera_id = 0;
  int num_pairs = 0;
  double k_estimated = 0.0;
  double median_error_px_before = 0.0;  // pairs' median Sampson distance, k1 = 0
  double median_error_px_after = 0.0;   // with k_estimated
  bool applied = false;                 // the camera's k1 is now k_estimated
};

// "camera 1: k = -0.049 from 60 pairs, ..." (the log's line).
std::string FormatCameraCalibration(const CameraCalibration& calibration);

// Calibrates the eligible cameras of `scene` in place (and marks them in
// Scene::cameras_recalibrated); one entry per camera that was eligible and
// had enough pairs.
std::vector<CameraCalibration> CalibrateRadialDistortion(const CameraCalibrationOptions& options,
                                                         Scene* scene);

}  // namespace deepaat
