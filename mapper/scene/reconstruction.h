#pragma once
// The mapper's reconstruction: cameras, registered images with their pose
// and 2D points, and 3D points with their tracks. The estimators (mapper/sfm)
// and the pipeline work on it; COLMAP's files (colmap_ext/model.h) are read
// and written only at the edges (mapper/io/sparse_model_conversion.h).
// Containers keep the order they were given, so a model read from files and
// converted back writes the same bytes.
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "colmap_ext/camera_models.h"
#include "colmap_ext/geometry/rigid3.h"
#include "colmap_ext/track.h"
#include "mapper/scene/ids.h"

namespace deepaat {

struct Point2D {
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();
  point3D_t point3D_id = kInvalidPoint3DId;
};

struct Image {
  image_t image_id = 0;
  // As stored: the rotation need not be of unit norm (a file's quaternion);
  // Rotation() and ProjectionCenter() normalise it.
  Rigid3d cam_from_world;
  camera_t camera_id = 0;
  std::string name;
  std::vector<Point2D> points2D;
  // COLMAP 4's frame and rig of the image (0: COLMAP 4's defaults).
  uint32_t frame_id = 0;
  uint32_t rig_id = 0;

  Eigen::Matrix3d Rotation() const;
  Eigen::Vector3d ProjectionCenter() const;  // -R^T t
  // cam_from_world with the rotation normalised.
  Rigid3d CamFromWorld() const;
  void SetPose(const Eigen::Matrix3d& R, const Eigen::Vector3d& t);
};

struct Point3D {
  point3D_t point3D_id = 0;
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  Eigen::Matrix<uint8_t, 3, 1> rgb = Eigen::Matrix<uint8_t, 3, 1>::Zero();
  double error = -1.0;  // mean reprojection error in pixels (COLMAP: -1 unknown)
  std::vector<TrackElement> track;
};

class Reconstruction {
 public:
  std::vector<Camera> cameras;
  std::vector<Image> images;
  std::vector<Point3D> points3D;
  // Written with COLMAP 4's rigs.bin and frames.bin (mapper/io).
  bool rigs_and_frames = false;

  // Lookups by id; rebuild the index after changing the vectors.
  void RebuildIndex();
  const Camera* FindCamera(camera_t camera_id) const;
  const Image* FindImage(image_t image_id) const;
  Image* FindImage(image_t image_id);
  const Image* FindImageByName(const std::string& name) const;
  const Point3D* FindPoint3D(point3D_t point3D_id) const;

  size_t NumObservations() const;
  double MeanTrackLength() const;
  // Mean over points of their stored `error` (COLMAP's model_analyzer figure).
  double MeanReprojectionError() const;
  // Recomputes every point's `error` from the current poses and cameras.
  void UpdatePointErrors();

 private:
  std::unordered_map<camera_t, size_t> camera_index_;
  std::unordered_map<image_t, size_t> image_index_;
  std::unordered_map<std::string, size_t> image_name_index_;
  std::unordered_map<point3D_t, size_t> point3D_index_;
};

// Pixel errors of observations under a reconstruction's poses and cameras
// as they are at construction, each image's rotation matrix converted once.
// The reconstruction's index must be current.
class ReprojectionErrors {
 public:
  explicit ReprojectionErrors(const Reconstruction& reconstruction);
  // Squared pixel error of images[image]'s 2D point point2D_idx seeing xyz;
  // +inf behind the camera (COLMAP counts that as an infinite error).
  double Squared(size_t image, uint32_t point2D_idx, const Eigen::Vector3d& xyz) const;
  // The same for a track element of point point3D_id; deepaat::Error if it
  // refers to a missing image, camera or 2D point.
  double Squared(const TrackElement& element, point3D_t point3D_id,
                 const Eigen::Vector3d& xyz) const;

 private:
  const Reconstruction& reconstruction_;
  std::vector<Eigen::Matrix3d> rotations_;  // indexed like reconstruction.images
  std::vector<const Camera*> cameras_;
};

}  // namespace deepaat
