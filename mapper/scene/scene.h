#pragma once
// The scene every stage above the database works on: cameras, images with
// keypoints and GPS in ENU, verified image pairs, and tracks. Built once
// from the database (scene_loader.h); neither network/ nor the mapper stages
// touch the database after that.
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "colmap_ext/camera_models.h"
#include "colmap_ext/database.h"
#include "mapper/scene/enu_frame.h"

namespace deepaat {

struct SceneImage {
  uint32_t image_id = 0;
  std::string name;
  uint32_t camera_id = 0;
  size_t camera_index = 0;  // into Scene::cameras
  bool has_gps = false;
  Eigen::Vector3d gps_enu = Eigen::Vector3d::Zero();
  // The prior's position_covariance (m^2, ENU axes) when the database has a
  // positive-definite one; otherwise the BA uses --DeepAAT.gps_prior_sigma_m.
  bool has_gps_covariance = false;
  Eigen::Matrix3d gps_covariance = Eigen::Matrix3d::Identity();
  // The database's frame and rig of the image (COLMAP >= 3.12); 0 before,
  // where COLMAP 4 takes the image id and the camera id.
  uint32_t frame_id = 0;
  uint32_t rig_id = 0;
  std::vector<Eigen::Vector2d> keypoints;  // pixels, every keypoint in the DB
};

// A verified image pair (two_view_geometries with >= min_num_matches).
struct ImagePair {
  uint32_t image_index1 = 0;  // into Scene::images
  uint32_t image_index2 = 0;
  uint32_t num_inliers = 0;
  // The matcher's two-view geometry (x2^T E x1 = 0 on ImageToCam points;
  // H maps pixels of image 1 to image 2); zero where it stored none.
  TwoViewConfig config = TwoViewConfig::kUndefined;
  Eigen::Matrix3d E = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
};

struct TrackObservation {
  uint32_t image_index = 0;  // into Scene::images
  uint32_t point2D_idx = 0;  // keypoint index in that image
};

// Observations of one track, at most one per image, sorted by image_index.
struct Track {
  std::vector<TrackObservation> observations;
};

// L^-1 for covariance = L L^T (positive definite): the prior residual
// L^-1 (c - gps) has unit covariance.
Eigen::Matrix3d GpsSqrtInformation(const Eigen::Matrix3d& covariance);

struct Scene {
  std::vector<Camera> cameras;
  // Per camera, nonzero once its params are no longer the database's (the
  // pairs' calibration): the matcher's stored two-view geometry came through
  // the old ones. Empty: none changed.
  std::vector<char> cameras_recalibrated;
  std::vector<SceneImage> images;  // sorted by image_id
  std::vector<ImagePair> image_pairs;
  std::vector<Track> tracks;
  EnuFrame enu_frame;  // or EnuFrame::Cartesian() for CARTESIAN priors

  // Descriptors of tracked keypoints only (loading all of them would not fit
  // 5,000 images in memory): row descriptor_row[t][k] of `descriptors` is
  // the descriptor of tracks[t].observations[k]. Empty if not loaded.
  FeatureDescriptors descriptors;
  std::vector<std::vector<uint32_t>> descriptor_rows;

  const Camera& CameraOf(const SceneImage& image) const { return cameras[image.camera_index]; }
  bool Recalibrated(const SceneImage& image) const {
    return image.camera_index < cameras_recalibrated.size() &&
           cameras_recalibrated[image.camera_index] != 0;
  }
  size_t NumObservations() const;
};

}  // namespace deepaat
