// Library-level tests of the mapper stages that need no survey: GPS
// baseline rotations, pair rotations, pose initialisation over clusters,
// image removal, model splitting and atomic output.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <filesystem>
#include <limits>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <thread>

#include "colmap_ext/geometry/pose.h"
#include "colmap_ext/util/error.h"
#include "mapper/io/model_writer.h"
#include "mapper/io/point_colors.h"
#include "mapper/io/sparse_model_conversion.h"
#include "mapper/pipeline/gps_pose_initializer.h"
#include "mapper/pipeline/image_checks.h"
#include "mapper/pipeline/initial_reconstruction.h"
#include "mapper/pipeline/model_split.h"
#include "mapper/pipeline/pose_initializer.h"
#include "mapper/pipeline/rotation_guard.h"
#include "mapper/sfm/relative_pose.h"
#include "tests/sfm/synthetic_scene.h"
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
Reconstruction TwoComponentModel() {
  Reconstruction model;
  Camera camera;
  camera.camera_id = 1;
  camera.model = CameraModelId::kSimplePinhole;
  camera.width = 100;
  camera.height = 100;
  camera.params = {100, 50, 50};
  model.cameras.push_back(camera);
  for (uint32_t id = 1; id <= 5; ++id) {
    Image image;
    image.image_id = id;
    image.camera_id = 1;
    image.name = "img" + std::to_string(id);
    image.cam_from_world.translation = Eigen::Vector3d(-double(id), 0, 10);
    image.points2D.resize(2);
    model.images.push_back(image);
  }
  auto add_point = [&](uint64_t id, std::vector<uint32_t> images, uint32_t idx) {
    Point3D point;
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

// What the pairs of PairRotationErrors carry from the "matcher".
enum class StoredGeometry { kNone, kEssential, kHomography, kDamaged };

// The true two-view geometry of images i, j as a matcher stores it: E (x_j^T
// E x_i = 0 on ImageToCam points), or the pixel homography of the ground
// plane z = ground_z.
void StoreTrueGeometry(const test::SyntheticScene& synthetic, StoredGeometry kind, double ground_z,
                       ImagePair* pair) {
  const ImagePose& a = synthetic.poses[pair->image_index1];
  const ImagePose& b = synthetic.poses[pair->image_index2];
  const Eigen::Matrix3d R =
      b.cam_from_world.RotationMatrix() * a.cam_from_world.RotationMatrix().transpose();
  const Eigen::Vector3d t = b.cam_from_world.translation - R * a.cam_from_world.translation;
  if (kind == StoredGeometry::kDamaged) {  // NaN E, singular H: unusable rows
    pair->config =
        pair->image_index1 % 2 ? TwoViewConfig::kCalibrated : TwoViewConfig::kPlanarOrPanoramic;
    pair->E.setConstant(std::numeric_limits<double>::quiet_NaN());
    pair->H.setZero();
    pair->H(0, 0) = 1.0;
    return;
  }
  if (kind == StoredGeometry::kEssential) {
    pair->config = TwoViewConfig::kCalibrated;
    pair->E = EssentialMatrixFromPose(R, t);
  } else {
    pair->config = TwoViewConfig::kPlanarOrPanoramic;
    const Eigen::Vector3d n =
        a.cam_from_world.rotation * Eigen::Vector3d::UnitZ();         // plane normal, camera a
    const double d = ground_z + n.dot(a.cam_from_world.translation);  // n^T X_a = d on the plane
    const Eigen::Matrix3d K = synthetic.scene.cameras.front().CalibrationMatrix();
    pair->H = K * (R + t * n.transpose() / d) * K.inverse();
  }
}

// Relative rotations of every pair of `synthetic` against the truth (deg).
// Pairs alternate their stored order (image_index1 > image_index2 for
// every other pair), as the scene's pairs follow image ids.
// The synthetic scene with a verified pair for every two images sharing
// >= 50 tracks, carrying `stored` geometry.
Scene SceneWithPairs(const test::SyntheticScene& synthetic,
                     StoredGeometry stored = StoredGeometry::kNone) {
  Scene scene = synthetic.scene;
  const double ground_z = synthetic.ground_truth.points3D.front().xyz.z();
  const auto image_tracks = BuildImageTrackIndex(scene);
  for (uint32_t i = 0; i < scene.images.size(); ++i) {
    for (uint32_t j = i + 1; j < scene.images.size(); ++j) {
      std::vector<uint32_t> common;
      std::set_intersection(image_tracks[i].begin(), image_tracks[i].end(), image_tracks[j].begin(),
                            image_tracks[j].end(), std::back_inserter(common));
      if (common.size() < 50) continue;
      ImagePair pair;
      const bool reversed = scene.image_pairs.size() % 2 == 1;
      pair.image_index1 = reversed ? j : i;
      pair.image_index2 = reversed ? i : j;
      pair.num_inliers = uint32_t(common.size());
      if (stored != StoredGeometry::kNone) StoreTrueGeometry(synthetic, stored, ground_z, &pair);
      scene.image_pairs.push_back(pair);
    }
  }
  return scene;
}

std::vector<double> PairRotationErrors(const test::SyntheticScene& synthetic,
                                       const RelativePoseOptions& options,
                                       StoredGeometry stored = StoredGeometry::kNone) {
  const Scene scene = SceneWithPairs(synthetic, stored);
  const auto image_tracks = BuildImageTrackIndex(scene);
  std::vector<uint32_t> cluster(scene.images.size());
  std::iota(cluster.begin(), cluster.end(), 0u);
  std::vector<double> errors;
  for (const RelativePose& edge :
       EstimateClusterRelativePoses(scene, image_tracks, cluster, options)) {
    const Eigen::Matrix3d truth =
        synthetic.poses[edge.j].cam_from_world.RotationMatrix() *
        synthetic.poses[edge.i].cam_from_world.RotationMatrix().transpose();
    errors.push_back(RotationAngleDeg(edge.R_ij, truth));
  }
  return errors;
}

double Median(std::vector<double> values) {
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2];
}

// A 3 x 5 block over terrain of the given relief.
test::SyntheticScene SmallBlock(double terrain_amplitude_m) {
  test::SyntheticSceneOptions options;
  options.terrain_amplitude_m = terrain_amplitude_m;
  options.num_strips = 3;
  options.images_per_strip = 5;
  options.num_points = 1500;
  return test::MakeSyntheticScene(options);
}

TEST(PairRotations, FlatGroundSeenFromAboveGivesTheTrueRelativeRotations) {
  // A planar scene: the essential matrix has a second, wrong decomposition
  // there; the homography path must pick the ground plane.
  const test::SyntheticScene flat_scene = SmallBlock(0.0);
  const std::vector<double> errors = PairRotationErrors(flat_scene, RelativePoseOptions());
  ASSERT_GE(errors.size(), 40u);
  EXPECT_LT(Median(errors), 0.5);
  EXPECT_LT(*std::max_element(errors.begin(), errors.end()), 2.0);
  // Measured without it: a third of the pairs 17-37 degrees off.
  RelativePoseOptions essential_only;
  essential_only.min_planar_inlier_ratio = 2.0;  // never planar
  const std::vector<double> essential = PairRotationErrors(flat_scene, essential_only);
  EXPECT_GT(std::count_if(essential.begin(), essential.end(), [](double e) { return e > 10; }), 5);

  // With relief the homography explains too few matches: the essential
  // matrix serves, as accurate as these short baselines allow.
  const std::vector<double> hilly_errors =
      PairRotationErrors(SmallBlock(15.0), RelativePoseOptions());
  ASSERT_GE(hilly_errors.size(), 40u);
  EXPECT_LT(Median(hilly_errors), 1.5);
  EXPECT_LT(*std::max_element(hilly_errors.begin(), hilly_errors.end()), 6.0);
}

TEST(PairRotations, TheMatchersStoredGeometryIsUsedInEitherPairOrder) {
  // With the exact geometry stored, the stored path must return the true
  // rotations for pairs stored as (i, j) and as (j, i); a wrong
  // orientation (E not transposed, H not inverted) would give the inverse
  // rotation, degrees off.
  const test::SyntheticScene hilly_scene = SmallBlock(15.0);
  const std::vector<double> essential =
      PairRotationErrors(hilly_scene, RelativePoseOptions(), StoredGeometry::kEssential);
  ASSERT_GE(essential.size(), 40u);
  EXPECT_LT(*std::max_element(essential.begin(), essential.end()), 0.01);

  const std::vector<double> planar =
      PairRotationErrors(SmallBlock(0.0), RelativePoseOptions(), StoredGeometry::kHomography);
  ASSERT_GE(planar.size(), 40u);
  EXPECT_LT(*std::max_element(planar.begin(), planar.end()), 0.01);

  // Damaged rows are estimated afresh (as RANSAC: within the noise).
  const std::vector<double> damaged =
      PairRotationErrors(hilly_scene, RelativePoseOptions(), StoredGeometry::kDamaged);
  ASSERT_GE(damaged.size(), 40u);
  EXPECT_LT(Median(damaged), 1.5);

  // Off, the same pairs go through RANSAC (noisy keypoints: not exact).
  RelativePoseOptions ransac;
  ransac.use_stored_geometry = false;
  const std::vector<double> estimated =
      PairRotationErrors(hilly_scene, ransac, StoredGeometry::kEssential);
  EXPECT_GT(*std::max_element(estimated.begin(), estimated.end()), 0.01);
}

TEST(PairRotations, PoseFromEssentialMatrixAgreesWithOpenCvsRecoverPose) {
  // Forward motion; points 4-20 baselines away, ten behind both cameras
  // and ten between them (behind camera 1 only): the true decomposition
  // must win, with the same count of points in front as recoverPose's
  // triangulation finds.
  const Eigen::Matrix3d R_true =
      Eigen::AngleAxisd(0.15, Eigen::Vector3d(0.3, -0.2, 1.0).normalized()).toRotationMatrix();
  const Eigen::Vector3d t_true = Eigen::Vector3d(-0.5, 0.3, 0.8).normalized();
  const Eigen::Matrix3d E = EssentialMatrixFromPose(R_true, t_true);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> lateral(-0.6, 0.6), depth(4.0, 20.0);
  std::vector<Eigen::Vector2d> points1, points2;
  std::vector<cv::Point2d> cv1, cv2;
  for (int k = 0; k < 200; ++k) {
    const double z = depth(rng);
    Eigen::Vector3d X(lateral(rng) * z, lateral(rng) * z, z);
    if (k % 20 == 0) X = R_true.transpose() * (Eigen::Vector3d(0.1, 0.1, -3.0) - t_true);
    if (k % 20 == 10) X = Eigen::Vector3d(0.05, -0.05, -0.3);
    points1.push_back(X.hnormalized());
    points2.push_back((R_true * X + t_true).hnormalized());
    cv1.emplace_back(points1.back().x(), points1.back().y());
    cv2.emplace_back(points2.back().x(), points2.back().y());
  }
  std::vector<char> mask(points1.size(), 1);
  mask[1] = 0;
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  const int in_front = PoseFromEssentialMatrix(E, points1, points2, mask, &R, &t);
  EXPECT_LT(RotationAngleDeg(R, R_true), 1e-4);
  EXPECT_LT((t - t_true).norm(), 1e-6);
  EXPECT_EQ(in_front, 200 - 20 - 1);  // twenty behind a camera, one masked out

  cv::Mat E_cv, R_cv, t_cv, mask_cv(static_cast<int>(mask.size()), 1, CV_8U, mask.data());
  cv::eigen2cv(E, E_cv);
  const int opencv_in_front =
      cv::recoverPose(E_cv, cv1, cv2, R_cv, t_cv, 1.0, cv::Point2d(0, 0), mask_cv);
  EXPECT_EQ(in_front, opencv_in_front);

  std::vector<char> none(points1.size(), 0);
  EXPECT_EQ(PoseFromEssentialMatrix(E, points1, points2, none, &R, &t), 0);
}

TEST(RotationGuard, ARotationMostOfItsPairsContradictIsUnsupported) {
  // Images 0-4, pairs (k, k+1) and (k, k+2) from the true rotations.
  std::vector<Eigen::Matrix3d> truth;
  for (int k = 0; k < 5; ++k) {
    truth.push_back(
        Eigen::AngleAxisd(0.1 * k, Eigen::Vector3d(0.2, 0.3, 1).normalized()).toRotationMatrix());
  }
  std::vector<RelativePose> edges;
  for (uint32_t i = 0; i < 5; ++i) {
    for (uint32_t j = i + 1; j < 5 && j <= i + 2; ++j) {
      RelativePose edge;
      edge.i = i;
      edge.j = j;
      edge.R_ij = truth[j] * truth[i].transpose();
      edges.push_back(edge);
    }
  }
  std::vector<Eigen::Matrix3d> predicted = truth;
  predicted[2] = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitX()).toRotationMatrix() * truth[2];
  const std::vector<bool> supported = RotationsSupportedByPairs(edges, predicted, 10.0);
  // Image 2's four pairs all disagree; its neighbours keep a majority.
  EXPECT_EQ(supported, std::vector<bool>({true, true, false, true, true}));
  // One contradicting pair alone never overrules.
  const std::vector<RelativePose> single = {edges.back()};  // (3, 4)
  predicted = truth;
  predicted[4] = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitY()).toRotationMatrix() * truth[4];
  EXPECT_TRUE(RotationsSupportedByPairs(single, predicted, 10.0)[4]);
}

