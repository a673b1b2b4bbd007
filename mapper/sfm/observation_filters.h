#pragma once
// Observation and point filters on a Reconstruction, as COLMAP's
// filter_max_reproj_error and filter_min_tri_angle.
#include <cstddef>

#include "mapper/scene/reconstruction.h"

namespace deepaat {

// Removes observations reprojecting worse than max_error_px and points left
// with fewer than 2 observations; returns the number of observations removed.
// The kept points' `error` fields are their kept observations' mean error.
size_t FilterObservationsByReprojError(double max_error_px, Reconstruction* model);
// Removes points whose max pairwise triangulation angle is below
// min_angle_deg; returns the number of points removed.
size_t FilterPointsByTriangulationAngle(double min_angle_deg, Reconstruction* model);

}  // namespace deepaat
