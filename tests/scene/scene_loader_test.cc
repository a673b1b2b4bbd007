#include "mapper/scene/scene_loader.h"

#include <gtest/gtest.h>

#include "colmap_ext/database_writer.h"
#include "colmap_ext/util/error.h"
#include "tests/test_util.h"

namespace deepaat {
namespace {

// Three images of one camera; keypoint k of every image is the same point
// for k < 20, matched in pairs (1,2) and (2,3); pair (1,3) has 5 matches only.
void WriteTestDatabase(const std::string& path, bool gps_for_all) {
  DatabaseWriter writer(path);
  Camera camera;
  camera.camera_id = 1;
  camera.model = CameraModelId::kSimpleRadial;
  camera.width = 800;
  camera.height = 600;
  camera.params = {700, 400, 300, 0.0};
  writer.WriteCamera(camera);
  for (uint32_t id = 1; id <= 3; ++id) {
    DatabaseImage image;
    image.image_id = id;
    image.name = "image" + std::to_string(id) + ".jpg";
    image.camera_id = 1;
    if (gps_for_all || id != 2) {
      PositionPrior prior;
      prior.position = Eigen::Vector3d(47.0 + 0.0001 * id, 8.0, 500.0 + id);
      image.position_prior = prior;
    }
    writer.WriteImage(image);
    FeatureKeypoints keypoints(30, 6);
    FeatureDescriptors descriptors(30, 128);
    for (int k = 0; k < 30; ++k) {
      keypoints.row(k) << 10.0f * k + id, 5.0f * k, 1, 0, 0, 1;
      descriptors.row(k).setConstant(static_cast<uint8_t>(k + 100 * (id - 1)));
    }
    writer.WriteKeypoints(id, keypoints);
    writer.WriteDescriptors(id, descriptors);
  }
  auto geometry = [](uint32_t a, uint32_t b, int n) {
    TwoViewGeometry g;
    g.image_id1 = a;
    g.image_id2 = b;
    g.config = TwoViewConfig::kCalibrated;
    g.inlier_matches.resize(n, 2);
    for (int k = 0; k < n; ++k) g.inlier_matches.row(k) << k, k;
    return g;
  };
  writer.WriteTwoViewGeometry(geometry(1, 2, 20));
  writer.WriteTwoViewGeometry(geometry(2, 3, 20));
  writer.WriteTwoViewGeometry(geometry(1, 3, 5));
  writer.Commit();
}

TEST(SceneLoaderTest, LoadsImagesGpsTracksAndDescriptors) {
  test::TempDir dir;
  WriteTestDatabase(dir / "database.db", true);
  const Database database(dir / "database.db");
  const Scene scene = LoadScene(database, SceneLoaderOptions());
  ASSERT_EQ(scene.images.size(), 3u);
  ASSERT_EQ(scene.cameras.size(), 1u);
  EXPECT_EQ(scene.images[1].name, "image2.jpg");
  EXPECT_EQ(scene.images[1].keypoints.size(), 30u);
  EXPECT_EQ(scene.images[1].keypoints[3], Eigen::Vector2d(32.0, 15.0));
  // Origin = mean GPS; image 2 sits at the mean.
  EXPECT_NEAR(scene.enu_frame.origin_wgs84().x(), 47.0002, 1e-12);
  EXPECT_NEAR(scene.enu_frame.origin_wgs84().z(), 502.0, 1e-9);
  for (const SceneImage& image : scene.images) EXPECT_TRUE(image.has_gps);
  EXPECT_LT(scene.images[1].gps_enu.norm(), 1e-6);
  EXPECT_NEAR(scene.images[2].gps_enu.y(), 11.1, 0.1);  // 0.0001 deg north
  EXPECT_NEAR(scene.images[2].gps_enu.z(), 1.0, 1e-3);
  // (1, 3) has too few matches; tracks: keypoints 0..19 through 3 images.
  EXPECT_EQ(scene.image_pairs.size(), 2u);
  ASSERT_EQ(scene.tracks.size(), 20u);
  for (const Track& track : scene.tracks) EXPECT_EQ(track.observations.size(), 3u);
  // Descriptors of tracked keypoints only, row per observation.
  ASSERT_EQ(scene.descriptors.rows(), 60);
  for (size_t t = 0; t < scene.tracks.size(); ++t) {
    for (size_t k = 0; k < 3; ++k) {
      const TrackObservation& obs = scene.tracks[t].observations[k];
      EXPECT_EQ(scene.descriptors(scene.descriptor_rows[t][k], 5),
                static_cast<uint8_t>(obs.point2D_idx + 100 * obs.image_index));
    }
  }
}

TEST(SceneLoaderTest, ImageListAndMatchThreshold) {
  test::TempDir dir;
  WriteTestDatabase(dir / "database.db", true);
  const Database database(dir / "database.db");
  SceneLoaderOptions options;
  options.image_names = {"image1.jpg", "image3.jpg"};
  options.load_descriptors = false;
  EXPECT_TRUE(LoadScene(database, options).tracks.empty());  // only 5 matches
  options.min_num_matches = 5;
  const Scene scene = LoadScene(database, options);
  ASSERT_EQ(scene.images.size(), 2u);
  EXPECT_EQ(scene.tracks.size(), 5u);
  EXPECT_EQ(scene.descriptors.rows(), 0);
  options.image_names = {"image1.jpg", "nope.jpg"};
  EXPECT_THROW(LoadScene(database, options), Error);
}

TEST(SceneLoaderTest, MissingGpsIsAClearError) {
  test::TempDir dir;
  WriteTestDatabase(dir / "database.db", false);
  const Database database(dir / "database.db");
  try {
    LoadScene(database, SceneLoaderOptions());
    FAIL() << "no error";
  } catch (const Error& error) {
    const std::string what = error.what();
    EXPECT_NE(what.find("1 of 3 images have no GPS"), std::string::npos) << what;
    EXPECT_NE(what.find("image2.jpg"), std::string::npos) << what;
  }
  SceneLoaderOptions options;
  options.require_gps = false;
  const Scene scene = LoadScene(database, options);
  EXPECT_FALSE(scene.images[1].has_gps);
  EXPECT_TRUE(scene.images[0].has_gps);
}

TEST(SceneLoaderTest, RealDatabase) {
  DEEPAAT_REQUIRE_SHARED_DATA_SET(dataset, "odm_test_data");
  const Database database(dataset + "/database.db");
  const Scene scene = LoadScene(database, SceneLoaderOptions());
  EXPECT_EQ(scene.images.size(), 57u);
  EXPECT_EQ(scene.cameras.size(), 2u);
  EXPECT_GT(scene.tracks.size(), 10000u);
  EXPECT_EQ(static_cast<size_t>(scene.descriptors.rows()), scene.NumObservations());
  // Survey extent: images within a few hundred metres of the mean.
  for (const SceneImage& image : scene.images) {
    EXPECT_TRUE(image.has_gps);
    EXPECT_LT(image.gps_enu.head<2>().norm(), 1000.0);
  }
}

}  // namespace
}  // namespace deepaat