TEST(RotationGuard, AlignsEachComponentToTheTargetsFrameIgnoringOutliers) {
  // Two components whose averaged frames differ from the targets' by Q0, Q1
  // (a common offset must not count as disagreement), one gross outlier
  // target, and one image no pair reached.
  const Eigen::Matrix3d Q0 =
      Eigen::AngleAxisd(0.05, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Matrix3d Q1 = Eigen::AngleAxisd(-0.08, Eigen::Vector3d(0, 1, 0)).toRotationMatrix();
  std::vector<Eigen::Matrix3d> averaged, target;
  std::vector<int> component;
  for (int k = 0; k < 9; ++k) {
    averaged.push_back(
        Eigen::AngleAxisd(0.3 * k, Eigen::Vector3d(k % 3, 1, 0.5).normalized()).toRotationMatrix());
    component.push_back(k < 5 ? 0 : (k < 8 ? 1 : -1));
    target.push_back(averaged.back() * (k < 5 ? Q0 : Q1));
  }
  const Eigen::Matrix3d outlier =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  target[2] = outlier * target[2];  // 40 degrees off
  target[8] = Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitX()).toRotationMatrix();

  const std::vector<Eigen::Matrix3d> aligned = AlignToFrameOf(averaged, component, target, 10.0);
  for (int k = 0; k < 8; ++k) {
    EXPECT_LT(RotationAngleDeg(aligned[k], averaged[k] * (k < 5 ? Q0 : Q1)), 1e-4) << k;
    if (k != 2) {
      EXPECT_LT(RotationAngleDeg(aligned[k], target[k]), 1e-4) << k;
    }
  }
  EXPECT_NEAR(RotationAngleDeg(aligned[2], target[2]), 0.7 * 180 / M_PI, 1e-4);
  EXPECT_LT(RotationAngleDeg(aligned[8], target[8]), 1e-4);  // unreached: kept
}

