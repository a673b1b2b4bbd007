#pragma once
// Rotations of a cluster's images from its pairs' relative poses
// (relative_pose.h), for initialisations that have GPS centres but no
// reliable rotations: propagated along a maximum spanning tree, refined by
// robust chordal averaging, and finally rotated into ENU by aligning the
// pairs' translation directions with their GPS baselines (plus a weak
// "views look down" prior for single-strip blocks).
#include <Eigen/Core>
#include <vector>

#include "colmap_ext/geometry/pose.h"
#include "mapper/scene/scene.h"
#include "mapper/sfm/relative_pose.h"

namespace deepaat {

struct RotationAveragingOptions {
  RelativePoseOptions relative_pose;  // the pairs' poses it averages
  int num_refinement_iterations = 10;
  double max_residual_deg = 10.0;   // edges disagreeing more are ignored
  double min_gps_baseline_m = 1.0;  // pairs shorter than this do not align
  double down_prior_weight = 0.05;  // relative to the baseline directions

  // Throws InvalidOptionError (colmap_ext/util/option_check.h) naming the
  // first field with a bad value.
  void Check() const;
};

// World(ENU)->camera rotations for `cluster` (scene image indices) from its
// relative poses, and per image the connected set of pairs it was averaged
// in: `component[k]` is -1 for images no pair reached (their rotation is
// left at `fallback[k]`). Each component is rotated into ENU on its own.
void AverageClusterRotations(const Scene& scene, const std::vector<uint32_t>& cluster,
                             const std::vector<RelativePose>& edges,
                             const RotationAveragingOptions& options,
                             const std::vector<Eigen::Matrix3d>& fallback,
                             std::vector<Eigen::Matrix3d>* rotations, std::vector<int>* component);

}  // namespace deepaat
