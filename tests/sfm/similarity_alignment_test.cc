#include "mapper/sfm/similarity_alignment.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "tests/sfm/synthetic_scene.h"

namespace deepaat {
namespace {

Sim3 KnownSim3() {
  Sim3 sim3;
  sim3.scale = 2.5;
  sim3.R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, -2, 0.5).normalized()).matrix();
  sim3.t = Eigen::Vector3d(100, -40, 7);
  return sim3;
}

std::vector<Eigen::Vector3d> RandomPoints(size_t n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-50, 50);
  std::vector<Eigen::Vector3d> points(n);
  for (auto& p : points) p = Eigen::Vector3d(u(rng), u(rng), 0.1 * u(rng));
  return points;
}

void ExpectSim3Near(const Sim3& a, const Sim3& b, double tolerance) {
  EXPECT_NEAR(a.scale, b.scale, tolerance);
  EXPECT_LT((a.R - b.R).norm(), tolerance);
  EXPECT_LT((a.t - b.t).norm(), tolerance * 100);
}

TEST(SimilarityAlignmentTest, UmeyamaRecoversAKnownSim3) {
  const Sim3 truth = KnownSim3();
  const std::vector<Eigen::Vector3d> src = RandomPoints(20, 1);
  std::vector<Eigen::Vector3d> dst;
  for (const auto& x : src) dst.push_back(truth.Apply(x));
  Sim3 estimate;
  ASSERT_TRUE(EstimateSim3(src, dst, &estimate));
  ExpectSim3Near(estimate, truth, 1e-9);
  // Inverse round trip.
  const Sim3 inverse = estimate.Inverse();
  EXPECT_LT((inverse.Apply(dst[3]) - src[3]).norm(), 1e-9);
}

TEST(SimilarityAlignmentTest, DegenerateInputIsRejected) {
  std::vector<Eigen::Vector3d> line = {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {3, 3, 3}};
  Sim3 estimate;
  EXPECT_FALSE(EstimateSim3(line, line, &estimate));
  EXPECT_FALSE(EstimateSim3({{0, 0, 0}, {1, 0, 0}}, {{0, 0, 0}, {1, 0, 0}}, &estimate));
}

TEST(SimilarityAlignmentTest, RobustVariantIgnoresOutliers) {
  const Sim3 truth = KnownSim3();
  const std::vector<Eigen::Vector3d> src = RandomPoints(60, 2);
  std::vector<Eigen::Vector3d> dst;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 0.05);
  for (const auto& x : src)
    dst.push_back(truth.Apply(x) + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
  for (size_t i = 0; i < src.size(); i += 3)
    dst[i] += Eigen::Vector3d(30, -20, 15);  // 1/3 outliers

  Sim3 plain;
  ASSERT_TRUE(EstimateSim3(src, dst, &plain));
  EXPECT_GT((plain.t - truth.t).norm(), 1.0);  // the plain fit is pulled away

  for (const double threshold : {0.0, 0.5}) {  // adaptive and fixed
    RobustSim3Options options;
    options.max_error = threshold;
    RobustSim3Result result;
    ASSERT_TRUE(EstimateSim3Robust(src, dst, options, &result));
    EXPECT_EQ(result.num_inliers, 40u) << "threshold " << threshold;
    for (size_t i = 0; i < src.size(); ++i) EXPECT_EQ(result.inliers[i] != 0, i % 3 != 0);
    EXPECT_NEAR(result.sim3.scale, truth.scale, 1e-3);
    EXPECT_LT((result.sim3.R - truth.R).norm(), 1e-3);
    EXPECT_LT((result.sim3.t - truth.t).norm(), 0.1);
  }
}

TEST(SimilarityAlignmentTest, AlignsModelsByImageName) {
  test::SyntheticSceneOptions scene_options;
  scene_options.num_points = 200;
  const Reconstruction truth = test::MakeSyntheticScene(scene_options).ground_truth;
  Reconstruction moved = truth;
  TransformModel(KnownSim3(), &moved);
  // Reprojection is invariant under a sim3.
  Reconstruction check = moved;
  check.UpdatePointErrors();
  EXPECT_NEAR(check.MeanReprojectionError(), truth.MeanReprojectionError(), 1e-6);
  // Drop a few images and reverse the order: matching is by name.
  moved.images.erase(moved.images.begin(), moved.images.begin() + 3);
  std::reverse(moved.images.begin(), moved.images.end());
  moved.points3D.clear();
  for (Image& image : moved.images) {
    for (Point2D& point : image.points2D) point.point3D_id = kInvalidPoint3DId;
  }

  Sim3 truth_to_moved;
  ASSERT_TRUE(AlignModels(truth, moved, nullptr, &truth_to_moved));
  ExpectSim3Near(truth_to_moved, KnownSim3(), 1e-9);
  RobustSim3Options robust;
  RobustSim3Result result;
  ASSERT_TRUE(AlignModels(moved, truth, &robust, &truth_to_moved, &result));
  ExpectSim3Near(truth_to_moved, KnownSim3().Inverse(), 1e-9);
  EXPECT_EQ(result.num_inliers, moved.images.size());
}

}  // namespace
}  // namespace deepaat
