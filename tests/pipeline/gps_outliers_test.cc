// GPS outliers judged by the images (gps_outliers.h) and the resection
// that places an image by its own observations (resection.h), on synthetic
// blocks.
#include "mapper/pipeline/gps_outliers.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <random>

#include "mapper/sfm/resection.h"
#include "mapper/sfm/similarity_alignment.h"
#include "tests/sfm/synthetic_scene.h"

namespace deepaat {
namespace {

// A grid of centres (400 x 300 m) and GPS = a similarity of them plus
// Gaussian noise of `noise_m` per axis.
void GridWithGps(double noise_m, std::vector<Eigen::Vector3d>* centers,
                 std::vector<Eigen::Vector3d>* gps) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, noise_m);
  Sim3 to_gps;
  to_gps.scale = 1.7;
  to_gps.R = Eigen::AngleAxisd(0.4, Eigen::Vector3d(0.2, 0.1, 1.0).normalized()).matrix();
  to_gps.t = Eigen::Vector3d(100, -40, 12);
  for (int x = 0; x < 8; ++x) {
    for (int y = 0; y < 6; ++y) {
      centers->emplace_back(x * 50.0 / 1.7, y * 50.0 / 1.7, 0.3 * x);
      gps->push_back(to_gps.Apply(centers->back()) +
                     Eigen::Vector3d(noise(rng), noise(rng), 2.0 * noise(rng)));
    }
  }
}

TEST(GpsResiduals, TheBlocksOwnScaleNamesTheMovedFixesOnly) {
  std::vector<Eigen::Vector3d> centers, gps;
  GridWithGps(1.0, &centers, &gps);
  const std::vector<std::pair<size_t, double>> moved = {
      {0, 20.0}, {1, 20.0}, {17, 50.0}, {30, 100.0}};
  for (const auto& [k, metres] : moved) gps[k] += Eigen::Vector3d(0.6, 0.8, 0.0) * metres;
  const GpsResidualJudgement judgement = JudgeGpsResiduals(GpsOutlierOptions(), centers, gps);
  ASSERT_TRUE(judgement.valid);
  for (size_t k = 0; k < centers.size(); ++k) {
    const bool is_moved =
        std::any_of(moved.begin(), moved.end(), [&](const auto& m) { return m.first == k; });
    EXPECT_EQ(judgement.outlier[k] != 0, is_moved) << k << ": " << judgement.residual_m[k] << " m";
  }
  // The similarity was fitted without the moved fixes: their residuals are
  // the offsets, the others' the noise.
  EXPECT_NEAR(judgement.residual_m[17], 50.0, 4.0);
  EXPECT_NEAR(judgement.residual_m[30], 100.0, 4.0);
  EXPECT_GT(judgement.median_m, 0.8);
  EXPECT_LT(judgement.median_m, 4.0);
  EXPECT_LT(judgement.threshold_m, 15.0);
}

TEST(GpsResiduals, TheFloorKeepsATightGpsFromNamingItsNoise) {
  std::vector<Eigen::Vector3d> centers, gps;
  GridWithGps(0.02, &centers, &gps);          // RTK-grade
  gps[5] += Eigen::Vector3d(6.0, 0.0, 0.0);   // below the floor
  gps[9] += Eigen::Vector3d(0.0, 12.0, 0.0);  // above it
  GpsOutlierOptions options;
  const GpsResidualJudgement judgement = JudgeGpsResiduals(options, centers, gps);
  ASSERT_TRUE(judgement.valid);
  EXPECT_EQ(judgement.threshold_m, options.min_threshold_m);
  EXPECT_EQ(std::count(judgement.outlier.begin(), judgement.outlier.end(), 1), 1);
  EXPECT_TRUE(judgement.outlier[9]);
  EXPECT_FALSE(JudgeGpsResiduals(options, {centers[0], centers[1]}, {gps[0], gps[1]}).valid);
}

// The world points and pixels of scene image `i`'s tracks (truth).
void Correspondences(const test::SyntheticScene& synthetic, uint32_t i,
                     std::vector<Eigen::Vector2d>* pixels, std::vector<Eigen::Vector3d>* points) {
  for (size_t t = 0; t < synthetic.scene.tracks.size(); ++t) {
    for (const TrackObservation& obs : synthetic.scene.tracks[t].observations) {
      if (obs.image_index != i) continue;
      pixels->push_back(synthetic.scene.images[i].keypoints[obs.point2D_idx]);
      points->push_back(synthetic.ground_truth.FindPoint3D(Point3DIdOfTrack(t))->xyz);
    }
  }
}

