#pragma once
// A COLMAP sparse model (cameras, images, points3D) as plain data.
// Containers keep file order so that read -> write reproduces COLMAP's
// files byte for byte (COLMAP writes in its hash-map order, not id order).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "colmap_ext/camera_models.h"
#include "colmap_ext/track.h"

namespace deepaat {

struct ModelPoint2D {
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();
  uint64_t point3D_id = kInvalidPoint3DId;
};

struct ModelImage {
  uint32_t image_id = 0;
  // World -> camera: X_c = R(qvec) X_w + tvec; qvec = (w, x, y, z).
  Eigen::Vector4d qvec = Eigen::Vector4d(1, 0, 0, 0);
  Eigen::Vector3d tvec = Eigen::Vector3d::Zero();
  uint32_t camera_id = 0;
  std::string name;
  std::vector<ModelPoint2D> points2D;
  // COLMAP 4's frame and rig of the image (frames.bin; the database's
  // frame_data). 0: none given, COLMAP 4's own default applies (frame id =
  // image id, rig id = camera id, as it does for a model without rigs.bin).
  uint32_t frame_id = 0;
  uint32_t rig_id = 0;

  Eigen::Matrix3d Rotation() const;
  Eigen::Vector3d ProjectionCenter() const;  // -R^T t
  void SetPose(const Eigen::Matrix3d& R, const Eigen::Vector3d& t);
};

struct ModelPoint3D {
  uint64_t point3D_id = 0;
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  Eigen::Matrix<uint8_t, 3, 1> rgb = Eigen::Matrix<uint8_t, 3, 1>::Zero();
  double error = -1.0;  // mean reprojection error in pixels (COLMAP: -1 unknown)
  std::vector<TrackElement> track;
};

class SparseModel {
 public:
  std::vector<Camera> cameras;
  std::vector<ModelImage> images;
  std::vector<ModelPoint3D> points3D;
  // rigs.bin and frames.bin (COLMAP 4) were read with the model, or are to
  // be written with it (binary only; model_io.h).
  bool rigs_and_frames = false;

  // Lookups by id; rebuild the index after changing the vectors.
  void RebuildIndex();
  const Camera* FindCamera(uint32_t camera_id) const;
  const ModelImage* FindImage(uint32_t image_id) const;
  ModelImage* FindImage(uint32_t image_id);
  const ModelImage* FindImageByName(const std::string& name) const;
  const ModelPoint3D* FindPoint3D(uint64_t point3D_id) const;

  size_t NumObservations() const;
  double MeanTrackLength() const;
  // Mean over points of their stored `error` (COLMAP's model_analyzer figure).
  double MeanReprojectionError() const;
  // Recomputes every point's `error` from the current poses and cameras.
  void UpdatePointErrors();

 private:
  std::unordered_map<uint32_t, size_t> camera_index_;
  std::unordered_map<uint32_t, size_t> image_index_;
  std::unordered_map<std::string, size_t> image_name_index_;
  std::unordered_map<uint64_t, size_t> point3D_index_;
};

}  // namespace deepaat
