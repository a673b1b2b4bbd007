// The geometry primitives every layer shares, one implementation each:
// the behind-the-camera rule and projection (camera_models.h), the rotation
// angle (pose.h), the Umeyama similarity (sim3.h) and the rigid transform
// (rigid3.h).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

#include "colmap_ext/camera_models.h"
#include "colmap_ext/geometry/pose.h"
#include "colmap_ext/geometry/rigid3.h"
#include "colmap_ext/geometry/sim3.h"

namespace deepaat {
namespace {

Eigen::Matrix3d AxisAngle(double deg, const Eigen::Vector3d& axis) {
  return Eigen::AngleAxisd(deg * M_PI / 180.0, axis.normalized()).toRotationMatrix();
}

TEST(InFrontOfCamera, IsCOLMAPsDepthOfAtLeastEpsilon) {
  const double eps = std::numeric_limits<double>::epsilon();
  EXPECT_TRUE(InFrontOfCamera({0.3, -0.2, 1.0}));
  EXPECT_TRUE(InFrontOfCamera({0.0, 0.0, eps}));
  EXPECT_FALSE(InFrontOfCamera({0.0, 0.0, eps / 2}));
  EXPECT_FALSE(InFrontOfCamera({0.0, 0.0, 0.0}));
  EXPECT_FALSE(InFrontOfCamera({1.0, 1.0, -5.0}));
  EXPECT_FALSE(InFrontOfCamera({0.0, 0.0, std::nan("")}));
}

TEST(ProjectToImage, ProjectsPointsInFrontAndRefusesThoseBehind) {
  Camera camera;
  camera.model = CameraModelId::kSimpleRadial;
  camera.width = 800;
  camera.height = 600;
  camera.params = {500.0, 400.0, 300.0, 0.0};
  Eigen::Vector2d pixel(-1.0, -1.0);
  ASSERT_TRUE(camera.ProjectToImage({0.2, -0.1, 2.0}, &pixel));
  EXPECT_NEAR(pixel.x(), 400.0 + 500.0 * 0.1, 1e-12);
  EXPECT_NEAR(pixel.y(), 300.0 - 500.0 * 0.05, 1e-12);
  // Mirrored behind the camera it would land on the same pixel: refused.
  const Eigen::Vector2d before = pixel;
  EXPECT_FALSE(camera.ProjectToImage({-0.2, 0.1, -2.0}, &pixel));
  EXPECT_EQ(pixel, before);
}

TEST(Rigid3d, CamFromWorldMapsWorldPointsIntoTheCameraAndItsCentreToZero) {
  const Eigen::Matrix3d R = AxisAngle(30.0, {0.2, -0.4, 1.0});
  const Eigen::Vector3d t(1.5, -2.0, 7.0);
  const Rigid3d cam_from_world(R, t);
  const Eigen::Vector3d x(-3.0, 4.0, 0.5);
  EXPECT_LT((cam_from_world * x - (R * x + t)).norm(), 1e-12);
  EXPECT_LT((cam_from_world.RotationMatrix() - R).norm(), 1e-15);
  EXPECT_LT((cam_from_world.Center() - (-R.transpose() * t)).norm(), 1e-12);
  EXPECT_LT((cam_from_world * cam_from_world.Center()).norm(), 1e-12);
  const Eigen::Matrix<double, 3, 4> matrix = cam_from_world.ToMatrix();
  EXPECT_LT((matrix * x.homogeneous() - cam_from_world * x).norm(), 1e-12);
  // world_from_cam takes the camera's origin to its centre, and back.
  const Rigid3d world_from_cam = cam_from_world.Inverse();
  EXPECT_LT((world_from_cam * Eigen::Vector3d::Zero() - cam_from_world.Center()).norm(), 1e-12);
  EXPECT_LT((world_from_cam * (cam_from_world * x) - x).norm(), 1e-12);
}

TEST(RotationAngle, IsTheAngleOfTheRelativeRotationDownToMicroDegrees) {
  const Eigen::Matrix3d A = AxisAngle(37.0, {1, 2, 3});
  for (const double deg : {1e-6, 0.01, 5.0, 90.0, 179.0}) {
    const Eigen::Matrix3d B = AxisAngle(deg, {-2, 1, 0.5}).transpose() * A;  // A B^T = R(deg)
    EXPECT_NEAR(RotationAngleDeg(A, B), deg, 1e-9 * std::max(1.0, deg)) << deg;
    EXPECT_NEAR(RotationAngleDeg(B, A), deg, 1e-9 * std::max(1.0, deg)) << deg;
  }
  EXPECT_LT(RotationAngleDeg(A, A), 1e-12);
}

TEST(EstimateSim3Umeyama, RecoversScaleRotationAndTranslationAndRefusesALine) {
  const Eigen::Matrix3d R = AxisAngle(70.0, {1, -1, 2});
  const Eigen::Vector3d t(10, -5, 3);
  Eigen::Matrix3Xd src(3, 5), dst(3, 5);
  src << 0, 1, 0, 0, 2, 0, 0, 1, 0, 1, 0, 0, 0, 1, 3;
  for (int i = 0; i < 5; ++i) dst.col(i) = 2.5 * R * src.col(i) + t;
  Sim3 sim;
  ASSERT_TRUE(EstimateSim3Umeyama(src, dst, &sim));
  EXPECT_NEAR(sim.scale, 2.5, 1e-12);
  EXPECT_LT(RotationAngleDeg(sim.R, R), 1e-9);
  EXPECT_LT((sim.t - t).norm(), 1e-9);
  const Sim3 back = sim.Inverse();
  EXPECT_LT((back.Apply(sim.Apply(src.col(4))) - src.col(4)).norm(), 1e-12);
  // On one line a rotation about it is free; too few pairs determine nothing.
  Eigen::Matrix3Xd line(3, 4);
  line << 0, 1, 2, 3, 0, 2, 4, 6, 0, 3, 6, 9;
  EXPECT_FALSE(EstimateSim3Umeyama(line, dst.leftCols(4), &sim));
  EXPECT_FALSE(EstimateSim3Umeyama(src.leftCols(2), dst.leftCols(2), &sim));
}

}  // namespace
}  // namespace deepaat
