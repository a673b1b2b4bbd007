#pragma once
// "No silent garbage": after the global BA every image is judged on its own
// evidence -- enough inlier observations, spread over the image so that
// they determine a pose, a low mean reprojection error, and a rotation its
// verified pairs do not contradict. Never on its GPS: a wrong fix is found
// and named by gps_outliers.h, and the image is placed by its
// observations. An image that fails is removed from the model -- left
// unregistered rather than placed wrongly -- with a log line saying which
// and why; points left with fewer than two observations go with it.
// Clusters are summarised likewise.
#include <string>
#include <vector>

#include "mapper/scene/reconstruction.h"
#include "mapper/scene/scene.h"
#include "mapper/sfm/relative_pose.h"

namespace deepaat {

struct ImageCheckOptions {
  int min_num_observations = 15;  // 2D points with a 3D point
  // The observations' spread: the standard deviation of their pixel
  // positions along the weaker axis, as a fraction of the image's larger
  // side. Points on a line (or in one corner) leave a pose free to turn.
  double min_observation_spread = 0.05;
  double max_mean_reproj_error_px = 2.0;  // over the image's observations
  // COLMAP's bogus-camera filter (IncrementalMapper::Options, Camera::
  // HasBogusParams in 3.8): an image fails when its refined camera has a
  // focal length outside [min, max] x its larger side or an extra
  // (distortion) parameter larger than max_extra_param in magnitude: a BA
  // that slid into such intrinsics placed its images wrongly.
  double min_focal_length_ratio = 0.1;
  double max_focal_length_ratio = 10.0;
  double max_extra_param = 1.0;
  // Rotation of an image against its strongest verified pairs (their
  // essential matrices or homographies): it fails when most of them, and
  // at least two, disagree by more than this. A pair that disagrees is
  // first refitted through the model's refined cameras (RefitRelativePose):
  // the matcher's geometry came through the database's prior ones.
  double max_pair_rotation_disagreement_deg = 5.0;
  // No pair rotation check (Check() rejects a threshold <= 0 without it).
  bool skip_pair_rotation_check = false;
  bool PairRotationCheckOn() const {
    return !skip_pair_rotation_check && max_pair_rotation_disagreement_deg > 0;
  }
  RelativePoseOptions pairs;  // which pairs, and how their poses are estimated
  int num_threads = -1;

  // Throws InvalidOptionError (colmap_ext/util/option_check.h) naming the
  // first field with a bad value.
  void Check() const;
};

struct ImageCheckResult {
  std::string name;
  std::string reason;  // why it failed
};

// Removes failing images from `model`; returns them in model order.
// `clusters` (scene image ids per cluster; may be empty) gets one summary
// line per cluster that lost images.
std::vector<ImageCheckResult> CheckImages(
    const ImageCheckOptions& options, const Scene& scene,
    const std::vector<std::vector<uint32_t>>& cluster_image_ids, Reconstruction* model);

// Removes the given images and their observations from the model (points
// left with < 2 observations are deleted).
void RemoveImages(const std::vector<uint32_t>& image_ids, Reconstruction* model);

}  // namespace deepaat
