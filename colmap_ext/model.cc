#include "colmap_ext/model.h"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <vector>

#include "colmap_ext/util/error.h"

namespace deepaat {
namespace {

// Pixel errors of observations under a model's poses and cameras as they
// are at construction, each image's rotation matrix converted once: the
// point errors, the reprojection filter and the BA's median error all ask
// per observation. The model's index must be current.
class ReprojectionErrors {
 public:
  explicit ReprojectionErrors(const SparseModel& model);
  // Squared pixel error of images[image]'s 2D point point2D_idx seeing xyz;
  // +inf behind the camera (COLMAP counts that as an infinite error).
  double Squared(size_t image, uint32_t point2D_idx, const Eigen::Vector3d& xyz) const;
  // The same for a track element of point point3D_id; deepaat::Error if it
  // refers to a missing image, camera or 2D point.
  double Squared(const TrackElement& element, uint64_t point3D_id,
                 const Eigen::Vector3d& xyz) const;

 private:
  const SparseModel& model_;
  std::vector<Eigen::Matrix3d> rotations_;  // indexed like model.images
  std::vector<const Camera*> cameras_;
};

}  // namespace

Eigen::Matrix3d ModelImage::Rotation() const {
  return Eigen::Quaterniond(qvec(0), qvec(1), qvec(2), qvec(3)).normalized().toRotationMatrix();
}

Eigen::Vector3d ModelImage::ProjectionCenter() const { return -Rotation().transpose() * tvec; }

void ModelImage::SetPose(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  const Eigen::Quaterniond q(R);
  qvec = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
  tvec = t;
}

void SparseModel::RebuildIndex() {
  camera_index_.clear();
  image_index_.clear();
  image_name_index_.clear();
  point3D_index_.clear();
  for (size_t i = 0; i < cameras.size(); ++i) camera_index_[cameras[i].camera_id] = i;
  for (size_t i = 0; i < images.size(); ++i) {
    image_index_[images[i].image_id] = i;
    image_name_index_[images[i].name] = i;
  }
  for (size_t i = 0; i < points3D.size(); ++i) point3D_index_[points3D[i].point3D_id] = i;
}

const Camera* SparseModel::FindCamera(uint32_t camera_id) const {
  const auto it = camera_index_.find(camera_id);
  return it == camera_index_.end() ? nullptr : &cameras[it->second];
}

const ModelImage* SparseModel::FindImage(uint32_t image_id) const {
  const auto it = image_index_.find(image_id);
  return it == image_index_.end() ? nullptr : &images[it->second];
}

ModelImage* SparseModel::FindImage(uint32_t image_id) {
  const auto it = image_index_.find(image_id);
  return it == image_index_.end() ? nullptr : &images[it->second];
}

const ModelImage* SparseModel::FindImageByName(const std::string& name) const {
  const auto it = image_name_index_.find(name);
  return it == image_name_index_.end() ? nullptr : &images[it->second];
}

const ModelPoint3D* SparseModel::FindPoint3D(uint64_t point3D_id) const {
  const auto it = point3D_index_.find(point3D_id);
  return it == point3D_index_.end() ? nullptr : &points3D[it->second];
}

// As COLMAP's ComputeNumObservations: 2D points of (registered) images that
// have a 3D point. The model files' header lines are based on this figure.
size_t SparseModel::NumObservations() const {
  size_t num_observations = 0;
  for (const ModelImage& image : images) {
    for (const ModelPoint2D& point : image.points2D) {
      if (point.point3D_id != kInvalidPoint3DId) ++num_observations;
    }
  }
  return num_observations;
}

double SparseModel::MeanTrackLength() const {
  if (points3D.empty()) return 0.0;
  return NumObservations() / static_cast<double>(points3D.size());
}

double SparseModel::MeanReprojectionError() const {
  double sum = 0.0;
  size_t count = 0;
  for (const ModelPoint3D& point : points3D) {
    if (point.error == -1.0) continue;  // COLMAP: no error computed
    sum += point.error;
    ++count;
  }
  return count == 0 ? 0.0 : sum / count;
}

void SparseModel::UpdatePointErrors() {
  RebuildIndex();
  const ReprojectionErrors errors(*this);
  for (ModelPoint3D& point : points3D) {
    if (point.track.empty()) {
      point.error = -1.0;
      continue;
    }
    double sum = 0.0;
    for (const TrackElement& element : point.track) {
      sum += std::sqrt(errors.Squared(element, point.point3D_id, point.xyz));
    }
    point.error = sum / point.track.size();
  }
}

ReprojectionErrors::ReprojectionErrors(const SparseModel& model)
    : model_(model), rotations_(model.images.size()), cameras_(model.images.size()) {
  for (size_t i = 0; i < model.images.size(); ++i) {
    rotations_[i] = model.images[i].Rotation();
    cameras_[i] = model.FindCamera(model.images[i].camera_id);
  }
}

double ReprojectionErrors::Squared(size_t image, uint32_t point2D_idx,
                                   const Eigen::Vector3d& xyz) const {
  const ModelImage& view = model_.images[image];
  Eigen::Vector2d pixel;
  if (!cameras_[image]->ProjectToImage(rotations_[image] * xyz + view.tvec, &pixel)) {
    return std::numeric_limits<double>::infinity();
  }
  return (pixel - view.points2D[point2D_idx].xy).squaredNorm();
}

double ReprojectionErrors::Squared(const TrackElement& element, uint64_t point3D_id,
                                   const Eigen::Vector3d& xyz) const {
  const ModelImage* image = model_.FindImage(element.image_id);
  const size_t i = image == nullptr ? 0 : static_cast<size_t>(image - model_.images.data());
  if (image == nullptr || cameras_[i] == nullptr || element.point2D_idx >= image->points2D.size()) {
    throw Error("point3D " + std::to_string(point3D_id) +
                ": track refers to a missing image, camera or 2D point");
  }
  return Squared(i, element.point2D_idx, xyz);
}

}  // namespace deepaat
