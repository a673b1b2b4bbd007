#pragma once
// Pose helpers with COLMAP's names (src/colmap/geometry/pose.h,
// essential_matrix.h), header-only.
#include <Eigen/Core>

namespace deepaat {

// [v]x: CrossProductMatrix(v) * w == v.cross(w).
inline Eigen::Matrix3d CrossProductMatrix(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

// E = [t]x R for x2 = R x1 + t (t normalised, as COLMAP's matcher stores E).
inline Eigen::Matrix3d EssentialMatrixFromPose(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  return CrossProductMatrix(t.normalized()) * R;
}

}  // namespace deepaat
