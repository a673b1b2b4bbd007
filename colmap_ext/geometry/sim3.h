#pragma once
// A similarity transform x -> scale R x + t and its least-squares estimate
// from point pairs: COLMAP's SimilarityTransform3 (src/base/
// similarity_transform.h in 3.8), header-only. The lowest layer the mapper's
// alignments (mapper/sfm) and the training data's reference frames
// (network/) share.
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace deepaat {

struct Sim3 {
  double scale = 1.0;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();

  Eigen::Vector3d Apply(const Eigen::Vector3d& x) const { return scale * (R * x) + t; }
  Sim3 Inverse() const {
    Sim3 inverse;
    inverse.scale = 1.0 / scale;
    inverse.R = R.transpose();
    inverse.t = -inverse.R * t / scale;
    return inverse;
  }
};

// Least-squares dst ~ sim(src) over paired columns (Umeyama 1991, by
// Eigen::umeyama). False for fewer than 3 pairs, sources on one line (a
// rotation about it stays free) or a result that is not finite with a
// positive scale.
inline bool EstimateSim3Umeyama(const Eigen::Matrix3Xd& src, const Eigen::Matrix3Xd& dst,
                                Sim3* sim3) {
  if (src.cols() < 3 || src.cols() != dst.cols()) return false;
  const Eigen::Matrix3Xd centered = src.colwise() - src.rowwise().mean();
  const Eigen::Vector3d spectrum =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(centered * centered.transpose()).eigenvalues();
  if (!(spectrum(1) > 1e-12 * std::max(spectrum(2), 1e-300))) return false;
  const Eigen::Matrix4d T = Eigen::umeyama(src, dst, /*with_scaling=*/true);
  if (!T.allFinite()) return false;
  const double scale = std::cbrt(T.topLeftCorner<3, 3>().determinant());
  if (!(scale > 0.0)) return false;
  sim3->scale = scale;
  sim3->R = T.topLeftCorner<3, 3>() / scale;
  sim3->t = T.topRightCorner<3, 1>();
  return true;
}

}  // namespace deepaat
