// Camera models: COLMAP parameter order, projection formulas, iterative
// undistortion round trips, bad model ids.
#include "colmap_ext/camera_models.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "colmap_ext/util/error.h"

namespace deepaat {
namespace {

Camera MakeCamera(CameraModelId model, std::vector<double> params) {
  Camera camera;
  camera.camera_id = 1;
  camera.model = model;
  camera.width = 1600;
  camera.height = 1200;
  camera.params = std::move(params);
  return camera;
}

// Strongly distorted but monotonic within the image, like a wide drone lens.
std::vector<Camera> AllModels() {
  return {
      MakeCamera(CameraModelId::kSimplePinhole, {1000, 800, 600}),
      MakeCamera(CameraModelId::kPinhole, {1000, 1020, 790, 610}),
      MakeCamera(CameraModelId::kSimpleRadial, {1100, 805, 598, -0.08}),
      MakeCamera(CameraModelId::kRadial, {1100, 805, 598, -0.1, 0.03}),
      MakeCamera(CameraModelId::kOpenCV, {1100, 1090, 805, 598, -0.1, 0.03, 0.001, -0.002}),
  };
}

TEST(CameraModels, NamesIdsAndParamCountsFollowColmap) {
  const std::vector<std::pair<std::string, int>> expected = {
      {"SIMPLE_PINHOLE", 3}, {"PINHOLE", 4}, {"SIMPLE_RADIAL", 4}, {"RADIAL", 5}, {"OPENCV", 8}};
  for (int id = 0; id < 5; ++id) {
    const CameraModelId model = CameraModelFromId(id);
    EXPECT_EQ(CameraModelName(model), expected[id].first);
    EXPECT_EQ(CameraModelNumParams(model), expected[id].second);
    EXPECT_EQ(CameraModelFromName(expected[id].first), model);
  }
  const Camera opencv = AllModels()[4];
  EXPECT_EQ(opencv.FocalLengthIdxs(), (std::vector<int>{0, 1}));
  EXPECT_EQ(opencv.PrincipalPointIdxs(), (std::vector<int>{2, 3}));
  EXPECT_EQ(opencv.ExtraParamsIdxs(), (std::vector<int>{4, 5, 6, 7}));
  const Camera radial = AllModels()[3];
  EXPECT_EQ(radial.FocalLengthIdxs(), (std::vector<int>{0}));
  EXPECT_EQ(radial.ExtraParamsIdxs(), (std::vector<int>{3, 4}));
  EXPECT_DOUBLE_EQ(opencv.MeanFocalLength(), 1095.0);
}

TEST(CameraModels, ProjectionMatchesColmapFormulas) {
  const double u = 0.3, v = -0.2, r2 = u * u + v * v;
  {
    const Camera camera = AllModels()[2];  // SIMPLE_RADIAL f, cx, cy, k
    const Eigen::Vector2d pixel = camera.CamToImage({u, v});
    EXPECT_NEAR(pixel.x(), 1100 * u * (1 - 0.08 * r2) + 805, 1e-9);
    EXPECT_NEAR(pixel.y(), 1100 * v * (1 - 0.08 * r2) + 598, 1e-9);
  }
  {
    const Camera camera = AllModels()[4];  // OPENCV fx, fy, cx, cy, k1, k2, p1, p2
    const double k1 = -0.1, k2 = 0.03, p1 = 0.001, p2 = -0.002;
    const double radial = k1 * r2 + k2 * r2 * r2;
    const double du = u * radial + 2 * p1 * u * v + p2 * (r2 + 2 * u * u);
    const double dv = v * radial + 2 * p2 * u * v + p1 * (r2 + 2 * v * v);
    const Eigen::Vector2d pixel = camera.CamToImage({u, v});
    EXPECT_NEAR(pixel.x(), 1100 * (u + du) + 805, 1e-9);
    EXPECT_NEAR(pixel.y(), 1090 * (v + dv) + 598, 1e-9);
  }
}

TEST(CameraModels, PrincipalPointMapsToOpticalAxis) {
  for (const Camera& camera : AllModels()) {
    const std::vector<int> pp = camera.PrincipalPointIdxs();
    const Eigen::Vector2d centre(camera.params[pp[0]], camera.params[pp[1]]);
    EXPECT_LT(camera.ImageToCam(centre).norm(), 1e-12) << CameraModelName(camera.model);
  }
}

TEST(CameraModels, CalibrationMatrixIsTheDistortionFreeProjection) {
  // K [u v 1]^T is CamToImage without distortion: exact for the pinhole
  // models, and the distorted models' K holds their f and principal point.
  for (const Camera& camera : AllModels()) {
    Camera pinhole = camera;
    for (const int idx : camera.ExtraParamsIdxs()) pinhole.params[idx] = 0.0;
    const Eigen::Vector2d normalized(0.3, -0.2);
    const Eigen::Vector2d pixel =
        (camera.CalibrationMatrix() * normalized.homogeneous()).hnormalized();
    EXPECT_LT((pixel - pinhole.CamToImage(normalized)).norm(), 1e-9)
        << CameraModelName(camera.model);
    EXPECT_EQ(camera.CalibrationMatrix().row(2), Eigen::RowVector3d(0, 0, 1));
  }
  EXPECT_EQ(AllModels()[1].CalibrationMatrix()(1, 1), 1020.0);  // PINHOLE fy
}

TEST(CameraModels, UndistortDistortRoundTripsOverTheImage) {
  std::mt19937 rng(7);
  for (const Camera& camera : AllModels()) {
    std::uniform_real_distribution<double> xs(0.5, camera.width - 0.5),
        ys(0.5, camera.height - 0.5);
    double max_pixel_error = 0, max_normalized_error = 0;
    for (int i = 0; i < 2000; ++i) {
      const Eigen::Vector2d pixel(xs(rng), ys(rng));
      const Eigen::Vector2d normalized = camera.ImageToCam(pixel);
      max_pixel_error = std::max(max_pixel_error, (camera.CamToImage(normalized) - pixel).norm());
      const Eigen::Vector2d back = camera.ImageToCam(camera.CamToImage(normalized));
      max_normalized_error = std::max(max_normalized_error, (back - normalized).norm());
    }
    EXPECT_LT(max_pixel_error, 1e-6) << CameraModelName(camera.model);
    EXPECT_LT(max_normalized_error, 1e-9) << CameraModelName(camera.model);
  }
}

TEST(CameraModels, DistortionIsActuallyApplied) {
  // A corner pixel of a distorted camera must not undistort to the pinhole
  // position (guards against a model silently ignoring its extra params).
  for (const Camera& camera : AllModels()) {
    if (camera.ExtraParamsIdxs().empty()) continue;
    Camera pinhole = camera;
    for (const int idx : camera.ExtraParamsIdxs()) pinhole.params[idx] = 0;
    const Eigen::Vector2d corner(10, 10);
    EXPECT_GT((camera.ImageToCam(corner) - pinhole.ImageToCam(corner)).norm(), 1e-3)
        << CameraModelName(camera.model);
  }
}

TEST(CameraModels, UnknownModelsAreErrors) {
  for (const int id : {-1, 5, 6, 11, 99}) {
    EXPECT_FALSE(IsSupportedCameraModel(id));
    EXPECT_THROW(CameraModelFromId(id), Error) << id;
  }
  EXPECT_THROW(CameraModelFromName("FULL_OPENCV"), Error);
  Camera camera = AllModels()[2];
  camera.params.pop_back();
  EXPECT_THROW(camera.Validate(), Error);
  EXPECT_THROW(camera.ImageToCam({1, 1}), Error);
}

}  // namespace
}  // namespace deepaat
