#include "mapper/scene/reconstruction.h"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "colmap_ext/util/error.h"

namespace deepaat {

Eigen::Matrix3d Image::Rotation() const {
  return cam_from_world.rotation.normalized().toRotationMatrix();
}

Eigen::Vector3d Image::ProjectionCenter() const {
  return -Rotation().transpose() * cam_from_world.translation;
}

Rigid3d Image::CamFromWorld() const {
  return Rigid3d(cam_from_world.rotation.normalized(), cam_from_world.translation);
}

void Image::SetPose(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  cam_from_world = Rigid3d(R, t);
}

void Reconstruction::RebuildIndex() {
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

const Camera* Reconstruction::FindCamera(camera_t camera_id) const {
  const auto it = camera_index_.find(camera_id);
  return it == camera_index_.end() ? nullptr : &cameras[it->second];
}

const Image* Reconstruction::FindImage(image_t image_id) const {
  const auto it = image_index_.find(image_id);
  return it == image_index_.end() ? nullptr : &images[it->second];
}

Image* Reconstruction::FindImage(image_t image_id) {
  const auto it = image_index_.find(image_id);
  return it == image_index_.end() ? nullptr : &images[it->second];
}

const Image* Reconstruction::FindImageByName(const std::string& name) const {
  const auto it = image_name_index_.find(name);
  return it == image_name_index_.end() ? nullptr : &images[it->second];
}

const Point3D* Reconstruction::FindPoint3D(point3D_t point3D_id) const {
  const auto it = point3D_index_.find(point3D_id);
  return it == point3D_index_.end() ? nullptr : &points3D[it->second];
}

// As COLMAP's ComputeNumObservations: 2D points of (registered) images that
// have a 3D point.
size_t Reconstruction::NumObservations() const {
  size_t num_observations = 0;
  for (const Image& image : images) {
    for (const Point2D& point : image.points2D) {
      if (point.point3D_id != kInvalidPoint3DId) ++num_observations;
    }
  }
  return num_observations;
}

double Reconstruction::MeanTrackLength() const {
  if (points3D.empty()) return 0.0;
  return NumObservations() / static_cast<double>(points3D.size());
}

double Reconstruction::MeanReprojectionError() const {
  double sum = 0.0;
  size_t count = 0;
  for (const Point3D& point : points3D) {
    if (point.error == -1.0) continue;  // COLMAP: no error computed
    sum += point.error;
    ++count;
  }
  return count == 0 ? 0.0 : sum / count;
}

void Reconstruction::UpdatePointErrors() {
  RebuildIndex();
  const ReprojectionErrors errors(*this);
  for (Point3D& point : points3D) {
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

ReprojectionErrors::ReprojectionErrors(const Reconstruction& reconstruction)
    : reconstruction_(reconstruction),
      rotations_(reconstruction.images.size()),
      cameras_(reconstruction.images.size()) {
  for (size_t i = 0; i < reconstruction.images.size(); ++i) {
    rotations_[i] = reconstruction.images[i].Rotation();
    cameras_[i] = reconstruction.FindCamera(reconstruction.images[i].camera_id);
  }
}

double ReprojectionErrors::Squared(size_t image, uint32_t point2D_idx,
                                   const Eigen::Vector3d& xyz) const {
  const Image& view = reconstruction_.images[image];
  Eigen::Vector2d pixel;
  if (!cameras_[image]->ProjectToImage(rotations_[image] * xyz + view.cam_from_world.translation,
                                       &pixel)) {
    return std::numeric_limits<double>::infinity();
  }
  return (pixel - view.points2D[point2D_idx].xy).squaredNorm();
}

double ReprojectionErrors::Squared(const TrackElement& element, point3D_t point3D_id,
                                   const Eigen::Vector3d& xyz) const {
  const Image* image = reconstruction_.FindImage(element.image_id);
  const size_t i =
      image == nullptr ? 0 : static_cast<size_t>(image - reconstruction_.images.data());
  if (image == nullptr || cameras_[i] == nullptr || element.point2D_idx >= image->points2D.size()) {
    throw Error("point3D " + std::to_string(point3D_id) +
                ": track refers to a missing image, camera or 2D point");
  }
  return Squared(i, element.point2D_idx, xyz);
}

}  // namespace deepaat