// A stand-in initializer: pose t = (cluster's first image, 0, 0), the first
// observation of every track of the cluster's first image an outlier; it
// records how many calls overlap and can fail on one cluster.
class RecordingInitializer : public PoseInitializer {
 public:
  std::string Describe() const override { return "recording"; }
  void Prepare(const Scene&) override { ++prepared; }
  ClusterInitialization InitializeCluster(const Scene& scene, const std::vector<uint32_t>& cluster,
                                          int num_threads) const override {
    const int now = ++active_;
    int seen = max_active.load();
    while (now > seen && !max_active.compare_exchange_weak(seen, now)) {
    }
    // Give a second worker the chance to start (bounded: never hangs).
    for (int k = 0; k < 200 && max_active.load() < 2; ++k) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    threads_seen = num_threads;
    ClusterInitialization result;
    for (uint32_t i : cluster) {
      ImagePose pose;
      pose.cam_from_world.translation = Eigen::Vector3d(cluster.front(), 0, 0);
      result.images.push_back(i);
      result.poses.push_back(pose);
    }
    for (uint32_t t = 0; t < scene.tracks.size(); ++t) {
      if (scene.tracks[t].observations.front().image_index == cluster.front()) {
        result.outliers.emplace_back(t, 0);
      }
    }
    result.num_scored_observations = 10;
    --active_;
    if (cluster.front() == fail_on_image) throw Error("cluster failed");
    return result;
  }

