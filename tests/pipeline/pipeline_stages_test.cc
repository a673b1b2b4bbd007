// Library-level tests of the mapper stages that need no survey: GPS
// baseline rotations, image removal, model splitting and atomic output.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>

#include "colmap_ext/error.h"
#include "colmap_ext/model_io.h"
#include "mapper/pipeline/gps_pose_initializer.h"
#include "mapper/pipeline/image_checks.h"
#include "mapper/pipeline/model_output.h"
#include "tests/test_util.h"

namespace deepaat {
namespace {

namespace fs = std::filesystem;

TEST(GpsBaseline, NadirRotationLooksDownWithImageTopForward) {
  const Eigen::Vector3d forward = Eigen::Vector3d(1, 1, 0).normalized();
  const Eigen::Matrix3d R = NadirRotation(forward);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  EXPECT_TRUE((R * R.transpose()).isIdentity(1e-12));
  // A ground point below the camera is on the optical axis, in front.
  const Eigen::Vector3d below = R * Eigen::Vector3d(0, 0, -10);
  EXPECT_NEAR(below.x(), 0.0, 1e-12);
  EXPECT_NEAR(below.y(), 0.0, 1e-12);
  EXPECT_GT(below.z(), 0.0);
  // A point ahead (along the flight) appears in the upper image half (y < 0).
  EXPECT_LT((R * (Eigen::Vector3d(0, 0, -10) + forward)).y(), 0.0);
}

TEST(GpsBaseline, FlightDirectionsFollowStripsAndIgnoreTurns) {
  Scene scene;
  // Two strips: east along y = 0, then back west along y = 50.
  for (int k = 0; k < 5; ++k) {
    SceneImage image;
    image.gps_enu = Eigen::Vector3d(10.0 * k, 0, 100);
    scene.images.push_back(image);
  }
  for (int k = 4; k >= 0; --k) {
    SceneImage image;
    image.gps_enu = Eigen::Vector3d(10.0 * k, 50, 100);
    scene.images.push_back(image);
  }
  const auto directions = EstimateFlightDirections(scene);
  for (int k = 0; k < 5; ++k) EXPECT_NEAR(directions[k].x(), 1.0, 1e-9) << k;
  for (int k = 5; k < 10; ++k) EXPECT_NEAR(directions[k].x(), -1.0, 1e-9) << k;
}

// Two components: images 1, 2 (points 1, 2) and image 3, 4, 5 (point 3).
SparseModel TwoComponentModel() {
  SparseModel model;
  Camera camera;
  camera.camera_id = 1;
  camera.model = CameraModelId::kSimplePinhole;
  camera.width = 100;
  camera.height = 100;
  camera.params = {100, 50, 50};
  model.cameras.push_back(camera);
  for (uint32_t id = 1; id <= 5; ++id) {
    ModelImage image;
    image.image_id = id;
    image.camera_id = 1;
    image.name = "img" + std::to_string(id);
    image.tvec = Eigen::Vector3d(-double(id), 0, 10);
    image.points2D.resize(2);
    model.images.push_back(image);
  }
  auto add_point = [&](uint64_t id, std::vector<uint32_t> images, uint32_t idx) {
    ModelPoint3D point;
    point.point3D_id = id;
    for (uint32_t image_id : images) {
      point.track.push_back({image_id, idx});
      model.images[image_id - 1].points2D[idx].point3D_id = id;
    }
    model.points3D.push_back(point);
  };
  add_point(1, {1, 2}, 0);
  add_point(2, {1, 2}, 1);
  add_point(3, {3, 4, 5}, 0);
  model.RebuildIndex();
  return model;
}

TEST(ImageChecks, RemovingAnImageDropsPointsLeftWithOneView) {
  SparseModel model = TwoComponentModel();
  RemoveImages({2, 5}, &model);
  EXPECT_EQ(model.images.size(), 3u);
  ASSERT_EQ(model.points3D.size(), 1u);  // points 1, 2 had only images 1, 2
  EXPECT_EQ(model.points3D[0].point3D_id, 3u);
  EXPECT_EQ(model.points3D[0].track.size(), 2u);
  EXPECT_EQ(model.FindImage(1)->points2D[0].point3D_id, kInvalidPoint3DId);
  EXPECT_EQ(model.FindImage(3)->points2D[0].point3D_id, 3u);
}

TEST(ModelOutput, SplitsByComponentLargestFirst) {
  const auto parts = SplitModel(TwoComponentModel(), {{1, 2}, {3, 4, 5}}, 2);
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_EQ(parts[0].images.size(), 3u);
  EXPECT_EQ(parts[0].points3D.size(), 1u);
  EXPECT_EQ(parts[1].images.size(), 2u);
  EXPECT_EQ(parts[1].points3D.size(), 2u);
  EXPECT_EQ(SplitModel(TwoComponentModel(), {{1, 2}, {3, 4, 5}}, 3).size(), 1u);
}

TEST(ModelOutput, WritesEveryComponentWithOriginAndNoStagingLeft) {
  test::TempDir temp;
  const auto parts = SplitModel(TwoComponentModel(), {{1, 2}, {3, 4, 5}}, 2);
  const EnuFrame frame(47.0, 8.0, 400.0);
  CheckOutputPath(temp.path().string());
  const auto written = WriteModels(parts, frame, temp.path().string(), ModelOutputOptions());
  ASSERT_EQ(written.size(), 2u);
  size_t entries = 0;
  for (const auto& entry : fs::directory_iterator(temp.path())) {
    ++entries;
    EXPECT_TRUE(entry.path().filename() == "0" || entry.path().filename() == "1");
  }
  EXPECT_EQ(entries, 2u);
  EXPECT_EQ(ReadModel(temp / "0").images.size(), 3u);
  EXPECT_NEAR(EnuFrame::Read(temp / "1/origin.txt").origin_wgs84().x(), 47.0, 1e-9);
  // A second run must not overwrite: checked up front, and at the rename.
  EXPECT_THROW(CheckOutputPath(temp.path().string()), Error);
  EXPECT_THROW(WriteModels(parts, frame, temp.path().string(), ModelOutputOptions()), Error);
  EXPECT_EQ(std::distance(fs::directory_iterator(temp.path()), fs::directory_iterator()), 2)
      << "a failed write left a staging folder behind";
}

}  // namespace
}  // namespace deepaat