TEST(Resection, PlacesAnImageByItsObservationsDespiteWrongMatches) {
  const test::SyntheticScene synthetic = test::MakeSyntheticScene(test::SyntheticSceneOptions());
  const uint32_t i = 8;
  std::vector<Eigen::Vector2d> pixels;
  std::vector<Eigen::Vector3d> points;
  Correspondences(synthetic, i, &pixels, &points);
  ASSERT_GT(points.size(), 200u);
  // A third of the correspondences wrong (pixels anywhere in the image).
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> x(0, 1000), y(0, 750);
  for (size_t k = 0; k < pixels.size(); k += 3) pixels[k] = Eigen::Vector2d(x(rng), y(rng));
  const Resection pose =
      ResectCamera(synthetic.scene.cameras[0], pixels, points, ResectionOptions());
  ASSERT_TRUE(pose.success);
  // 0.5 px keypoint noise at f = 1000 px: centimetres and a few hundredths
  // of a degree (a pose pulled by the wrong third would be metres off).
  EXPECT_LT((pose.cam_from_world.Center() - synthetic.poses[i].cam_from_world.Center()).norm(),
            0.2);
  EXPECT_LT(
      pose.cam_from_world.rotation.angularDistance(synthetic.poses[i].cam_from_world.rotation) *
          180 / M_PI,
      0.1);
  EXPECT_GT(pose.num_inliers, points.size() / 2);
  EXPECT_LT(pose.num_inliers, points.size() * 3 / 4);
}

TEST(Resection, TooFewCorrespondencesDetermineNoPose) {
  const test::SyntheticScene synthetic = test::MakeSyntheticScene(test::SyntheticSceneOptions());
  std::vector<Eigen::Vector2d> pixels;
  std::vector<Eigen::Vector3d> points;
  Correspondences(synthetic, 3, &pixels, &points);
  pixels.resize(20);
  points.resize(20);
  EXPECT_FALSE(
      ResectCamera(synthetic.scene.cameras[0], pixels, points, ResectionOptions()).success);
}

// The mapper's situation: two images start at their GPS, 60 m from where
// they were, and turned 15 deg; the first global refinement runs with
// every prior.
TEST(GpsOutliers, MovedFixesAreNamedAndTheirImagesPlacedByTheObservations) {
  test::SyntheticSceneOptions options;
  options.tilt_deg = 5.0;
  const test::SyntheticScene synthetic = test::MakeSyntheticScene(options);
  const Scene& scene = synthetic.scene;
  std::mt19937_64 rng(2);
  std::normal_distribution<double> noise(0.0, 1.0);
  GpsPriors gps;
  for (const SceneImage& image : scene.images) {
    gps[image.image_id].position = synthetic.true_centers.at(image.image_id).position +
                                   Eigen::Vector3d(noise(rng), noise(rng), 2.0 * noise(rng));
  }
  std::vector<ImagePose> start = synthetic.poses;
  const std::vector<uint32_t> moved = {7, 16};  // scene indices
  for (uint32_t i : moved) {
    const uint32_t id = scene.images[i].image_id;
    gps[id].position += Eigen::Vector3d(i == 7 ? 60.0 : 0.0, i == 7 ? 0.0 : 60.0, 0.0);
    Rigid3d& cam_from_world = start[i].cam_from_world;
    cam_from_world.rotation =
        Eigen::AngleAxisd(15 * M_PI / 180, Eigen::Vector3d(0.3, 0.2, 1).normalized()) *
        cam_from_world.rotation;
    cam_from_world.translation = -(cam_from_world.rotation * gps[id].position);
  }
  GlobalRefinementOptions refinement;
  refinement.triangulation.max_reproj_error_px = 16.0;  // a coarse first triangulation
  Reconstruction model = TriangulateScene(scene, start, nullptr, refinement.triangulation);
  refinement.triangulation = TriangulationOptions();
  RefineGlobally(refinement, &scene, nullptr, &gps, &model);

  const GpsOutlierSummary summary =
      RemoveGpsOutliers(GpsOutlierOptions(), refinement, scene, nullptr, &gps, &model);
  ASSERT_EQ(summary.outliers.size(), 2u);
  std::vector<std::string> named;
  for (const GpsOutlier& outlier : summary.outliers) {
    named.push_back(outlier.image_name);
    EXPECT_NEAR(outlier.residual_m, 60.0, 6.0) << outlier.image_name;
  }
  std::sort(named.begin(), named.end());
  std::vector<std::string> expected = {scene.images[7].name, scene.images[16].name};
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(named, expected);
  EXPECT_FALSE(gps.count(scene.images[7].image_id));
  EXPECT_FALSE(summary.adjustments.empty());

  ASSERT_EQ(model.images.size(), scene.images.size());
  std::vector<Eigen::Vector3d> placed, truth;
  for (const Image& image : model.images) {
    placed.push_back(image.ProjectionCenter());
    truth.push_back(synthetic.true_centers.at(image.image_id).position);
  }
  Sim3 to_truth;
  ASSERT_TRUE(EstimateSim3(placed, truth, &to_truth));
  for (size_t k = 0; k < placed.size(); ++k) {
    EXPECT_LT((to_truth.Apply(placed[k]) - truth[k]).norm(), 0.2) << model.images[k].name;
  }
}

}  // namespace
}  // namespace deepaat