  int prepared = 0;
  uint32_t fail_on_image = std::numeric_limits<uint32_t>::max();
  mutable std::atomic<int> max_active{0};
  mutable std::atomic<int> threads_seen{0};

 private:
  mutable std::atomic<int> active_{0};
};

std::vector<std::vector<uint32_t>> ClustersOfFive(size_t num_images) {
  std::vector<std::vector<uint32_t>> clusters;
  for (uint32_t i = 0; i < num_images; ++i) {
    if (i % 5 == 0) clusters.emplace_back();
    clusters.back().push_back(i);
  }
  return clusters;
}

TEST(PoseInitialisation, ClustersRunSideBySideAndTheirResultsAreMerged) {
  const test::SyntheticScene synthetic = SmallBlock(10.0);
  const auto clusters = ClustersOfFive(synthetic.scene.images.size());
  ASSERT_EQ(clusters.size(), 3u);
  RecordingInitializer initializer;
  const InitialPoses initial = InitializePoses(synthetic.scene, clusters, 2, &initializer);
  EXPECT_EQ(initializer.prepared, 1);
  EXPECT_EQ(initializer.max_active.load(), 2);    // two workers ...
  EXPECT_EQ(initializer.threads_seen.load(), 1);  // ... of one thread each
  EXPECT_EQ(initial.num_scored_observations, 30u);
  size_t outliers = 0;
  for (const auto& cluster : clusters) {
    for (uint32_t i : cluster) {
      ASSERT_TRUE(initial.poses[i].registered) << i;
      EXPECT_EQ(initial.poses[i].cam_from_world.translation.x(), cluster.front()) << i;
    }
  }
  for (size_t t = 0; t < synthetic.scene.tracks.size(); ++t) {
    const uint32_t first = synthetic.scene.tracks[t].observations.front().image_index;
    const bool expected_outlier = first % 5 == 0;
    EXPECT_EQ(initial.keep[t][0] == 0, expected_outlier) << t;
    outliers += expected_outlier;
    for (size_t k = 1; k < initial.keep[t].size(); ++k) EXPECT_EQ(initial.keep[t][k], 1);
  }
  EXPECT_EQ(initial.num_outliers, outliers);

  // One worker for a single cluster, with both threads.
  RecordingInitializer single;
  InitializePoses(synthetic.scene, {clusters.front()}, 2, &single);
  EXPECT_EQ(single.threads_seen.load(), 2);
}

