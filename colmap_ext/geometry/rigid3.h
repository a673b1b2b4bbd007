#pragma once
// A rigid transform x -> R x + t named after what it maps (COLMAP's
// src/colmap/geometry/rigid3.h): a `Rigid3d cam_from_world` takes world
// points into the camera frame, X_c = R X_w + t. Header-only.
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace deepaat {

struct Rigid3d {
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Rigid3d() = default;
  Rigid3d(const Eigen::Quaterniond& rotation, const Eigen::Vector3d& translation)
      : rotation(rotation), translation(translation) {}
  // From a rotation matrix (its quaternion, as COLMAP's model files store it).
  Rigid3d(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation)
      : rotation(rotation), translation(translation) {}

  Eigen::Matrix3d RotationMatrix() const { return rotation.toRotationMatrix(); }
  // [R | t].
  Eigen::Matrix<double, 3, 4> ToMatrix() const {
    Eigen::Matrix<double, 3, 4> matrix;
    matrix.leftCols<3>() = RotationMatrix();
    matrix.col(3) = translation;
    return matrix;
  }
  // For cam_from_world: the camera centre in world coordinates, -R^T t.
  Eigen::Vector3d Center() const { return -RotationMatrix().transpose() * translation; }
  Rigid3d Inverse() const {
    const Eigen::Quaterniond inverse_rotation = rotation.inverse();
    return Rigid3d(inverse_rotation, inverse_rotation * -translation);
  }
  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const { return rotation * x + translation; }
};

}  // namespace deepaat
