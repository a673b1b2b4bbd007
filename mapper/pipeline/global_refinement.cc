#include "mapper/pipeline/global_refinement.h"

#include <algorithm>

#include "colmap_ext/util/logging.h"
#include "colmap_ext/util/option_check.h"
#include "colmap_ext/util/timer.h"
#include "mapper/sfm/observation_filters.h"

namespace deepaat {

GlobalRefinementOptions::GlobalRefinementOptions() { bundle_adjustment.rms_tolerance_px = 0.01; }

GlobalRefinementSummary RefineGlobally(const GlobalRefinementOptions& options, const Scene* scene,
                                       const ObservationMask* keep, const GpsPriors* gps,
                                       Reconstruction* model) {
  const Timer timer;
  GlobalRefinementSummary summary;
  TriangulationOptions triangulation = options.triangulation;
  triangulation.max_reproj_error_px = options.max_reproj_error_px;
  triangulation.min_tri_angle_deg = options.min_tri_angle_deg;
  auto adjust = [&](const BundleAdjustmentOptions& bundle_adjustment) {
    summary.adjustments.push_back(BundleAdjust(bundle_adjustment, gps, model));
    if (options.log_adjustments) LOG(INFO) << "  " << summary.adjustments.back().ToString();
  };
  auto filter = [&] {
    summary.num_filtered_observations +=
        FilterObservationsByReprojError(options.max_reproj_error_px, model);
    summary.num_filtered_points +=
        FilterPointsByTriangulationAngle(options.min_tri_angle_deg, model);
  };
  // Every BA here is followed by a re-triangulation or the filter, and
  // both set the points' errors: the BA's own update would be discarded.
  BundleAdjustmentOptions final_adjustment = options.bundle_adjustment;
  final_adjustment.update_point_errors = false;
  // With a scene, a round's re-triangulation replaces every point (and
  // applies the filter's thresholds itself): refining the points outside
  // the BA's subset or filtering before it would be discarded work (0.2 s
  // of testerarm's 3 s BA).
  BundleAdjustmentOptions round_adjustment = final_adjustment;
  if (scene != nullptr) round_adjustment.refine_other_points = false;
  for (int round = 0; round < std::max(1, options.num_rounds); ++round) {
    adjust(round_adjustment);
    if (scene != nullptr) {
      summary.num_retriangulated_points =
          RetriangulateScene(*scene, keep, triangulation, model).num_points;
    } else {
      filter();
    }
  }
  adjust(final_adjustment);
  filter();
  summary.time_s = timer.ElapsedSeconds();
  return summary;
}

void GlobalRefinementOptions::Check() const {
  bundle_adjustment.Check();
  triangulation.Check();
  CheckOption(IsFiniteAbove(max_reproj_error_px, 0), max_reproj_error_px, "max_reproj_error_px",
              "> 0");
  CheckOption(IsFiniteAtLeast(min_tri_angle_deg, 0), min_tri_angle_deg, "min_tri_angle_deg",
              ">= 0");
  CheckOption(num_rounds >= 0, num_rounds, "num_rounds", ">= 0");
}

}  // namespace deepaat