TEST(PoseInitialisation, AFailingClusterFailsTheRun) {
  const test::SyntheticScene synthetic = SmallBlock(10.0);
  RecordingInitializer initializer;
  initializer.fail_on_image = 5;
  EXPECT_THROW(InitializePoses(synthetic.scene, ClustersOfFive(synthetic.scene.images.size()), 2,
                               &initializer),
               Error);
}

TEST(PoseInitialisation, GpsRotationAveragingGivesTheSameClustersOnOneOrTwoThreads) {
  const test::SyntheticScene synthetic = SmallBlock(0.0);
  const Scene scene = SceneWithPairs(synthetic, StoredGeometry::kHomography);
  const auto clusters = ClustersOfFive(scene.images.size());
  PoseInitOptions options;
  options.type = PoseInitType::kGpsRotationAveraging;
  const InitialPoses one =
      InitializePoses(scene, clusters, 1, CreatePoseInitializer(options).get());
  const InitialPoses two =
      InitializePoses(scene, clusters, 2, CreatePoseInitializer(options).get());
  for (size_t i = 0; i < scene.images.size(); ++i) {
    ASSERT_TRUE(one.poses[i].registered && two.poses[i].registered) << i;
    EXPECT_EQ(one.poses[i].cam_from_world.RotationMatrix(),
              two.poses[i].cam_from_world.RotationMatrix())
        << i;
    EXPECT_EQ(one.poses[i].cam_from_world.translation, two.poses[i].cam_from_world.translation)
        << i;
    // And they are the truth's rotations, up to the pairs' accuracy.
    EXPECT_LT(RotationAngleDeg(one.poses[i].cam_from_world.RotationMatrix(),
                               synthetic.poses[i].cam_from_world.RotationMatrix()),
              2.0)
        << i;
  }
}

// The true poses with centres moved by 0.3 m (a few pixels), every
// observation kept.
InitialPoses PosesAFewPixelsOff(const test::SyntheticScene& synthetic) {
  InitialPoses initial;
  initial.poses = synthetic.poses;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 0.3);
  for (ImagePose& pose : initial.poses)
    pose.cam_from_world.translation += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
  for (const Track& track : synthetic.scene.tracks) {
    initial.keep.emplace_back(track.observations.size(), 1);
  }
  return initial;
}

