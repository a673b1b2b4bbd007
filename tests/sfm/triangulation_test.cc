#include "mapper/sfm/triangulation.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <utility>
#include <vector>

#include "tests/sfm/synthetic_scene.h"

namespace deepaat {
namespace {

// A 1000 x 750 camera; by default SIMPLE_RADIAL with mild distortion.
Camera TestCamera(CameraModelId model = CameraModelId::kSimpleRadial,
                  std::vector<double> params = {1000.0, 500.0, 375.0, -0.02}) {
  Camera camera;
  camera.camera_id = 1;
  camera.model = model;
  camera.width = 1000;
  camera.height = 750;
  camera.params = std::move(params);
  return camera;
}

// Nadir camera at `center` (ENU), looking down.
Matrix3x4d NadirPose(const Eigen::Vector3d& center) {
  Eigen::Matrix3d world_from_cam;
  world_from_cam << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  Matrix3x4d P;
  P.leftCols<3>() = world_from_cam.transpose();
  P.col(3) = -world_from_cam.transpose() * center;
  return P;
}

TriangulationView View(const Camera& camera, const Matrix3x4d& P, const Eigen::Vector3d& X) {
  TriangulationView view;
  view.camera = &camera;
  view.cam_from_world = P;
  const Eigen::Vector3d local = P.leftCols<3>() * X + P.col(3);
  view.pixel = camera.CamToImage(local.hnormalized());
  return view;
}

TEST(TriangulationTest, DltOfNoiseFreeObservationsIsExact) {
  // Far from the origin (ENU hundreds of metres) on purpose.
  const Eigen::Vector3d X(812.25, -433.5, 17.125);
  std::vector<Matrix3x4d> poses;
  std::vector<Eigen::Vector2d> normalized;
  for (int i = 0; i < 5; ++i) {
    const Matrix3x4d P = NadirPose(Eigen::Vector3d(790.0 + 12.0 * i, -450.0 + 5.0 * i, 120.0));
    poses.push_back(P);
    normalized.push_back((P.leftCols<3>() * X + P.col(3)).hnormalized());
  }
  Eigen::Vector3d estimate;
  ASSERT_TRUE(TriangulateDLT(poses, normalized, &estimate));
  EXPECT_LE((estimate - X).norm(), 1e-9 * X.norm());

  // Through the pixel path (distortion inverted iteratively), still exact.
  const Camera camera = TestCamera();
  std::vector<TriangulationView> views;
  for (const Matrix3x4d& P : poses) views.push_back(View(camera, P, X));
  TriangulationOptions options;
  options.num_refinement_iterations = 0;
  TriangulatedPoint point;
  ASSERT_EQ(TriangulatePoint(views, options, &point), TriangulationStatus::kSuccess);
  EXPECT_LE((point.xyz - X).norm(), 1e-9 * X.norm());
  EXPECT_EQ(point.inliers.size(), 5u);
  EXPECT_LT(point.mean_reproj_error_px, 1e-6);
}

TEST(TriangulationTest, RefinementConvergesQuadraticallyThroughStrongDistortion) {
  // Tilted views of a point far from the image centres, through a strongly
  // distorting lens: Gauss-Newton with the exact Jacobian lands on the
  // point in a few steps; an approximate one (e.g. the distortion's
  // derivative left out) does not within them.
  const Camera camera =
      TestCamera(CameraModelId::kOpenCV, {900.0, 950.0, 500.0, 375.0, -0.25, 0.08, 0.001, -0.002});
  const Eigen::Vector3d X(812.25, -433.5, 17.125);
  std::vector<TriangulationView> views;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d center(700.0 + 70.0 * i, -520.0 + 40.0 * (i % 2), 110.0);
    const Eigen::Matrix3d tilt =
        Eigen::AngleAxisd(0.15 * (i - 1.5), Eigen::Vector3d::UnitX()).toRotationMatrix();
    Matrix3x4d P = NadirPose(center);
    P.leftCols<3>() = tilt * P.leftCols<3>();
    P.col(3) = -P.leftCols<3>() * center;
    views.push_back(View(camera, P, X));
  }
  Eigen::Vector3d estimate = X + Eigen::Vector3d(2.0, -1.5, 3.0);
  const double error = RefinePoint(views, 4, LossFunctionType::kTrivial, 1.0, &estimate);
  EXPECT_LT((estimate - X).norm(), 1e-6);
  EXPECT_LT(error, 1e-6);
}

TEST(TriangulationTest, RobustRefinementDownweightsAnOutlierObservation) {
  // Six nadir views, one observation 40 px off: under Cauchy at 1 px the
  // refined point stays near the five that agree; plain squares drag it.
  const Camera camera = TestCamera();
  const Eigen::Vector3d X(5.0, -3.0, 1.0);
  std::vector<TriangulationView> views;
  for (int i = 0; i < 6; ++i) {
    views.push_back(
        View(camera, NadirPose(Eigen::Vector3d(-20.0 + 8.0 * i, 3.0 * (i % 2), 80.0)), X));
  }
  views[2].pixel += Eigen::Vector2d(40.0, -25.0);
  Eigen::Vector3d robust = X + Eigen::Vector3d(0.5, 0.5, -0.5), plain = robust;
  RefinePoint(views, 20, LossFunctionType::kCauchy, 1.0, &robust);
  RefinePoint(views, 20, LossFunctionType::kTrivial, 1.0, &plain);
  EXPECT_LT((robust - X).norm(), 0.05);
  EXPECT_GT((plain - X).norm(), 5.0 * (robust - X).norm());
}

TEST(TriangulationTest, TriangulationAngle) {
  const Eigen::Vector3d X(0, 0, 0);
  const std::vector<Eigen::Vector3d> centers = {{-10, 0, 10}, {10, 0, 10}, {0, 1, 10}};
  EXPECT_NEAR(MaxTriangulationAngleDeg(centers, X), 90.0, 1e-9);
}

TEST(TriangulationTest, RejectsPointsBehindTheCameras) {
  // A point above nadir cameras: its rays meet behind them, so every
  // projection is consistent but the depths are negative.
  const Camera camera = TestCamera();
  const Eigen::Vector3d X(3, 4, 200);
  std::vector<TriangulationView> views;
  for (int i = 0; i < 3; ++i) {
    views.push_back(View(camera, NadirPose(Eigen::Vector3d(10.0 * i, 0, 100)), X));
  }
  TriangulationOptions options;
  TriangulatedPoint point;
  EXPECT_EQ(TriangulatePoint(views, options, &point), TriangulationStatus::kNegativeDepth);
  options.robust = false;
  EXPECT_EQ(TriangulatePoint(views, options, &point), TriangulationStatus::kNegativeDepth);
}

TEST(TriangulationTest, RejectsSmallTriangulationAngle) {
  const Camera camera = TestCamera();
  const Eigen::Vector3d X(3, 4, 0);
  std::vector<TriangulationView> views = {
      View(camera, NadirPose(Eigen::Vector3d(0, 0, 100)), X),
      View(camera, NadirPose(Eigen::Vector3d(1.5, 0, 100)), X)};  // ~0.86 degrees
  TriangulationOptions options;
  TriangulatedPoint point;
  EXPECT_EQ(TriangulatePoint(views, options, &point), TriangulationStatus::kSmallAngle);
  options.min_tri_angle_deg = 0.5;
  EXPECT_EQ(TriangulatePoint(views, options, &point), TriangulationStatus::kSuccess);
}

TEST(TriangulationTest, RobustVariantDropsTheOutlier) {
  const Camera camera = TestCamera();
  const Eigen::Vector3d X(3, 4, 0);
  std::vector<TriangulationView> views;
  for (int i = 0; i < 5; ++i) {
    views.push_back(View(camera, NadirPose(Eigen::Vector3d(15.0 * i, 3.0 * i, 100)), X));
  }
  views[2].pixel += Eigen::Vector2d(25, -18);  // a wrong match
  TriangulationOptions options;
  options.robust = false;
  TriangulatedPoint point;
  EXPECT_EQ(TriangulatePoint(views, options, &point), TriangulationStatus::kLargeReprojError);
  options.robust = true;
  ASSERT_EQ(TriangulatePoint(views, options, &point), TriangulationStatus::kSuccess);
  EXPECT_EQ(point.inliers, (std::vector<int>{0, 1, 3, 4}));
  EXPECT_LT((point.xyz - X).norm(), 1e-6);
}

TEST(TriangulationTest, TooFewObservations) {
  const Camera camera = TestCamera();
  std::vector<TriangulationView> views = {
      View(camera, NadirPose(Eigen::Vector3d(0, 0, 100)), Eigen::Vector3d(1, 1, 0))};
  TriangulatedPoint point;
  EXPECT_EQ(TriangulatePoint(views, TriangulationOptions(), &point),
            TriangulationStatus::kTooFewObservations);
}

TEST(TriangulationTest, TriangulateSceneBuildsTheModel) {
  test::SyntheticSceneOptions scene_options;
  scene_options.num_points = 500;
  const test::SyntheticScene synthetic = test::MakeSyntheticScene(scene_options);
  const Scene& scene = synthetic.scene;

  // Drop one image and mask one observation of the first long track.
  std::vector<ImagePose> poses = synthetic.poses;
  poses[3].registered = false;
  ObservationMask keep(scene.tracks.size());
  for (size_t t = 0; t < scene.tracks.size(); ++t) {
    keep[t].assign(scene.tracks[t].observations.size(), 1);
  }
  size_t masked_track = 0;
  while (scene.tracks[masked_track].observations.size() < 4) ++masked_track;
  keep[masked_track][0] = 0;

  TriangulationStats stats;
  const Reconstruction model =
      TriangulateScene(scene, poses, &keep, TriangulationOptions(), &stats);
  EXPECT_EQ(model.images.size(), scene.images.size() - 1);
  EXPECT_EQ(model.cameras.size(), 1u);
  EXPECT_EQ(stats.num_points, model.points3D.size());
  EXPECT_GT(model.points3D.size(), scene.tracks.size() * 9 / 10);
  // Every keypoint is a points2D entry; ids are track index + 1.
  for (const Image& image : model.images) {
    EXPECT_NE(image.image_id, scene.images[3].image_id);
    const SceneImage& scene_image = scene.images[image.image_id - 1];
    ASSERT_EQ(image.points2D.size(), scene_image.keypoints.size());
  }
  size_t checked = 0;
  double sum_error = 0.0;
  for (const Point3D& point : model.points3D) {
    const Track& track = scene.tracks[TrackIndexOfPoint3DId(point.point3D_id)];
    const Eigen::Vector3d truth =
        synthetic.ground_truth.points3D[TrackIndexOfPoint3DId(point.point3D_id)].xyz;
    EXPECT_LT((point.xyz - truth).norm(), 2.0);  // 0.5 px noise, 30 m baselines at 100 m
    sum_error += (point.xyz - truth).norm();
    EXPECT_LT(point.error, 4.0);
    for (const TrackElement& element : point.track) {
      const Image* image = model.FindImage(element.image_id);
      ASSERT_NE(image, nullptr);
      EXPECT_EQ(image->points2D[element.point2D_idx].point3D_id, point.point3D_id);
    }
    if (point.point3D_id - 1 == masked_track) {
      const uint32_t masked_image = scene.images[track.observations[0].image_index].image_id;
      for (const TrackElement& element : point.track) EXPECT_NE(element.image_id, masked_image);
    }
    ++checked;
  }
  EXPECT_EQ(checked, model.points3D.size());
  EXPECT_LT(sum_error / checked, 0.3);
  EXPECT_EQ(model.NumObservations(), stats.num_observations);
}

TEST(TriangulationTest, RetriangulateSceneRecoversDroppedObservations) {
  test::SyntheticSceneOptions scene_options;
  scene_options.num_points = 300;
  const test::SyntheticScene synthetic = test::MakeSyntheticScene(scene_options);
  Reconstruction model =
      TriangulateScene(synthetic.scene, synthetic.poses, nullptr, TriangulationOptions());
  const size_t num_observations = model.NumObservations();
  // Unlink half of the points entirely.
  for (size_t p = 0; p < model.points3D.size(); p += 2) {
    for (const TrackElement& element : model.points3D[p].track) {
      model.FindImage(element.image_id)->points2D[element.point2D_idx].point3D_id =
          kInvalidPoint3DId;
    }
    model.points3D[p].track.clear();
  }
  const TriangulationStats stats =
      RetriangulateScene(synthetic.scene, nullptr, TriangulationOptions(), &model);
  EXPECT_EQ(model.NumObservations(), num_observations);
  EXPECT_EQ(stats.num_points, model.points3D.size());
}

TEST(LossFunction, NamesAndCeresLossesWithTheScaleInPixels) {
  EXPECT_EQ(LossFunctionTypeFromName("Cauchy"), LossFunctionType::kCauchy);
  EXPECT_EQ(LossFunctionTypeFromName("soft_l1"), LossFunctionType::kSoftL1);
  EXPECT_THROW(LossFunctionTypeFromName("tukey"), std::exception);
  double rho[3];
  EXPECT_EQ(MakeLossFunction(LossFunctionType::kTrivial, 2.0), nullptr);
  EvaluateLoss(nullptr, 9.0, rho);
  EXPECT_EQ(rho[0], 9.0);
  EXPECT_EQ(rho[1], 1.0);
  // Huber at 2 px: squares up to 2 px, linear beyond (rho = 2 c r - c^2).
  const auto huber = MakeLossFunction(LossFunctionType::kHuber, 2.0);
  EvaluateLoss(huber.get(), 3.0, rho);
  EXPECT_DOUBLE_EQ(rho[0], 3.0);
  EvaluateLoss(huber.get(), 9.0, rho);
  EXPECT_DOUBLE_EQ(rho[0], 2.0 * 2.0 * 3.0 - 4.0);
  EXPECT_DOUBLE_EQ(rho[1], 2.0 / 3.0);  // the IRLS weight of a 3 px residual
  // Cauchy at 2 px: rho = c^2 log(1 + s / c^2).
  const auto cauchy = MakeLossFunction(LossFunctionType::kCauchy, 2.0);
  EvaluateLoss(cauchy.get(), 12.0, rho);
  EXPECT_DOUBLE_EQ(rho[0], 4.0 * std::log(4.0));
  EXPECT_DOUBLE_EQ(rho[1], 0.25);
}

}  // namespace
}  // namespace deepaat
