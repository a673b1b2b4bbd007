#pragma once
// The global refinement controller: bundle adjustment (bundle_adjustment.h)
// -> re-triangulation from the scene's tracks, or the filters
// (observation_filters.h) -> a final adjustment and filter.
#include <vector>

#include "mapper/scene/reconstruction.h"
#include "mapper/scene/scene.h"
#include "mapper/sfm/bundle_adjustment.h"
#include "mapper/sfm/triangulation.h"

namespace deepaat {

struct GlobalRefinementOptions {
  GlobalRefinementOptions();
  // Stops at 0.01 px of RMS change (set by the constructor; the struct's
  // own 1e-3 is for a lone adjustment): dogleg's Gauss-Newton steps take
  // the weak modes at once, so the looser stop gives the same poses.
  BundleAdjustmentOptions bundle_adjustment;
  TriangulationOptions triangulation;
  double max_reproj_error_px = 4.0;  // COLMAP's filter_max_reproj_error
  double min_tri_angle_deg = 1.5;    // COLMAP's filter_min_tri_angle
  // Rounds of (BA, re-triangulate or filter); a final BA + filter follows.
  int num_rounds = 1;
  // Print each BA's summary line (indented) as it completes, not only in
  // the returned summary: on large blocks a solve takes minutes.
  bool log_adjustments = false;

  // Throws InvalidOptionError (colmap_ext/util/option_check.h) naming the
  // first field with a bad value.
  void Check() const;
};

struct GlobalRefinementSummary {
  std::vector<BundleAdjustmentSummary> adjustments;
  size_t num_filtered_observations = 0;
  size_t num_filtered_points = 0;
  size_t num_retriangulated_points = 0;
  double time_s = 0.0;
};

// BA -> re-triangulate (from the scene's tracks, masked by `keep`, with
// the filter's thresholds; points need ids Point3DIdOfTrack, as
// TriangulateScene makes) -> BA -> filter. scene may be nullptr (a COLMAP
// model): then the model is filtered instead of re-triangulated and
// adjusted again. num_filtered_* count the filters run.
GlobalRefinementSummary RefineGlobally(const GlobalRefinementOptions& options, const Scene* scene,
                                       const ObservationMask* keep, const GpsPriors* gps,
                                       Reconstruction* model);

}  // namespace deepaat
