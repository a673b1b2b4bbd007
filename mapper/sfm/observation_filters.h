#pragma once
// Observation and point filters on a SparseModel, as COLMAP's
// filter_max_reproj_error and filter_min_tri_angle.
#include <cstddef>

#include "colmap_ext/model.h"

namespace deepaat {

// Removes observations reprojecting worse than max_error_px and points left
// with fewer than 2 observations; returns the number of observations removed.
// The kept points' `error` fields are their kept observations' mean error.
size_t FilterObservationsByReprojError(double max_error_px, SparseModel* model);
// Removes points whose max pairwise triangulation angle is below
// min_angle_deg; returns the number of points removed.
size_t FilterPointsByTriangulationAngle(double min_angle_deg, SparseModel* model);

}  // namespace deepaat