TEST(InitialReconstruction, CoarseRoundsRunUnlessSkippedEitherWay) {
  // Initial poses a few pixels off: the median error is above the target,
  // so coarse rounds run, unless the stage is skipped (flag or the
  // deprecated zero round count).
  const test::SyntheticScene synthetic = SmallBlock(10.0);
  const InitialPoses initial = PosesAFewPixelsOff(synthetic);
  auto coarse_rounds = [&](const InitialReconstructionOptions& options) {
    InitialReconstructionSummary summary;
    BuildInitialReconstruction(synthetic.scene, initial, options, nullptr, &summary);
    EXPECT_GT(summary.initial_median_error_px, options.target_median_error_px);
    return summary.coarse_adjustments.size();
  };
  InitialReconstructionOptions options;
  EXPECT_GE(coarse_rounds(options), 1u);
  InitialReconstructionOptions skipped;
  skipped.skip_coarse_adjustment = true;
  EXPECT_EQ(coarse_rounds(skipped), 0u);
  InitialReconstructionOptions zero_rounds;
  zero_rounds.max_coarse_rounds = 0;
  EXPECT_EQ(coarse_rounds(zero_rounds), 0u);
}

// --DeepAAT.coarse_hold_intrinsics_above: a round starting above it keeps
// the camera as it came; without it the rounds refine focal and distortion.
TEST(InitialReconstruction, RoundsStartingAboveTheHoldThresholdKeepTheIntrinsics) {
  const test::SyntheticScene synthetic = SmallBlock(10.0);
  const InitialPoses initial = PosesAFewPixelsOff(synthetic);
  auto adjusted_camera = [&](double hold_above_px) {
    InitialReconstructionOptions options;
    options.hold_intrinsics_above_px = hold_above_px;
    InitialReconstructionSummary summary;
    const Reconstruction model =
        BuildInitialReconstruction(synthetic.scene, initial, options, nullptr, &summary);
    EXPECT_GE(summary.coarse_adjustments.size(), 1u);
    return model.cameras.at(0).params;
  };
  const std::vector<double> start = synthetic.scene.cameras.at(0).params;
  EXPECT_EQ(adjusted_camera(1e-3), start);  // every round starts above 1e-3 px
  EXPECT_NE(adjusted_camera(0.0), start);
}

TEST(ImageChecks, RemovingAnImageDropsPointsLeftWithOneView) {
  Reconstruction model = TwoComponentModel();
  RemoveImages({2, 5}, &model);
  EXPECT_EQ(model.images.size(), 3u);
  ASSERT_EQ(model.points3D.size(), 1u);  // points 1, 2 had only images 1, 2
  EXPECT_EQ(model.points3D[0].point3D_id, 3u);
  EXPECT_EQ(model.points3D[0].track.size(), 2u);
  EXPECT_EQ(model.FindImage(1)->points2D[0].point3D_id, kInvalidPoint3DId);
  EXPECT_EQ(model.FindImage(3)->points2D[0].point3D_id, 3u);
}

// COLMAP's bogus-camera filter: every image of a camera whose refined
// focal length or distortion left the allowed range fails, with the reason.
TEST(ImageChecks, ImagesOfACameraWithBogusIntrinsicsFail) {
  ImageCheckOptions lenient;  // only the intrinsics can fail an image here
  lenient.min_num_observations = 0;
  lenient.min_observation_spread = 0;
  lenient.max_mean_reproj_error_px = 1e9;
  lenient.skip_pair_rotation_check = true;
  auto failures = [&](const std::vector<double>& params) {
    Reconstruction model = TwoComponentModel();
    model.cameras[0].model = CameraModelId::kSimpleRadial;
    model.cameras[0].params = params;
    const std::vector<ImageCheckResult> failed = CheckImages(lenient, Scene(), {}, &model);
    EXPECT_EQ(model.images.size(), 5 - failed.size());
    return failed;
  };
  EXPECT_TRUE(failures({100, 50, 50, -0.99}).empty());  // 1x the side, |k| < 1
  const std::vector<ImageCheckResult> distortion = failures({100, 50, 50, -2.87});
  ASSERT_EQ(distortion.size(), 5u);
  EXPECT_NE(distortion[0].reason.find("bogus distortion parameter (-2.87"), std::string::npos)
      << distortion[0].reason;
  const std::vector<ImageCheckResult> long_focal = failures({1001, 50, 50, 0.0});
  ASSERT_EQ(long_focal.size(), 5u);
  EXPECT_NE(long_focal[0].reason.find("bogus focal length (1001 px"), std::string::npos)
      << long_focal[0].reason;
  EXPECT_EQ(failures({9, 50, 50, 0.0}).size(), 5u);  // below 0.1x the side
}

