// The statistics docs/simulator.md claims, measured on simulated surveys.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "mapper/sim/descriptors.h"
#include "mapper/sim/gps_model.h"
#include "mapper/sim/ground_truth.h"
#include "mapper/sim/matching.h"
#include "mapper/sim/random.h"
#include "tests/sim/sim_test_util.h"

namespace deepaat {
namespace {

using sim::KeypointKind;
using sim::KeypointLabel;
using sim::SimulatedSurvey;

double Median(std::vector<double> values) {
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2];
}

// Ground point seen at pixel (x, y): ray cut with the ground height under the camera.
Eigen::Vector3d GroundPoint(const SimulatedSurvey& survey, size_t i, double x, double y) {
  const sim::CameraPose& pose = survey.images[i].pose;
  const Eigen::Vector3d c = pose.Center();
  const Eigen::Vector3d ray =
      pose.R.transpose() * survey.camera.ImageToCam(Eigen::Vector2d(x, y)).homogeneous();
  const double ground = survey.terrain.GroundHeight(c.x(), c.y());
  return c + (ground - c.z()) / ray.z() * ray;
}

bool InImage(const SimulatedSurvey& survey, size_t j, const Eigen::Vector3d& X) {
  Eigen::Vector2d p;
  return survey.Project(j, X, &p) && p.x() >= 0 && p.y() >= 0 && p.x() < survey.camera.width &&
         p.y() < survey.camera.height;
}

// Share of the image's centre line (along `column` = forward, else across)
// that another image set sees.
double LineOverlap(const SimulatedSurvey& survey, size_t i, const std::vector<size_t>& others,
                   bool along_track) {
  const int samples = 200;
  int seen = 0;
  for (int s = 0; s < samples; ++s) {
    const double u = (s + 0.5) / samples;
    // Image y runs along the flight direction, x across it.
    const double x = along_track ? 0.5 * survey.camera.width : u * survey.camera.width;
    const double y = along_track ? u * survey.camera.height : 0.5 * survey.camera.height;
    const Eigen::Vector3d X = GroundPoint(survey, i, x, y);
    for (size_t j : others) {
      if (InImage(survey, j, X)) {
        ++seen;
        break;
      }
    }
  }
  return static_cast<double>(seen) / samples;
}

TEST(SurveyStatistics, ForwardAndSideOverlapMatchTheOptionsOnTheFootprints) {
  const SimulatedSurvey& survey = test::DefaultSurvey();
  double forward_sum = 0.0, side_sum = 0.0;
  int forward_count = 0, side_count = 0;
  for (size_t i = 0; i + 1 < survey.images.size(); ++i) {
    const auto& plan = survey.images[i].plan;
    if (survey.images[i + 1].plan.strip == plan.strip) {
      forward_sum += LineOverlap(survey, i, {i + 1}, true);
      ++forward_count;
    }
    // Side overlap with the image of the next strip nearest along the track.
    size_t nearest = survey.images.size();
    double nearest_offset = 1e30;
    for (size_t j = 0; j < survey.images.size(); ++j) {
      if (survey.images[j].plan.strip != plan.strip + 1) continue;
      const double offset = std::abs((survey.images[j].plan.xy - plan.xy).dot(plan.forward));
      if (offset < nearest_offset) {
        nearest_offset = offset;
        nearest = j;
      }
    }
    if (nearest == survey.images.size() || nearest_offset > survey.geometry.base_m) continue;
    side_sum += LineOverlap(survey, i, {nearest}, false);
    ++side_count;
  }
  ASSERT_GT(forward_count, 30);
  ASSERT_GT(side_count, 20);
  const double forward = forward_sum / forward_count, side = side_sum / side_count;
  std::cout << "measured forward overlap " << forward << ", side overlap " << side << std::endl;
  EXPECT_NEAR(forward, survey.options.flight.forward_overlap, 0.04);
  EXPECT_NEAR(side, survey.options.flight.side_overlap, 0.05);
}

struct ErrorStats {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d std = Eigen::Vector3d::Zero();
  double max_norm = 0.0;
  double lag1_correlation = 0.0;  // of the east error between consecutive images
};

ErrorStats GpsErrors(const GpsOptions& options, int num_flights, int images_per_flight) {
  std::vector<Eigen::Vector3d> centers;
  std::vector<double> times;
  std::vector<int> flights;
  for (int f = 0; f < num_flights; ++f) {
    for (int k = 0; k < images_per_flight; ++k) {
      centers.emplace_back(3.0 * k, 10.0 * f, 100.0);
      times.push_back(f * 5000.0 + 2.5 * k);
      flights.push_back(f);
    }
  }
  std::mt19937_64 rng = sim::MakeRng(3, sim::RngStream::kGps);
  const auto gps = sim::SimulateGps(centers, times, flights, options, rng);
  ErrorStats stats;
  std::vector<Eigen::Vector3d> errors;
  for (size_t i = 0; i < gps.size(); ++i) errors.push_back(gps[i] - centers[i]);
  for (const auto& e : errors) stats.mean += e / errors.size();
  double cov = 0.0, var = 0.0;
  for (size_t i = 0; i < errors.size(); ++i) {
    const Eigen::Vector3d d = errors[i] - stats.mean;
    stats.std += d.cwiseProduct(d) / errors.size();
    stats.max_norm = std::max(stats.max_norm, errors[i].norm());
    var += d.x() * d.x();
    if (i > 0 && flights[i] == flights[i - 1]) cov += d.x() * (errors[i - 1].x() - stats.mean.x());
  }
  stats.std = stats.std.cwiseSqrt();
  stats.lag1_correlation = cov / var;
  return stats;
}

TEST(SurveyStatistics, GpsErrorHasTheConfiguredBiasPlusSlowNoise) {
  const GpsOptions options;
  const ErrorStats stats = GpsErrors(options, 400, 60);
  const double h = std::hypot(options.bias_horizontal_m, options.noise_horizontal_m);
  const double v = std::hypot(options.bias_vertical_m, options.noise_vertical_m);
  std::cout << "GPS error mean " << stats.mean.transpose() << ", std " << stats.std.transpose()
            << ", max " << stats.max_norm << " m, lag-1 correlation " << stats.lag1_correlation
            << std::endl;
  EXPECT_LT(stats.mean.head<2>().norm(), 0.3);
  EXPECT_LT(std::abs(stats.mean.z()), 0.6);
  EXPECT_NEAR(stats.std.x(), h, 0.15 * h);
  EXPECT_NEAR(stats.std.y(), h, 0.15 * h);
  EXPECT_NEAR(stats.std.z(), v, 0.15 * v);
  EXPECT_GT(stats.max_norm, 8.0);  // the tail reaches the ~10 m the paper reports
  EXPECT_LT(stats.max_norm, 25.0);
  EXPECT_GT(stats.lag1_correlation, 0.8);  // slowly varying, not white
}

TEST(SurveyStatistics, RtkGpsIsCentimetreLevel) {
  GpsOptions options;
  options.rtk = true;
  const ErrorStats stats = GpsErrors(options, 20, 100);
  EXPECT_NEAR(stats.std.x(), options.rtk_horizontal_m, 0.2 * options.rtk_horizontal_m);
  EXPECT_NEAR(stats.std.z(), options.rtk_vertical_m, 0.2 * options.rtk_vertical_m);
  EXPECT_LT(stats.max_norm, 0.2);
}

TEST(SurveyStatistics, GpsOutliersAreTheFlightStartAndTheSpikesAsked) {
  GpsOptions options;
  options.start_offset_images = 4;
  options.start_offset_m = 35.0;
  options.spike_fraction = 0.1;
  options.spike_m = 80.0;
  std::mt19937_64 rng(9);
  const std::vector<sim::GpsOutlierOffset> outliers = sim::SimulateGpsOutliers(60, options, rng);
  ASSERT_EQ(outliers.size(), 60u);
  size_t spikes = 0;
  for (size_t i = 0; i < outliers.size(); ++i) {
    const sim::GpsOutlierOffset& outlier = outliers[i];
    EXPECT_EQ(outlier.offset.z(), 0.0);  // horizontal
    if (i < 4) {
      EXPECT_EQ(outlier.kind, sim::GpsOutlierKind::kStartOffset);
      EXPECT_NEAR(outlier.offset.norm(), 35.0, 1e-9);
      EXPECT_EQ(outlier.offset, outliers[0].offset);  // one direction for the start
    } else if (outlier.kind == sim::GpsOutlierKind::kSpike) {
      EXPECT_NEAR(outlier.offset.norm(), 80.0, 1e-9);
      ++spikes;
    } else {
      EXPECT_EQ(outlier.kind, sim::GpsOutlierKind::kNone);
      EXPECT_EQ(outlier.offset, Eigen::Vector3d::Zero());
    }
  }
  EXPECT_EQ(spikes, 6u);  // round(0.1 x 60)
  // Off by default: no outlier at all.
  const auto none = sim::SimulateGpsOutliers(60, GpsOptions(), rng);
  EXPECT_TRUE(std::all_of(none.begin(), none.end(), [](const sim::GpsOutlierOffset& o) {
    return o.kind == sim::GpsOutlierKind::kNone;
  }));
}

TEST(SurveyStatistics, SurveyGpsDiffersFromTruthByMetres) {
  const SimulatedSurvey& survey = test::DefaultSurvey();
  double sum = 0.0;
  for (const auto& image : survey.images) sum += (image.gps_enu - image.pose.Center()).norm();
  const double mean = sum / survey.images.size();
  EXPECT_GT(mean, 0.5);
  EXPECT_LT(mean, 12.0);
}

TEST(SurveyStatistics, ImagesHaveAFewThousandKeypointsIncludingUnmatchedOnes) {
  const SimulatedSurvey& survey = test::DefaultSurvey();
  const double target = survey.options.features.num_keypoints;
  size_t total = 0, unmatched = 0;
  for (const auto& image : survey.images) {
    total += image.keypoints.size();
    for (KeypointLabel label : image.labels) unmatched += label == KeypointLabel::kUnmatched;
  }
  const double mean = static_cast<double>(total) / survey.images.size();
  EXPECT_GT(mean, 0.6 * target);
  EXPECT_LT(mean, 1.5 * target);
  EXPECT_GT(static_cast<double>(unmatched) / total, 0.2);
}

TEST(SurveyStatistics, VerifiedOutlierRateIsNearTheOption) {
  const SimulatedSurvey& survey = test::DefaultSurvey();
  const auto& stats = survey.stats;
  const double rate = static_cast<double>(stats.num_verified_wrong) /
                      (stats.num_verified_true + stats.num_verified_wrong);
  const double labelled = static_cast<double>(stats.num_labelled_outliers) / stats.num_labelled;
  std::cout << "wrong verified matches " << rate << ", labelled outlier observations " << labelled
            << std::endl;
  EXPECT_NEAR(labelled, survey.options.matching.outlier_ratio, 0.02);
  // A correct keypoint is in several matches, a look-alike in one: fewer
  // matches than observations are wrong, but clearly some.
  EXPECT_GT(rate, 0.2 * survey.options.matching.outlier_ratio);
  EXPECT_LT(rate, survey.options.matching.outlier_ratio);
  // And a share of the putative matches fails verification.
  EXPECT_GT(stats.num_rejected, 0.05 * (stats.num_verified_true + stats.num_verified_wrong));
}

TEST(SurveyStatistics, MeanTrackLengthIsAtLeastThree) {
  const SparseModel reference = sim::BuildReferenceModel(test::DefaultSurvey());
  std::cout << "reference: " << reference.points3D.size() << " points, mean track length "
            << reference.MeanTrackLength() << std::endl;
  EXPECT_GE(reference.MeanTrackLength(), 3.0);
  EXPECT_GT(reference.points3D.size(), 10000u);
}

// Union-find over the verified matches, independent of the simulator's.
struct Components {
  std::vector<uint32_t> offsets, parent;
  uint32_t Find(uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
};

TEST(SurveyStatistics, LabelledOutliersViolateTheTruthAndInliersDoNot) {
  const SimulatedSurvey& survey = test::DefaultSurvey();
  Components c;
  c.offsets.push_back(0);
  for (const auto& image : survey.images)
    c.offsets.push_back(c.offsets.back() + image.keypoints.size());
  c.parent.resize(c.offsets.back());
  std::iota(c.parent.begin(), c.parent.end(), 0u);
  for (const auto& pair : survey.pairs) {
    for (Eigen::Index r = 0; r < pair.verified.rows(); ++r) {
      const uint32_t a = c.Find(c.offsets[pair.image_index1] + pair.verified(r, 0));
      const uint32_t b = c.Find(c.offsets[pair.image_index2] + pair.verified(r, 1));
      c.parent[a] = b;
    }
  }
  // Each component's point = that of its inlier keypoints (all must agree).
  std::vector<uint32_t> component_point(c.parent.size(), sim::kNoPoint);
  size_t inliers = 0, inliers_close = 0, disagreeing = 0;
  const double noise = survey.options.features.keypoint_noise_px;
  for (size_t i = 0; i < survey.images.size(); ++i) {
    const auto& image = survey.images[i];
    for (size_t k = 0; k < image.keypoints.size(); ++k) {
      if (image.labels[k] != KeypointLabel::kInlier) continue;
      const auto& keypoint = image.keypoints[k];
      ASSERT_EQ(keypoint.kind, KeypointKind::kPoint);
      uint32_t& point = component_point[c.Find(c.offsets[i] + k)];
      if (point != sim::kNoPoint && point != keypoint.point_index) ++disagreeing;
      point = keypoint.point_index;
      Eigen::Vector2d projection;
      ASSERT_TRUE(survey.Project(i, survey.points[keypoint.point_index].xyz, &projection));
      ++inliers;
      if ((projection - Eigen::Vector2d(keypoint.x, keypoint.y)).norm() < 5 * noise)
        ++inliers_close;
    }
  }
  EXPECT_EQ(disagreeing, 0u);
  EXPECT_GT(static_cast<double>(inliers_close) / inliers, 0.999);
  size_t outliers = 0, outliers_far = 0;
  for (size_t i = 0; i < survey.images.size(); ++i) {
    const auto& image = survey.images[i];
    for (size_t k = 0; k < image.keypoints.size(); ++k) {
      if (image.labels[k] != KeypointLabel::kOutlier) continue;
      ++outliers;
      const uint32_t point = component_point[c.Find(c.offsets[i] + k)];
      Eigen::Vector2d projection;
      if (point == sim::kNoPoint || !survey.Project(i, survey.points[point].xyz, &projection) ||
          (projection - Eigen::Vector2d(image.keypoints[k].x, image.keypoints[k].y)).norm() > 3.0) {
        ++outliers_far;
      }
    }
  }
  ASSERT_GT(outliers, 1000u);
  std::cout << "labelled outliers far (> 3 px) from their track's true point: "
            << static_cast<double>(outliers_far) / outliers << std::endl;
  EXPECT_GT(static_cast<double>(outliers_far) / outliers, 0.98);
}

TEST(SurveyStatistics, VerifiedOutliersPassTheEpipolarCheckAndRejectedOnesFail) {
  const SimulatedSurvey& survey = test::DefaultSurvey();
  const double max_error = survey.options.matching.max_epipolar_error_px;
  size_t verified = 0, verified_ok = 0, rejected = 0, rejected_far = 0;
  for (size_t p = 0; p < survey.pairs.size(); p += 7) {
    const auto& pair = survey.pairs[p];
    const auto& k1 = survey.images[pair.image_index1].keypoints;
    const auto& k2 = survey.images[pair.image_index2].keypoints;
    for (Eigen::Index r = 0; r < pair.verified.rows(); ++r) {
      const auto& a = k1[pair.verified(r, 0)];
      const auto& b = k2[pair.verified(r, 1)];
      ++verified;
      verified_ok +=
          sim::EpipolarDistancePx(survey, pair.image_index1, Eigen::Vector2d(a.x, a.y),
                                  pair.image_index2, Eigen::Vector2d(b.x, b.y)) < max_error;
    }
    if (pair.verified.rows() == 0) continue;
    for (Eigen::Index r = 0; r < pair.rejected.rows(); ++r) {
      const auto& a = k1[pair.rejected(r, 0)];
      const auto& b = k2[pair.rejected(r, 1)];
      ++rejected;
      rejected_far +=
          sim::EpipolarDistancePx(survey, pair.image_index1, Eigen::Vector2d(a.x, a.y),
                                  pair.image_index2, Eigen::Vector2d(b.x, b.y)) > max_error;
    }
  }
  ASSERT_GT(verified, 1000u);
  ASSERT_GT(rejected, 100u);
  EXPECT_GT(static_cast<double>(verified_ok) / verified, 0.999);
  EXPECT_EQ(rejected_far, rejected);
}

double DescriptorDistance(const FeatureDescriptors& a, Eigen::Index ra, const FeatureDescriptors& b,
                          Eigen::Index rb) {
  return (a.row(ra).cast<double>() - b.row(rb).cast<double>()).norm();
}

TEST(SurveyStatistics, DescriptorsOfTrueMatchesAreCloserThanRandomAndWrongMatchesLookAlike) {
  const SimulatedSurvey& survey = test::DefaultSurvey();
  std::mt19937_64 rng(5);
  double true_sum = 0, wrong_sum = 0, random_sum = 0;
  size_t true_n = 0, wrong_n = 0, random_n = 0;
  for (size_t p = 0; p < survey.pairs.size(); p += 25) {
    const auto& pair = survey.pairs[p];
    if (pair.verified.rows() == 0) continue;
    const FeatureDescriptors d1 = sim::SurveyDescriptors(survey, pair.image_index1);
    const FeatureDescriptors d2 = sim::SurveyDescriptors(survey, pair.image_index2);
    for (Eigen::Index r = 0; r < d1.rows(); ++r) {
      // SIFT-like storage: unit L2 norm x 512, clipped to 255.
      const double norm = d1.row(r).cast<double>().norm();
      ASSERT_GT(norm, 490.0);
      ASSERT_LT(norm, 530.0);
    }
    const auto& k1 = survey.images[pair.image_index1].keypoints;
    const auto& k2 = survey.images[pair.image_index2].keypoints;
    for (Eigen::Index r = 0; r < pair.verified.rows(); ++r) {
      const double d = DescriptorDistance(d1, pair.verified(r, 0), d2, pair.verified(r, 1));
      const bool correct =
          k1[pair.verified(r, 0)].kind == KeypointKind::kPoint &&
          k2[pair.verified(r, 1)].kind == KeypointKind::kPoint &&
          k1[pair.verified(r, 0)].point_index == k2[pair.verified(r, 1)].point_index;
      (correct ? true_sum : wrong_sum) += d;
      ++(correct ? true_n : wrong_n);
      const Eigen::Index random =
          std::uniform_int_distribution<Eigen::Index>(0, d2.rows() - 1)(rng);
      random_sum += DescriptorDistance(d1, pair.verified(r, 0), d2, random);
      ++random_n;
    }
  }
  ASSERT_GT(true_n, 1000u);
  ASSERT_GT(wrong_n, 100u);
  const double true_mean = true_sum / true_n, wrong_mean = wrong_sum / wrong_n,
               random_mean = random_sum / random_n;
  std::cout << "descriptor L2 distance: true " << true_mean << ", wrong " << wrong_mean
            << ", random " << random_mean << std::endl;
  EXPECT_LT(true_mean, 0.6 * random_mean);
  EXPECT_LT(wrong_mean, 0.7 * random_mean);
  EXPECT_LT(wrong_mean, 1.4 * true_mean);
}

TEST(SurveyStatistics, TwoViewGeometryIsEstimatedFromTheMatchesAsAMatcherWould) {
  const SimulatedSurvey& survey = test::DefaultSurvey();
  const Camera& camera = survey.prior_camera;
  std::vector<double> sampson_px, transfer_px;
  size_t planar = 0, calibrated = 0, identical_to_truth = 0;
  for (const auto& pair : survey.pairs) {
    const TwoViewGeometry geometry = sim::SurveyTwoViewGeometry(survey, pair);
    if (pair.verified.rows() == 0) {
      EXPECT_EQ(geometry.config, TwoViewConfig::kUndefined);
      continue;
    }
    ASSERT_TRUE(geometry.config == TwoViewConfig::kCalibrated ||
                geometry.config == TwoViewConfig::kPlanarOrPanoramic);
    (geometry.config == TwoViewConfig::kCalibrated ? calibrated : planar)++;
    // E has two equal singular values and one zero.
    const Eigen::Vector3d s = Eigen::JacobiSVD<Eigen::Matrix3d>(geometry.E).singularValues();
    EXPECT_NEAR(s(1) / s(0), 1.0, 1e-4);
    EXPECT_NEAR(s(2) / s(0), 0.0, 1e-4);
    // Estimated, not copied from the true relative pose.
    const Eigen::Matrix3d truth = sim::EssentialMatrix(survey.images[pair.image_index1].pose,
                                                       survey.images[pair.image_index2].pose);
    const double difference = std::min((geometry.E.normalized() - truth.normalized()).norm(),
                                       (geometry.E.normalized() + truth.normalized()).norm());
    identical_to_truth += difference < 1e-6;
    // The true matches fit E (Sampson distance) and, where planar, H.
    const auto& k1 = survey.images[pair.image_index1].keypoints;
    const auto& k2 = survey.images[pair.image_index2].keypoints;
    for (Eigen::Index r = 0; r < pair.verified.rows(); ++r) {
      const auto& a = k1[pair.verified(r, 0)];
      const auto& b = k2[pair.verified(r, 1)];
      if (a.kind != KeypointKind::kPoint || b.kind != KeypointKind::kPoint) continue;
      const Eigen::Vector3d x1 = camera.ImageToCam(Eigen::Vector2d(a.x, a.y)).homogeneous();
      const Eigen::Vector3d x2 = camera.ImageToCam(Eigen::Vector2d(b.x, b.y)).homogeneous();
      const Eigen::Vector3d Ex1 = geometry.E * x1, Etx2 = geometry.E.transpose() * x2;
      sampson_px.push_back(std::abs(x2.dot(Ex1)) /
                           std::sqrt(Ex1.head<2>().squaredNorm() + Etx2.head<2>().squaredNorm()) *
                           camera.MeanFocalLength());
      if (geometry.config == TwoViewConfig::kPlanarOrPanoramic) {
        const Eigen::Vector2d mapped = (geometry.H * Eigen::Vector3d(a.x, a.y, 1)).hnormalized();
        transfer_px.push_back((mapped - Eigen::Vector2d(b.x, b.y)).norm());
      }
    }
  }
  std::printf(
      "[ figures  ] %zu calibrated, %zu planar pairs; true matches: median Sampson "
      "%.2f px, median planar transfer %.2f px\n",
      calibrated, planar, Median(sampson_px), transfer_px.empty() ? 0.0 : Median(transfer_px));
  EXPECT_GT(calibrated + planar, 100u);
  EXPECT_EQ(identical_to_truth, 0u);
  EXPECT_GT(sampson_px.size(), 5000u);
  // Keypoint noise is ~0.5 px; the fit also absorbs the prior focal's error.
  EXPECT_LT(Median(sampson_px), 1.0);
  if (!transfer_px.empty()) {
    EXPECT_LT(Median(transfer_px), 4.0);
  }
}

TEST(SurveyStatistics, PairsAreTheNearestGpsNeighboursWithinTheMaximumDistance) {
  std::vector<Eigen::Vector3d> positions;
  for (int k = 0; k < 10; ++k) positions.emplace_back(10.0 * k, 0, 0);
  const auto pairs = sim::SelectImagePairs(positions, 2, 25.0);
  // Image k pairs with k +- 1 (nearest two within 25 m), image 0 also with 2.
  const std::vector<std::pair<uint32_t, uint32_t>> expected = {
      {0, 1}, {0, 2}, {1, 2}, {2, 3}, {3, 4}, {4, 5}, {5, 6}, {6, 7}, {7, 8}, {7, 9}, {8, 9}};
  EXPECT_EQ(pairs, expected);
  EXPECT_TRUE(sim::SelectImagePairs(positions, 5, 5.0).empty());
}

TEST(SurveyStatistics, ObliqueAndCrossingGridOptionsChangeTheFlight) {
  SimulationOptions options = test::SmallSurveyOptions(3);
  options.flight.oblique_angle_deg = 30.0;
  options.flight.crossing_grid = true;
  options.flight.roll_pitch_jitter_deg = 0.0;
  const SimulatedSurvey survey = sim::SimulateSurvey(options);
  int grids[2] = {0, 0};
  for (const auto& image : survey.images) {
    ++grids[image.plan.grid];
    // Optical axis tilted 30 degrees from the vertical, towards `forward`.
    const Eigen::Vector3d axis = image.pose.R.row(2).transpose();
    EXPECT_NEAR(std::acos(-axis.z()) * 180 / M_PI, 30.0, 1e-6);
    EXPECT_GT(axis.head<2>().dot(image.plan.forward), 0.0);
  }
  EXPECT_EQ(grids[0], 8);
  EXPECT_EQ(grids[1], 8);
  const Eigen::Vector2d f0 = survey.images.front().plan.forward,
                        f1 = survey.images.back().plan.forward;
  EXPECT_NEAR(f0.dot(f1), 0.0, 1e-9);  // crossing strips are perpendicular
  EXPECT_GT(survey.stats.num_verified_pairs, 0u);
}

TEST(SurveyStatistics, FixedCameraHeadingKeepsTheImageTopOnReturnStrips) {
  SimulationOptions options = test::SmallSurveyOptions(4);
  options.flight.oblique_angle_deg = 12.0;
  options.flight.heading_deg = 30.0;
  options.flight.roll_pitch_jitter_deg = 0.0;
  options.flight.yaw_jitter_deg = 0.0;
  for (const bool fixed : {false, true}) {
    options.flight.fixed_camera_heading = fixed;
    const SimulatedSurvey survey = sim::SimulateSurvey(options);
    const Eigen::Vector2d along = survey.images.front().plan.forward;
    int forward_views = 0, backward_views = 0;
    for (const auto& image : survey.images) {
      // Image top (-y camera axis) and the tilt of the optical axis, over the ground.
      const Eigen::Vector2d top = -image.pose.R.row(1).transpose().head<2>().normalized();
      const Eigen::Vector2d tilt = image.pose.R.row(2).transpose().head<2>().normalized();
      EXPECT_NEAR(top.dot(fixed ? along : image.plan.forward), 1.0, 1e-9);
      EXPECT_NEAR(tilt.dot(top), 1.0, 1e-9);
      (top.dot(image.plan.forward) > 0 ? forward_views : backward_views)++;
    }
    // Strips alternate: with a fixed heading, half of them look backwards.
    EXPECT_GT(forward_views, 0);
    if (fixed) {
      EXPECT_GT(backward_views, 0);
    } else {
      EXPECT_EQ(backward_views, 0);
    }
  }
}

TEST(SurveyStatistics, BuildingsOccludeTheGroundBehindThem) {
  const SimulatedSurvey& survey = test::DefaultSurvey();
  ASSERT_FALSE(survey.terrain.buildings().empty());
  const sim::Building& b = survey.terrain.buildings().front();
  // A ground point 1 m outside the +x wall, cameras on both sides.
  const Eigen::Vector2d local_dir = b.ToWorld(Eigen::Vector2d(1, 0)) - b.center;
  const Eigen::Vector2d foot = b.ToWorld(Eigen::Vector2d(b.half_size.x() + 1.0, 0.0));
  const Eigen::Vector3d ground(foot.x(), foot.y(),
                               survey.terrain.GroundHeight(foot.x(), foot.y()) + 0.05);
  const double height = b.top_z - ground.z();
  const Eigen::Vector2d behind = foot - local_dir * (3.0 * b.half_size.x() + 2.0 * height);
  const Eigen::Vector2d front = foot + local_dir * (2.0 * height);
  const double z = ground.z() + 3.0 * height;
  EXPECT_TRUE(survey.terrain.IsOccluded(ground, Eigen::Vector3d(behind.x(), behind.y(), z)));
  EXPECT_FALSE(survey.terrain.IsOccluded(ground, Eigen::Vector3d(front.x(), front.y(), z)));
}

TEST(SurveyStatistics, SameSeedSameSurveyOtherSeedOtherSurvey) {
  const sim::SimulatedSurvey a = sim::SimulateSurvey(test::SmallSurveyOptions(11));
  const sim::SimulatedSurvey b = sim::SimulateSurvey(test::SmallSurveyOptions(11));
  const sim::SimulatedSurvey c = sim::SimulateSurvey(test::SmallSurveyOptions(12));
  ASSERT_EQ(a.images.size(), b.images.size());
  for (size_t i = 0; i < a.images.size(); ++i) {
    EXPECT_EQ(a.images[i].gps_enu, b.images[i].gps_enu);
    EXPECT_EQ(sim::SurveyKeypoints(a, i), sim::SurveyKeypoints(b, i));
    EXPECT_EQ(sim::SurveyDescriptors(a, i), sim::SurveyDescriptors(b, i));
  }
  EXPECT_NE(a.images[0].gps_enu, c.images[0].gps_enu);
}

}  // namespace
}  // namespace deepaat
