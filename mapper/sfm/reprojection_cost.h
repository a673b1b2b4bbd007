#pragma once
// The bundle adjustment's pixel residual, projected - observed, for one
// observation: parameter blocks pose (quaternion w, x, y, z as
// ceres::UnitQuaternionRotatePoint reads it, then translation), point,
// camera params. Jacobians: the rigid transform and the perspective
// division analytically, the camera model (distortion) by a small Jet over
// (u, v, params). Against automatic differentiation through everything with
// one 14-dimensional Jet, Ceres' Jacobian evaluation time fell from 0.27 to
// 0.16 s on odm_test_data and from 0.51 to 0.35 s on testerarm (means of
// three mapper runs), with identical results.
#include <ceres/ceres.h>
#include <ceres/jet.h>

#include <Eigen/Core>

#include "colmap_ext/camera_models.h"
#include "colmap_ext/geometry/pose.h"

namespace deepaat {

// One parameter block per image pose: quaternion (w, x, y, z) then
// translation. A single block halves the camera blocks of the Schur
// complement (and its cells) against separate q and t blocks.
constexpr int kPoseSize = 7;

template <int kNumParams>
class ReprojectionCost : public ceres::SizedCostFunction<2, kPoseSize, 3, kNumParams> {
 public:
  ReprojectionCost(CameraModelId model, const Eigen::Vector2d& observed)
      : model_(model), observed_(observed) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const double* pose = parameters[0];
    const double* X = parameters[1];
    const double* params = parameters[2];
    const double w = pose[0];
    const Eigen::Vector3d v(pose[1], pose[2], pose[3]);
    const Eigen::Vector3d p(X[0], X[1], X[2]);
    // Ceres' formula: p + 2 w (v x p) + 2 v x (v x p).
    const Eigen::Vector3d vxp = v.cross(p);
    const Eigen::Vector3d local =
        p + 2.0 * w * vxp + 2.0 * v.cross(vxp) + Eigen::Vector3d(pose[4], pose[5], pose[6]);
    const double inv_z = 1.0 / local.z();
    const double u = local.x() * inv_z, vv = local.y() * inv_z;
    // Residual-only evaluations (half of Ceres' calls) need no Jet: without
    // it they took 0.055-0.058 s instead of 0.107 s in testerarm's first
    // global BA (Ceres' summary).
    if (jacobians == nullptr) {
      double x, y;
      CamToImageT(model_, params, u, vv, &x, &y);
      residuals[0] = x - observed_.x();
      residuals[1] = y - observed_.y();
      return true;
    }

    using Jet = ceres::Jet<double, 2 + kNumParams>;
    Jet params_jet[kNumParams];
    for (int k = 0; k < kNumParams; ++k) params_jet[k] = Jet(params[k], 2 + k);
    Jet x, y;
    CamToImageT(model_, params_jet, Jet(u, 0), Jet(vv, 1), &x, &y);
    residuals[0] = x.a - observed_.x();
    residuals[1] = y.a - observed_.y();

    // d residual / d local = d(x, y)/d(u, v) * d(u, v)/d local.
    Eigen::Matrix<double, 2, 2> d_uv;
    d_uv << x.v[0], x.v[1], y.v[0], y.v[1];
    Eigen::Matrix<double, 2, 3> uv_local;
    uv_local << inv_z, 0.0, -u * inv_z, 0.0, inv_z, -vv * inv_z;
    const Eigen::Matrix<double, 2, 3> d_local = d_uv * uv_local;
    if (jacobians[0] != nullptr) {  // pose: d local / d(w, v), then I for t
      Eigen::Map<Eigen::Matrix<double, 2, 7, Eigen::RowMajor>> J(jacobians[0]);
      Eigen::Matrix<double, 3, 4> local_q;
      local_q.col(0) = 2.0 * vxp;
      local_q.rightCols<3>() = -2.0 * w * CrossProductMatrix(p) +
                               2.0 * (v * p.transpose() + v.dot(p) * Eigen::Matrix3d::Identity() -
                                      2.0 * p * v.transpose());
      J.leftCols<4>() = d_local * local_q;
      J.rightCols<3>() = d_local;
    }
    if (jacobians[1] != nullptr) {  // point: d local / d p
      Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> J(jacobians[1]);
      const Eigen::Matrix3d S = CrossProductMatrix(v);
      J = d_local * (Eigen::Matrix3d::Identity() + 2.0 * w * S + 2.0 * S * S);
    }
    if (jacobians[2] != nullptr) {  // camera params, from the Jet
      Eigen::Map<Eigen::Matrix<double, 2, kNumParams, Eigen::RowMajor>> J(jacobians[2]);
      for (int k = 0; k < kNumParams; ++k) {
        J(0, k) = x.v[2 + k];
        J(1, k) = y.v[2 + k];
      }
    }
    return true;
  }

 private:
  CameraModelId model_;
  Eigen::Vector2d observed_;
};

}  // namespace deepaat
