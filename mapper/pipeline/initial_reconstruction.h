#pragma once
// From initial poses to a first reconstruction that the global refinement
// can start from: every track triangulated from the initial poses with
// lenient checks (initial poses may be tens of pixels off), then coarse
// bundle adjustment rounds whose robust loss scale follows the current
// median error, each followed by re-triangulation, until the median
// reprojection error is small.
#include <vector>

#include "mapper/pipeline/pose_initializer.h"
#include "mapper/scene/reconstruction.h"
#include "mapper/sfm/bundle_adjustment.h"
#include "mapper/sfm/triangulation.h"

namespace deepaat {

struct InitialReconstructionOptions {
  InitialReconstructionOptions();
  TriangulationOptions triangulation;         // lenient thresholds
  BundleAdjustmentOptions bundle_adjustment;  // loss scale set per round
  int max_coarse_rounds = 4;
  // Only the triangulation: the global refinement starts from it (Check()
  // rejects a round count <= 0 without it).
  bool skip_coarse_adjustment = false;
  bool CoarseAdjustmentOn() const { return !skip_coarse_adjustment && max_coarse_rounds > 0; }
  // Coarse rounds stop once the median point error is below this, or when
  // a round improved it by less than min_relative_improvement (outlier
  // observations keep the median of per-point means above the noise).
  // 1.5 px is well inside the global refinement's 4 px filter; rounds
  // below it cost much and gain little.
  double target_median_error_px = 1.5;
  double min_relative_improvement = 0.2;
  double max_loss_scale_px = 64.0;
  // A round that starts from a median error above this holds the focal
  // length and distortion (0 = never): from a start a few degrees off, free
  // intrinsics can absorb the pose error and slide the block into a bogus
  // distortion that later rounds do not leave.
  double hold_intrinsics_above_px = 0.0;
  // The same for a scene whose cameras the pairs calibrated
  // (camera_calibration.h): those intrinsics already fit the images, and
  // from a start a few degrees off the coarse rounds trade them for the
  // pose errors.
  double hold_recalibrated_intrinsics_above_px = 16.0;

  // Throws InvalidOptionError (colmap_ext/util/option_check.h) naming the
  // first field with a bad value.
  void Check() const;
};

struct InitialReconstructionSummary {
  TriangulationStats triangulation;
  std::vector<BundleAdjustmentSummary> coarse_adjustments;
  double initial_median_error_px = 0.0;
  double final_median_error_px = 0.0;
  double triangulation_time_s = 0.0;
  double adjustment_time_s = 0.0;
};

// Median of the points' mean reprojection errors as stored (the
// triangulation stores them for the poses it used).
double MedianPointError(const Reconstruction& model);

// gps may be nullptr (no prior in the coarse rounds).
Reconstruction BuildInitialReconstruction(const Scene& scene, const InitialPoses& initial,
                                          const InitialReconstructionOptions& options,
                                          const GpsPriors* gps,
                                          InitialReconstructionSummary* summary);

}  // namespace deepaat
