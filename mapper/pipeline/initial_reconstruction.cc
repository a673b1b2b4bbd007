#include "mapper/pipeline/initial_reconstruction.h"

#include <algorithm>
#include <cstdio>

#include "colmap_ext/util/logging.h"
#include "colmap_ext/util/math.h"
#include "colmap_ext/util/option_check.h"
#include "colmap_ext/util/timer.h"

namespace deepaat {
namespace {

// The median error above which a coarse round holds the intrinsics: the
// lower of the set thresholds (0 = none).
double HoldIntrinsicsAbove(const Scene& scene, const InitialReconstructionOptions& options) {
  double threshold = options.hold_intrinsics_above_px;
  const bool recalibrated =
      std::any_of(scene.cameras_recalibrated.begin(), scene.cameras_recalibrated.end(),
                  [](char flag) { return flag != 0; });
  if (recalibrated && options.hold_recalibrated_intrinsics_above_px > 0) {
    const double other = options.hold_recalibrated_intrinsics_above_px;
    threshold = threshold > 0 ? std::min(threshold, other) : other;
  }
  return threshold;
}

}  // namespace

InitialReconstructionOptions::InitialReconstructionOptions() {
  triangulation.max_reproj_error_px = 1e4;
  triangulation.min_tri_angle_deg = 1.0;
  triangulation.robust = false;
  // The coarse rounds only bring the poses within a pixel or two of the
  // global BA's basin: a smaller subset and a looser stop (the global BA
  // converges fully).
  bundle_adjustment.max_points_per_image = 80;
  bundle_adjustment.max_observations_per_point = 6;
  bundle_adjustment.rms_tolerance_px = 0.02;
  // Each round re-triangulates every track after its BA.
  bundle_adjustment.refine_other_points = false;
  bundle_adjustment.update_point_errors = false;
}

double MedianPointError(const Reconstruction& model) {
  std::vector<double> errors;
  errors.reserve(model.points3D.size());
  for (const Point3D& point : model.points3D) errors.push_back(point.error);
  if (errors.empty()) return 0.0;
  return Median(std::move(errors));
}

Reconstruction BuildInitialReconstruction(const Scene& scene, const InitialPoses& initial,
                                          const InitialReconstructionOptions& options,
                                          const GpsPriors* gps,
                                          InitialReconstructionSummary* summary) {
  Timer timer;
  Reconstruction model = TriangulateScene(scene, initial.poses, &initial.keep,
                                          options.triangulation, &summary->triangulation);
  summary->triangulation_time_s += timer.ElapsedSeconds();
  summary->initial_median_error_px = summary->final_median_error_px = MedianPointError(model);
  char line[160];
  std::snprintf(line, sizeof(line),
                "  initial triangulation: %zu points, %zu observations, median error %.2f px",
                summary->triangulation.num_points, summary->triangulation.num_observations,
                summary->initial_median_error_px);
  LOG(INFO) << line;
  if (!options.CoarseAdjustmentOn()) return model;

  for (int round = 0; round < options.max_coarse_rounds; ++round) {
    if (summary->final_median_error_px <= options.target_median_error_px) break;
    if (model.points3D.empty()) break;
    BundleAdjustmentOptions ba = options.bundle_adjustment;
    ba.loss_scale_px = std::clamp(summary->final_median_error_px, 1.0, options.max_loss_scale_px);
    const double hold_above = HoldIntrinsicsAbove(scene, options);
    if (hold_above > 0 && summary->final_median_error_px > hold_above) {
      ba.refine_focal_length = ba.refine_extra_params = ba.refine_principal_point = false;
    }
    timer.Restart();
    const BundleAdjustmentSummary adjusted = BundleAdjust(ba, gps, &model);
    summary->adjustment_time_s += timer.ElapsedSeconds();
    summary->coarse_adjustments.push_back(adjusted);
    timer.Restart();
    RetriangulateScene(scene, &initial.keep, options.triangulation, &model);
    summary->triangulation_time_s += timer.ElapsedSeconds();
    const double previous = summary->final_median_error_px;
    summary->final_median_error_px = MedianPointError(model);
    std::snprintf(line, sizeof(line), "  coarse BA round %d (loss scale %.1f px): ", round + 1,
                  ba.loss_scale_px);
    char error[64];
    std::snprintf(error, sizeof(error), "; median error %.2f px", summary->final_median_error_px);
    LOG(INFO) << line << adjusted.ToString() << error;
    if (!adjusted.success ||
        summary->final_median_error_px > (1.0 - options.min_relative_improvement) * previous) {
      break;
    }
  }
  return model;
}

void InitialReconstructionOptions::Check() const {
  triangulation.Check();
  bundle_adjustment.Check();
  CheckOption(skip_coarse_adjustment || max_coarse_rounds >= 1, max_coarse_rounds,
              "max_coarse_rounds", ">= 1; skip_coarse_adjustment turns the rounds off");
  CheckOption(IsFiniteAtLeast(target_median_error_px, 0), target_median_error_px,
              "target_median_error_px", ">= 0");
  CheckOption(IsFiniteAtLeast(min_relative_improvement, 0), min_relative_improvement,
              "min_relative_improvement", ">= 0");
  CheckOption(IsFiniteAbove(max_loss_scale_px, 0), max_loss_scale_px, "max_loss_scale_px", "> 0");
  CheckOption(IsFiniteAtLeast(hold_intrinsics_above_px, 0), hold_intrinsics_above_px,
              "hold_intrinsics_above_px", ">= 0 (0: never)");
  CheckOption(IsFiniteAtLeast(hold_recalibrated_intrinsics_above_px, 0),
              hold_recalibrated_intrinsics_above_px, "hold_recalibrated_intrinsics_above_px",
              ">= 0 (0: never)");
}

}  // namespace deepaat
