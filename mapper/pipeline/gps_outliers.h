#pragma once
// GPS outliers judged by the images. After the first global adjustment
// every image with a GPS prior is resected from the points the block
// triangulated (resection.h): where its own observations put it, whatever
// pose the start and the prior gave it. Those centres are tied to the GPS
// by a robust similarity (least median of squares, refitted on its
// inliers), and an image whose GPS is further from its centre than the
// block's own scale of residuals allows (median + mad_factor x 1.4826 x
// MAD, at least min_threshold_m) is a GPS outlier: its prior is dropped, it
// takes the resected pose (a start at the wrong GPS is a local minimum the
// adjustment does not leave), the model is carried into the GPS frame by
// the robust similarity (the outliers' pull can shrink and shift a block
// by tens of percent, which the remaining priors alone pull back too
// slowly for the adjustment's stop), re-triangulated and adjusted again.
// Repeated while a round finds new outliers.
#include <string>
#include <vector>

#include "mapper/pipeline/global_refinement.h"
#include "mapper/pipeline/mapper_report.h"
#include "mapper/scene/scene.h"
#include "mapper/sfm/resection.h"
#include "mapper/sfm/similarity_alignment.h"

namespace deepaat {

struct GpsOutlierOptions {
  bool skip = false;  // keep every prior (as before this stage existed)
  // Residuals of good fixes on the simulated single-point GPS (1-2 m
  // horizontal, 2-4 m vertical drift around the fitted similarity) have a
  // MAD of about 1 m: 5 robust sigmas above the median is ~8 m, the floor
  // keeps a block with a very tight GPS from naming its ordinary noise.
  double mad_factor = 5.0;
  double min_threshold_m = 10.0;
  int max_rounds = 3;
  // The re-adjustments' RMS stop (BundleAdjustmentOptions::rms_tolerance_px;
  // 0: Ceres' own tolerances). The block relaxes from the shape the wrong
  // priors bent it into along weak modes that change the RMS little per
  // iteration, which the mapper's 0.01 px stop cuts short
  // (docs/benchmarks.md); it costs BA time only when outliers were found.
  double readjustment_rms_tolerance_px = 0.0;
  ResectionOptions resection;

  // Throws InvalidOptionError (colmap_ext/util/option_check.h) naming the
  // first field with a bad value.
  void Check() const;
};

// GpsOutlier (mapper_report.h): residual_m = |GPS - observation-placed
// centre| after the similarity.

// One round's judgement of the block's residuals.
struct GpsResidualJudgement {
  std::vector<double> residual_m;  // per input pair
  std::vector<char> outlier;       // per input pair
  double median_m = 0.0, mad_m = 0.0, threshold_m = 0.0;
  Sim3 centers_to_gps;  // the robust fit the residuals are measured after
  bool valid = false;   // false: fewer than 3 pairs or no similarity
};

// Compares observation-placed `centers` with `gps` (same order).
GpsResidualJudgement JudgeGpsResiduals(const GpsOutlierOptions& options,
                                       const std::vector<Eigen::Vector3d>& centers,
                                       const std::vector<Eigen::Vector3d>& gps);

struct GpsOutlierSummary {
  std::vector<GpsOutlier> outliers;  // in the order they were found
  GpsResidualJudgement last_round;   // the final round's figures
  int num_rounds = 0;
  std::vector<BundleAdjustmentSummary> adjustments;  // of the re-adjustments
};

// Finds the outliers of `gps` (removed from it), re-places those images
// by resection and re-runs the global refinement (scene tracks masked by
// `keep`, may be nullptr) on `model`. Logs each outlier.
GpsOutlierSummary RemoveGpsOutliers(const GpsOutlierOptions& options,
                                    const GlobalRefinementOptions& refinement, const Scene& scene,
                                    const ObservationMask* keep, GpsPriors* gps,
                                    Reconstruction* model);

}  // namespace deepaat
