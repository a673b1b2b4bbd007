#pragma once
// Absolute pose of one image from its 2D-3D correspondences (RANSAC P3P,
// then Levenberg-Marquardt on the inliers; OpenCV's solvePnPRansac and
// solvePnPRefineLM): where an image's own observations put it, whatever
// its current pose or its GPS.
#include <Eigen/Core>
#include <vector>

#include "colmap_ext/camera_models.h"
#include "colmap_ext/geometry/rigid3.h"
#include "mapper/scene/ids.h"
#include "mapper/scene/reconstruction.h"
#include "mapper/scene/scene.h"

namespace deepaat {

struct ResectionOptions {
  double max_error_px = 4.0;  // inlier threshold (the global refinement's filter)
  int min_num_inliers = 30;   // fewer: the pose is not determined
  int max_num_trials = 1000;
  // At most this many correspondences, evenly spaced over the image's
  // tracks (<= 0: all): a pose to judge a GPS fix by, or to restart an
  // adjustment from, needs no more, and RANSAC's cost grows with them.
  int max_num_correspondences = 300;
  double confidence = 0.999;

  // Throws InvalidOptionError (colmap_ext/util/option_check.h) naming the
  // first field with a bad value.
  void Check() const;
};

struct Resection {
  bool success = false;  // >= min_num_inliers inliers
  Rigid3d cam_from_world;
  size_t num_correspondences = 0;
  size_t num_inliers = 0;
};

// Pose of a `camera` seeing world points `points` at `pixels`.
Resection ResectCamera(const Camera& camera, const std::vector<Eigen::Vector2d>& pixels,
                       const std::vector<Eigen::Vector3d>& points, const ResectionOptions& options);

// Resects scene image `image_index` from the model points of the tracks it
// is in (`image_tracks` as BuildImageTrackIndex; point ids Point3DIdOfTrack,
// as TriangulateScene makes), whether or not the model kept its own
// observation of them, through the model's (adjusted) camera.
Resection ResectSceneImage(const Scene& scene,
                           const std::vector<std::vector<uint32_t>>& image_tracks,
                           const Reconstruction& model, uint32_t image_index,
                           const ResectionOptions& options);

}  // namespace deepaat
