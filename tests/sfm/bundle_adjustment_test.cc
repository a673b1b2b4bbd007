#include "mapper/sfm/bundle_adjustment.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <regex>

#include "colmap_ext/util/error.h"
#include "mapper/io/sparse_model_conversion.h"
#include "mapper/pipeline/evaluation.h"
#include "mapper/sfm/observation_filters.h"
#include "mapper/sfm/similarity_alignment.h"
#include "tests/sfm/synthetic_scene.h"
#include "tests/test_util.h"

namespace deepaat {
namespace {

// Largest centre / rotation error of `model` against the truth, optionally
// after a sim3 alignment.
struct PoseErrors {
  double max_position_m = 0.0;
  double max_rotation_deg = 0.0;
};

PoseErrors CompareToTruth(const Reconstruction& model, const Reconstruction& truth, bool align) {
  EvaluationOptions options;
  options.align = align;
  const EvaluationResult result = Evaluate(model, truth, options);
  return {result.position_error_m.max, result.rotation_error_deg.max};
}

using BundleAdjustmentTest = test::TiltedSyntheticSceneTest;

TEST_F(BundleAdjustmentTest, ConvergesFromPerturbedGroundTruth) {
  BundleAdjustmentOptions options;
  options.max_points_per_image = 0;  // every point in the joint problem
  options.max_num_iterations = 100;
  // The noise level: the optimum reached from the true poses.
  Reconstruction optimum = synthetic_.ground_truth;
  ASSERT_TRUE(BundleAdjust(options, nullptr, &optimum).success);

  // Several degrees and metres off, points a few metres off, focal 2% off
  // and no distortion.
  Reconstruction model = test::PerturbModel(synthetic_.ground_truth, 3.0, 3.0, 2.0, 11);
  model.cameras[0].params[0] *= 1.02;
  model.cameras[0].params[3] = 0.0;
  model.UpdatePointErrors();
  EXPECT_GT(model.MeanReprojectionError(), 20.0);
  const BundleAdjustmentSummary summary = BundleAdjust(options, nullptr, &model);
  ASSERT_TRUE(summary.success) << summary.message;
  EXPECT_LE(summary.final_mean_error_px, 0.5) << summary.ToString();
  EXPECT_LE(model.MeanReprojectionError(), 0.5);
  const PoseErrors to_optimum = CompareToTruth(model, optimum, true);
  EXPECT_LT(to_optimum.max_position_m, 0.04);
  EXPECT_LT(to_optimum.max_rotation_deg, 0.04);
  // The noise level itself (free intrinsics, no GPS: radial distortion
  // trades against a slight bending of this small block) is ~0.12 m and
  // ~0.15 deg for the exact optimum too (checked with tight tolerances and
  // a trivial loss).
  const PoseErrors to_truth = CompareToTruth(optimum, synthetic_.ground_truth, true);
  std::cout << summary.ToString() << "\nto optimum " << to_optimum.max_position_m << " m "
            << to_optimum.max_rotation_deg << " deg; optimum to truth " << to_truth.max_position_m
            << " m " << to_truth.max_rotation_deg << " deg; f " << model.cameras[0].params[0]
            << " k " << model.cameras[0].params[3] << std::endl;
  EXPECT_LT(to_truth.max_position_m, 0.25);
  EXPECT_LT(to_truth.max_rotation_deg, 0.3);
  EXPECT_NEAR(model.cameras[0].params[0], 1000.0, 5.0);
  EXPECT_NEAR(model.cameras[0].params[3], -0.02, 0.005);
  EXPECT_EQ(model.cameras[0].params[1], 500.0);  // principal point fixed
  EXPECT_EQ(model.cameras[0].params[2], 375.0);
}

TEST_F(BundleAdjustmentTest, SubsetStrategyMatchesFullAdjustment) {
  const Reconstruction start = test::PerturbModel(synthetic_.ground_truth, 2.0, 2.0, 1.0, 5);
  Reconstruction full = start, subset = start;
  BundleAdjustmentOptions options;
  options.max_points_per_image = 0;
  const BundleAdjustmentSummary full_summary = BundleAdjust(options, nullptr, &full);
  options.max_points_per_image = 60;
  const BundleAdjustmentSummary subset_summary = BundleAdjust(options, nullptr, &subset);
  ASSERT_TRUE(subset_summary.success);
  EXPECT_GT(subset_summary.num_other_points, 0u);
  EXPECT_LT(subset_summary.num_residuals, full_summary.num_residuals / 2);
  EXPECT_LE(subset.MeanReprojectionError(), full.MeanReprojectionError() + 0.02);
  // A quarter of the points: the cameras stay near the noise level (weak
  // modes of a free network need many points; ~0.23 m / 0.28 deg here
  // against 0.13 m / 0.16 deg with all points).
  const PoseErrors subset_errors = CompareToTruth(subset, synthetic_.ground_truth, true);
  const PoseErrors full_errors = CompareToTruth(full, synthetic_.ground_truth, true);
  std::cout << subset_summary.ToString() << "\n"
            << full_summary.ToString() << "\nto truth: subset " << subset_errors.max_position_m
            << " m, " << subset_errors.max_rotation_deg << " deg; full "
            << full_errors.max_position_m << " m, " << full_errors.max_rotation_deg << " deg"
            << std::endl;
  EXPECT_LT(subset_errors.max_position_m, 2.5 * full_errors.max_position_m);
  EXPECT_LT(subset_errors.max_rotation_deg, 2.5 * full_errors.max_rotation_deg);
}

TEST_F(BundleAdjustmentTest, GpsPriorFixesTheGauge) {
  // Start from the truth moved as a whole (a sim3 the reprojection cannot
  // see) and perturbed: only the GPS prior can bring it back.
  Reconstruction model = test::PerturbModel(synthetic_.ground_truth, 1.0, 1.0, 0.5, 3);
  Sim3 drift;
  drift.scale = 1.05;
  drift.R = Eigen::AngleAxisd(0.05, Eigen::Vector3d(0.2, 0.3, 1).normalized()).matrix();
  drift.t = Eigen::Vector3d(8, -6, 4);
  TransformModel(drift, &model);

  // GPS: true centres with 1 m noise.
  GpsPriors gps = synthetic_.true_centers;
  std::mt19937_64 rng(2);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (auto& [id, prior] : gps) {
    prior.position += Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
  }

  BundleAdjustmentOptions options;
  options.gps_sigma_m = 1.0;
  Reconstruction without_gps = model;
  ASSERT_TRUE(BundleAdjust(options, nullptr, &without_gps).success);
  ASSERT_TRUE(BundleAdjust(options, &gps, &model).success);
  EXPECT_LE(model.MeanReprojectionError(), 0.5);
  // In the GPS frame directly: within the GPS noise averaged over 30 images.
  const PoseErrors direct = CompareToTruth(model, synthetic_.ground_truth, false);
  EXPECT_LT(direct.max_position_m, 1.5);
  EXPECT_LT(direct.max_rotation_deg, 0.5);
  // Without the prior the drift stays (the first pose is held instead).
  const PoseErrors drifted = CompareToTruth(without_gps, synthetic_.ground_truth, false);
  EXPECT_GT(drifted.max_position_m, 5.0);
}

TEST_F(BundleAdjustmentTest, ReprojectionFilterLeavesTheKeptPointsErrorsCurrent) {
  Reconstruction model = synthetic_.ground_truth;
  size_t corrupted = 0;
  for (size_t p = 0; p < model.points3D.size(); p += 20) {
    if (model.points3D[p].track.size() < 3) continue;
    const TrackElement& element = model.points3D[p].track[0];
    model.FindImage(element.image_id)->points2D[element.point2D_idx].xy += Eigen::Vector2d(30, 0);
    ++corrupted;
  }
  ASSERT_GT(corrupted, 10u);
  for (Point3D& point : model.points3D) point.error = 0.0;  // stale on purpose
  EXPECT_EQ(FilterObservationsByReprojError(4.0, &model), corrupted);
  Reconstruction check = model;
  check.UpdatePointErrors();
  for (size_t p = 0; p < model.points3D.size(); ++p) {
    ASSERT_NEAR(model.points3D[p].error, check.points3D[p].error, 1e-9) << p;
  }
}

TEST_F(BundleAdjustmentTest, FilterByTriangulationAngle) {
  Reconstruction model = synthetic_.ground_truth;
  // Move one point 10 km up: its rays become nearly parallel.
  model.points3D[0].xyz.z() += 10000.0;
  EXPECT_EQ(FilterPointsByTriangulationAngle(1.5, &model), 1u);
  EXPECT_EQ(model.points3D.size(), synthetic_.ground_truth.points3D.size() - 1);
  for (const Image& image : model.images) {
    for (const Point2D& point : image.points2D) EXPECT_NE(point.point3D_id, 1u);
  }
}

TEST_F(BundleAdjustmentTest, ReportsProgressOnlyAfterTheInterval) {
  Reconstruction model = test::PerturbModel(synthetic_.ground_truth, 1.0, 1.0, 0.5, 3);
  BundleAdjustmentOptions options;
  options.progress_interval_s = 1e-9;  // every iteration
  test::LogCapture capture;
  const BundleAdjustmentSummary summary = BundleAdjust(options, nullptr, &model);
  const std::string every = capture.Stop();
  ASSERT_TRUE(summary.success);
  const std::regex line(R"(    BA iteration \d+: RMS [0-9.e+-]+ px \(robust cost\), [0-9.]+ s\n)");
  const auto count = [&](const std::string& text) {
    return std::distance(std::sregex_iterator(text.begin(), text.end(), line),
                         std::sregex_iterator());
  };
  EXPECT_EQ(count(every), summary.num_iterations + 1) << every;  // iteration 0 too

  model = test::PerturbModel(synthetic_.ground_truth, 1.0, 1.0, 0.5, 3);
  options.progress_interval_s = 3600.0;  // a solve this small never reaches it
  test::LogCapture quiet;
  BundleAdjust(options, nullptr, &model);
  EXPECT_EQ(quiet.Stop(), "");
}

TEST_F(BundleAdjustmentTest, DoglegWhereTheSolverIsExactLevenbergMarquardtOtherwise) {
  const Reconstruction start = test::PerturbModel(synthetic_.ground_truth, 1.0, 1.0, 0.5, 13);
  struct Case {
    int dense_max_images, sparse_max_images;
    TrustRegionStrategy requested;
    const char* solver;
    const char* used;
  };
  const Case cases[] = {
      {300, 10000, TrustRegionStrategy::kDogleg, "DENSE_SCHUR", "dogleg"},
      {0, 10000, TrustRegionStrategy::kDogleg, "SPARSE_SCHUR", "dogleg"},
      // Ceres' dogleg needs an exact factorisation.
      {0, 0, TrustRegionStrategy::kDogleg, "ITERATIVE_SCHUR+SCHUR_JACOBI", "LM"},
      {300, 10000, TrustRegionStrategy::kLevenbergMarquardt, "DENSE_SCHUR", "LM"},
  };
  for (const Case& c : cases) {
    BundleAdjustmentOptions options;
    options.dense_max_images = c.dense_max_images;
    options.sparse_max_images = c.sparse_max_images;
    options.trust_region = c.requested;
    Reconstruction model = start;
    const BundleAdjustmentSummary summary = BundleAdjust(options, nullptr, &model);
    ASSERT_TRUE(summary.success) << summary.ToString();
    EXPECT_EQ(summary.linear_solver, c.solver);
    EXPECT_EQ(summary.trust_region, c.used) << summary.ToString();
    EXPECT_NE(summary.ToString().find(std::string(c.solver) + " + " + c.used), std::string::npos);
    EXPECT_LE(model.MeanReprojectionError(), 0.5) << summary.ToString();
    EXPECT_LT(CompareToTruth(model, synthetic_.ground_truth, true).max_position_m, 0.5);
  }
  EXPECT_EQ(TrustRegionStrategyFromName("dogleg"), TrustRegionStrategy::kDogleg);
  EXPECT_EQ(TrustRegionStrategyFromName("lm"), TrustRegionStrategy::kLevenbergMarquardt);
  EXPECT_EQ(TrustRegionStrategyFromName("levenberg_marquardt"),
            TrustRegionStrategy::kLevenbergMarquardt);
  EXPECT_THROW(TrustRegionStrategyFromName("gauss_newton"), Error);
}

TEST_F(BundleAdjustmentTest, EmptyModelFailsSoftly) {
  Reconstruction model;
  EXPECT_FALSE(BundleAdjust(BundleAdjustmentOptions(), nullptr, &model).success);
}

}  // namespace
}  // namespace deepaat