// The matcher's pair geometry comes through the database's prior camera;
// where the BA refined it far from the prior (isfm: 1,829 -> 1,548 px, k
// 0 -> -0.14), that geometry contradicts correct rotations by degrees. The
// check refits such pairs through the model's cameras: correct rotations
// pass, a wrong one still fails.
TEST(ImageChecks, PairsAreJudgedThroughTheModelsRefinedCameras) {
  test::SyntheticSceneOptions block;
  block.num_strips = 3;
  block.images_per_strip = 5;
  block.num_points = 1500;
  block.terrain_amplitude_m = 15.0;
  block.tilt_deg = 20.0;
  const test::SyntheticScene synthetic = test::MakeSyntheticScene(block);
  Scene scene = SceneWithPairs(synthetic);                     // no stored geometry: RANSAC
  scene.cameras.front().params = {1300.0, 500.0, 375.0, 0.0};  // the prior (truth 1000, -0.02)
  const auto image_tracks = BuildImageTrackIndex(scene);
  std::vector<uint32_t> cluster(scene.images.size());
  std::iota(cluster.begin(), cluster.end(), 0u);
  ImageCheckOptions options;
  options.max_mean_reproj_error_px = 1e9;  // only the pairs can fail an image here
  const Camera& refined = synthetic.ground_truth.cameras.front();
  int prior_off = 0;
  std::vector<double> refit_errors;
  for (RelativePose edge :
       EstimateClusterRelativePoses(scene, image_tracks, cluster, options.pairs)) {
    const Eigen::Matrix3d truth =
        synthetic.poses[edge.j].cam_from_world.RotationMatrix() *
        synthetic.poses[edge.i].cam_from_world.RotationMatrix().transpose();
    prior_off += RotationAngleDeg(edge.R_ij, truth) > options.max_pair_rotation_disagreement_deg;
    ASSERT_TRUE(RefitRelativePose(scene, image_tracks, edge.i, edge.j, refined, refined,
                                  options.pairs, &edge));
    refit_errors.push_back(RotationAngleDeg(edge.R_ij, truth));
  }
  // The premise: through the prior, pairs contradict the truth (measured:
  // 15 of 44 by 5-15 degrees); refitted, they are as accurate as these
  // short baselines allow (0.01-1.9 degrees, median 0.16).
  EXPECT_GT(prior_off, 10);
  ASSERT_GE(refit_errors.size(), 40u);
  EXPECT_LT(Median(refit_errors), 0.5);
  EXPECT_LT(*std::max_element(refit_errors.begin(), refit_errors.end()), 2.5);

  Reconstruction model = synthetic.ground_truth;
  EXPECT_TRUE(CheckImages(options, scene, {}, &model).empty());

  Reconstruction wrong = synthetic.ground_truth;
  Image& turned = wrong.images[7];
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(10.0 * M_PI / 180, Eigen::Vector3d::UnitZ()) * turned.Rotation();
  turned.SetPose(R, -R * turned.ProjectionCenter());  // turned about its own centre
  const std::string turned_name = turned.name;
  const std::vector<ImageCheckResult> failed = CheckImages(options, scene, {}, &wrong);
  ASSERT_EQ(failed.size(), 1u);
  EXPECT_EQ(failed[0].name, turned_name);
  EXPECT_NE(failed[0].reason.find("rotation contradicted"), std::string::npos) << failed[0].reason;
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
  const auto written = WriteModels(parts, frame, temp.path().string(), ModelWriterOptions());
  ASSERT_EQ(written.size(), 2u);
  size_t entries = 0;
  for (const auto& entry : fs::directory_iterator(temp.path())) {
    ++entries;
    EXPECT_TRUE(entry.path().filename() == "0" || entry.path().filename() == "1");
  }
  EXPECT_EQ(entries, 2u);
  EXPECT_EQ(ReadReconstruction(temp / "0").images.size(), 3u);
  EXPECT_NEAR(EnuFrame::Read(temp / "1/origin.txt").origin_wgs84().x(), 47.0, 1e-9);
  // A second run must not overwrite: checked up front, and at the rename.
  EXPECT_THROW(CheckOutputPath(temp.path().string()), Error);
  EXPECT_THROW(WriteModels(parts, frame, temp.path().string(), ModelWriterOptions()), Error);
  EXPECT_EQ(std::distance(fs::directory_iterator(temp.path()), fs::directory_iterator()), 2)
      << "a failed write left a staging folder behind";
}

