#pragma once
// The observations a bundle adjustment's joint problem takes from a model
// (bundle_adjustment.h: max_points_per_image, max_observations_per_point):
// a spread subset, so that a large block's problem stays small; the rest of
// the points are refined alone afterwards.
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "mapper/scene/reconstruction.h"
#include "mapper/sfm/bundle_adjustment.h"

namespace deepaat {

// One observation in the joint problem.
struct ProblemObservation {
  uint32_t point, image, point2D_idx;
};

// The observations of the joint problem. Points go long tracks first; a
// point is taken while one of its observations falls in a grid cell of its
// image that is still below its quota, and enters with those observations
// plus others spread along the track, at most max_observations_per_point
// (the Schur complement costs the square of that per point). Points not
// taken, or taken with part of their track, are flagged in `refine_alone`:
// they are refined afterwards with all observations and cameras fixed.
std::vector<ProblemObservation> SelectProblemObservations(
    const BundleAdjustmentOptions& options, const Reconstruction& model,
    const std::unordered_map<uint32_t, size_t>& image_position, std::vector<uint8_t>* refine_alone);

}  // namespace deepaat
