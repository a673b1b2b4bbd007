#pragma once
// Pose helpers with COLMAP's names (src/colmap/geometry/pose.h,
// essential_matrix.h), header-only.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>

namespace deepaat {

// [v]x: CrossProductMatrix(v) * w == v.cross(w); any scalar (Ceres' Jets).
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 3, 3> CrossProductMatrix(
    const Eigen::MatrixBase<Derived>& v) {
  using T = typename Derived::Scalar;
  Eigen::Matrix<T, 3, 3> m;
  m << T(0), -v.z(), v.y(), v.z(), T(0), -v.x(), -v.y(), v.x(), T(0);
  return m;
}

// E = [t]x R for x2 = R x1 + t (t normalised, as COLMAP's matcher stores E).
inline Eigen::Matrix3d EssentialMatrixFromPose(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  return CrossProductMatrix(t.normalized()) * R;
}

// The rotation nearest to M in the Frobenius norm (SVD, det +1): the
// chordal mean of a weighted sum of rotations.
inline Eigen::Matrix3d ProjectToRotation(const Eigen::Matrix3d& M) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() > 0 ? 1.0 : -1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

// Angle of A B^T, degrees, from its quaternion: acos of the trace loses
// precision near zero (about 1e-6 deg), where rotation errors are judged.
inline double RotationAngleDeg(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  const Eigen::Quaterniond q(Eigen::Matrix3d(A * B.transpose()));
  return 2.0 * std::atan2(q.vec().norm(), std::abs(q.w())) * 180.0 / M_PI;
}

}  // namespace deepaat
