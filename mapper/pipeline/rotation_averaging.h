#pragma once
// Rotations of a cluster's images from its verified pairs, for
// initialisations that have GPS centres but no reliable rotations:
// relative rotations and translation directions per pair (essential matrix
// by RANSAC on the pair's track correspondences, cheirality by
// recoverPose), propagated along a maximum spanning tree, refined by
// robust chordal averaging, and finally rotated into ENU by aligning the
// pairs' translation directions with their GPS baselines (plus a weak
// "views look down" prior for single-strip blocks).
#include <Eigen/Core>
#include <vector>

#include "mapper/scene/scene.h"

namespace deepaat {

struct RotationAveragingOptions {
  int max_pairs_per_image = 5;        // strongest pairs per image used
  int min_pair_inliers = 30;          // essential-matrix inliers
  double ransac_threshold_px = 2.0;
  int num_refinement_iterations = 10;
  double max_residual_deg = 10.0;     // edges disagreeing more are ignored
  double min_gps_baseline_m = 1.0;    // pairs shorter than this do not align
  double down_prior_weight = 0.05;    // relative to the baseline directions
  int num_threads = -1;
};

// Per-image index of the tracks an image sees (track index, sorted), built
// once per scene and shared by all clusters.
std::vector<std::vector<uint32_t>> BuildImageTrackIndex(const Scene& scene);

// World(ENU)->camera rotations for `cluster` (scene image indices);
// `valid[k]` is false for images no usable pair reached (their rotation
// is left at `fallback[k]`).
void AverageClusterRotations(const Scene& scene,
                             const std::vector<std::vector<uint32_t>>& image_tracks,
                             const std::vector<uint32_t>& cluster,
                             const RotationAveragingOptions& options,
                             const std::vector<Eigen::Matrix3d>& fallback,
                             std::vector<Eigen::Matrix3d>* rotations, std::vector<bool>* valid);

}  // namespace deepaat
