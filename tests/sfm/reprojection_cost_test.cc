// The analytic reprojection Jacobians against automatic differentiation of
// the same residual, for every supported camera model; the residual-only
// path against the residual with Jacobians.
#include "mapper/sfm/reprojection_cost.h"

#include <ceres/rotation.h>
#include <gtest/gtest.h>

#include <random>

namespace deepaat {
namespace {

// The residual written once, differentiated by Ceres (the oracle).
template <int kNumParams>
struct AutoDiffResidual {
  template <typename T>
  bool operator()(const T* pose, const T* X, const T* params, T* residual) const {
    T local[3];
    ceres::UnitQuaternionRotatePoint(pose, X, local);
    for (int i = 0; i < 3; ++i) local[i] += pose[4 + i];
    T x, y;
    CamToImageT(model, params, local[0] / local[2], local[1] / local[2], &x, &y);
    residual[0] = x - T(observed.x());
    residual[1] = y - T(observed.y());
    return true;
  }
  CameraModelId model;
  Eigen::Vector2d observed;
};

template <int kNumParams>
void ExpectSameJacobians(CameraModelId model, const std::vector<double>& params) {
  std::mt19937 random(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::Vector2d observed(400.0, 300.0);
  ReprojectionCost<kNumParams> analytic(model, observed);
  ceres::AutoDiffCostFunction<AutoDiffResidual<kNumParams>, 2, 7, 3, kNumParams> automatic(
      new AutoDiffResidual<kNumParams>{model, observed});
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::Vector4d q(normal(random), normal(random), normal(random), normal(random));
    q.normalize();
    double pose[7] = {q[0], q[1], q[2], q[3], normal(random), normal(random), normal(random)};
    // A point in front of the camera: R^T (d - t) for a direction d ahead.
    Eigen::Matrix3d R;
    const double q_ceres[4] = {q[0], q[1], q[2], q[3]};
    ceres::QuaternionToRotation(q_ceres, R.data());  // column-major: R^T
    const Eigen::Vector3d ahead(0.3 * normal(random), 0.3 * normal(random), 20.0);
    const Eigen::Vector3d X = R * (ahead - Eigen::Vector3d(pose[4], pose[5], pose[6]));
    const double* parameters[3] = {pose, X.data(), params.data()};
    double r1[2], r2[2];
    double j1[3][7 * kNumParams + 21], j2[3][7 * kNumParams + 21];
    double* jacobians1[3] = {j1[0], j1[1], j1[2]};
    double* jacobians2[3] = {j2[0], j2[1], j2[2]};
    ASSERT_TRUE(analytic.Evaluate(parameters, r1, jacobians1));
    ASSERT_TRUE(automatic.Evaluate(parameters, r2, jacobians2));
    EXPECT_NEAR(r1[0], r2[0], 1e-9);
    EXPECT_NEAR(r1[1], r2[1], 1e-9);
    // Ceres' residual-only evaluations take a path without derivatives.
    double r0[2];
    ASSERT_TRUE(analytic.Evaluate(parameters, r0, nullptr));
    EXPECT_EQ(r0[0], r1[0]);
    EXPECT_EQ(r0[1], r1[1]);
    const int sizes[3] = {7, 3, kNumParams};
    for (int block = 0; block < 3; ++block) {
      for (int k = 0; k < 2 * sizes[block]; ++k) {
        EXPECT_NEAR(j1[block][k], j2[block][k], 1e-7 * (1.0 + std::abs(j2[block][k])))
            << CameraModelName(model) << " block " << block << " entry " << k;
      }
    }
  }
}

TEST(ReprojectionCost, AnalyticJacobiansMatchAutomaticDifferentiation) {
  ExpectSameJacobians<3>(CameraModelId::kSimplePinhole, {800, 400, 300});
  ExpectSameJacobians<4>(CameraModelId::kPinhole, {800, 820, 400, 300});
  ExpectSameJacobians<4>(CameraModelId::kSimpleRadial, {800, 400, 300, -0.05});
  ExpectSameJacobians<5>(CameraModelId::kRadial, {800, 400, 300, -0.05, 0.01});
  ExpectSameJacobians<8>(CameraModelId::kOpenCV, {800, 820, 400, 300, -0.05, 0.01, 0.001, -0.002});
}

}  // namespace
}  // namespace deepaat