TEST(ModelOutput, RemovesTheStagingFolderOfAKilledRunButNotOfALiveOne) {
  test::TempDir temp;
  pid_t dead = 0;  // a PID no process has
  for (pid_t pid = 4000000; pid > 1000 && dead == 0; pid -= 997) {
    if (::kill(pid, 0) != 0 && errno == ESRCH) dead = pid;
  }
  ASSERT_NE(dead, 0);
  const fs::path killed = temp / (".deepaat_partial_" + std::to_string(dead));
  const fs::path alive = temp / (".deepaat_partial_" + std::to_string(::getppid()));
  fs::create_directories(killed / "0");
  fs::create_directories(alive / "0");
  const auto parts = SplitModel(TwoComponentModel(), {{1, 2}, {3, 4, 5}}, 2);
  WriteModels(parts, EnuFrame(47.0, 8.0, 400.0), temp.path().string(), ModelWriterOptions());
  EXPECT_FALSE(fs::exists(killed));
  EXPECT_TRUE(fs::exists(alive)) << "another running mapper's staging folder was removed";
  EXPECT_TRUE(fs::exists(temp / "0") && fs::exists(temp / "1"));
}

TEST(PointColors, MeanOfBilinearSamplesOverTheTrackAsColmap) {
  // img1: B = 10 x, G = 20 y, R = 100 per pixel; img2: uniform (50, 60, 70);
  // img3 missing. COLMAP pixel centres are at +0.5.
  test::TempDir temp;
  cv::Mat ramp(10, 20, CV_8UC3);
  for (int y = 0; y < ramp.rows; ++y) {
    for (int x = 0; x < ramp.cols; ++x) ramp.at<cv::Vec3b>(y, x) = cv::Vec3b(10 * x, 20 * y, 100);
  }
  ASSERT_TRUE(cv::imwrite(temp / "img1.png", ramp));
  ASSERT_TRUE(cv::imwrite(temp / "img2.png", cv::Mat(10, 20, CV_8UC3, cv::Scalar(50, 60, 70))));
  Scene scene;
  Reconstruction model = TwoComponentModel();  // images img1..img5, 2 points2D each
  for (const Image& image : model.images) {
    SceneImage scene_image;
    scene_image.image_id = image.image_id;
    scene_image.name = image.name + ".png";
    scene_image.keypoints = {Eigen::Vector2d(3.5, 2.5), Eigen::Vector2d(3.0, 2.5)};
    scene.images.push_back(scene_image);
  }
  for (Image& image : model.images) {
    image.name += ".png";
    for (size_t k = 0; k < image.points2D.size(); ++k) {
      image.points2D[k].xy = scene.images[image.image_id - 1].keypoints[k];
    }
  }
  PointColorReader reader(temp.path().string(), scene);
  test::LogCapture capture;
  const PointColorStats stats = reader.Apply(&model);
  const std::string log = capture.Stop();
  EXPECT_EQ(stats.num_images_read, 2u);
  EXPECT_EQ(stats.num_images_missing, 3u);
  EXPECT_EQ(log.rfind("W", 0), 0u) << "one warning: " << log;
  EXPECT_NE(log.find("3 of 5 images not readable (first: "), std::string::npos) << log;
  // Point 1 (img1, img2 at pixel (3, 2)): mean of (30, 40, 100) and (50, 60, 70), as RGB.
  using Rgb = Eigen::Matrix<uint8_t, 3, 1>;
  EXPECT_EQ(model.points3D[0].rgb, Rgb(85, 50, 40));
  // Point 2 halfway between pixels 2 and 3: B = 25 in img1; mean (37.5, 50, 85).
  EXPECT_EQ(model.points3D[1].rgb, Rgb(85, 50, 38));
  // Point 3 is seen in img3-img5 only, none readable: its colour stays.
  EXPECT_EQ(model.points3D[2].rgb, Rgb(0, 0, 0));
}

}  // namespace
}  // namespace deepaat
