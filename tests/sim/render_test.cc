// Rendered survey photos against the real `colmap`: EXIF GPS and focal
// length as feature_extractor reads them, SIFT features, determinism, and
// labels of a real SIFT database against the true geometry.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <numeric>
#include <random>
#include <set>

#include "colmap_ext/database.h"
#include "mapper/sim/drone_exif.h"
#include "mapper/sim/photo_labels.h"
#include "mapper/sim/renderer.h"
#include "mapper/sim/survey_writer.h"
#include "tests/test_util.h"

namespace deepaat {
namespace {

// 1000 x 750 photos over the default terrain, in one strip when num_strips = 1.
SimulationOptions PhotoSurveyOptions(int num_images, int num_strips, uint64_t seed) {
  SimulationOptions options;
  options.num_images = num_images;
  options.seed = seed;
  options.flight.num_strips = num_strips;
  options.camera.width = 1000;
  options.camera.height = 750;
  options.camera.focal_length_px = 850;
  options.camera.principal_point_std_px = 2.5;
  options.render.images = true;
  return options;
}

// A rendered survey written to disk and passed through colmap's feature
// extractor and (optionally) exhaustive matcher.
struct ColmapPhotoSurvey {
  test::TempDir dir;
  sim::SimulatedSurvey survey;
  std::string database_path;
  std::string log;
};

void MakeColmapPhotoSurvey(const SimulationOptions& options, bool match, ColmapPhotoSurvey* out) {
  out->survey = sim::SimulateSurvey(options);
  sim::WriteSurveyOptions write_options;
  write_options.write_plot = false;
  sim::WriteSurvey(out->survey, out->dir / "survey", write_options);
  out->database_path = out->dir / "database.db";
  const test::CommandResult extract = test::RunCommand(
      "colmap feature_extractor --database_path " + out->database_path + " --image_path " +
      (out->dir / "survey") + "/images --SiftExtraction.use_gpu 0 --SiftExtraction.num_threads 2");
  out->log = extract.output;
  ASSERT_EQ(extract.exit_code, 0) << extract.output;
  if (!match) return;
  const test::CommandResult matcher =
      test::RunCommand("colmap exhaustive_matcher --database_path " + out->database_path +
                       " --SiftMatching.use_gpu 0 --SiftMatching.num_threads 2");
  out->log += matcher.output;
  ASSERT_EQ(matcher.exit_code, 0) << matcher.output;
}

// COLMAP 3.8 reads EXIF through FreeImage, which prints GPS seconds with
// two decimals: the prior is the written position rounded to 0.01".
double RoundedToHundredthArcSecond(double degrees) {
  const double sign = degrees < 0 ? -1 : 1;
  const double arc_seconds = std::round(std::abs(degrees) * 3600.0 * 10000.0) / 10000.0;
  const double d = std::floor(arc_seconds / 3600.0);
  const double m = std::floor((arc_seconds - 3600.0 * d) / 60.0);
  const double s = std::round((arc_seconds - 3600.0 * d - 60.0 * m) * 100.0) / 100.0;
  return sign * (d + m / 60.0 + s / 3600.0);
}

TEST(RenderedPhotos, ColmapReadsTheExifGpsAndFocalLengthAndFindsSift) {
  ColmapPhotoSurvey photos;
  MakeColmapPhotoSurvey(PhotoSurveyOptions(4, 2, 3), false, &photos);
  if (HasFatalFailure()) return;
  const Database database(photos.database_path);
  const std::vector<Camera> cameras = database.ReadAllCameras();
  ASSERT_FALSE(cameras.empty());
  const int f35 = sim::FocalLength35mm(850, 1000, 750);
  EXPECT_EQ(f35, 29);
  for (const Camera& camera : cameras) {
    EXPECT_EQ(camera.width, 1000u);
    EXPECT_EQ(camera.height, 750u);
    EXPECT_TRUE(camera.has_prior_focal_length);
    EXPECT_DOUBLE_EQ(camera.params[0], f35 / 35.0 * 1000);  // COLMAP: f35 / 35 * max side
  }
  const std::vector<DatabaseImage> images = database.ReadAllImages();
  ASSERT_EQ(images.size(), 4u);
  for (size_t i = 0; i < images.size(); ++i) {
    // colmap numbers the images in the order its threads finish them.
    const auto found = std::find_if(
        photos.survey.images.begin(), photos.survey.images.end(),
        [&](const sim::SimulatedImage& image) { return image.name == images[i].name; });
    ASSERT_NE(found, photos.survey.images.end()) << images[i].name;
    const sim::SimulatedImage& truth = *found;
    ASSERT_TRUE(images[i].position_prior.has_value()) << photos.log;
    const Eigen::Vector3d gps = photos.survey.enu_frame.EnuToWgs84(truth.gps_enu);
    const Eigen::Vector3d prior = images[i].position_prior->position;
    EXPECT_NEAR(prior.x(), RoundedToHundredthArcSecond(gps.x()), 1e-10) << truth.name;
    EXPECT_NEAR(prior.y(), RoundedToHundredthArcSecond(gps.y()), 1e-10) << truth.name;
    EXPECT_NEAR(prior.z(), gps.z(), 5e-4) << truth.name;  // written to the millimetre
    EXPECT_GE(database.ReadKeypoints(images[i].image_id).rows(), 1000) << truth.name;
  }
}

TEST(RenderedPhotos, SameSeedSameBytesOtherSeedOtherImage) {
  SimulationOptions options = PhotoSurveyOptions(2, 1, 5);
  const sim::SimulatedSurvey survey = sim::SimulateSurvey(options);
  const sim::SurveyRenderer renderer(survey);
  const sim::RenderedImage first = renderer.Render(1);
  const sim::RenderedImage again = renderer.Render(1);
  EXPECT_EQ(cv::norm(first.bgr, again.bgr, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(first.depth, again.depth, cv::NORM_INF), 0.0);
  options.seed = 6;
  const sim::SimulatedSurvey other = sim::SimulateSurvey(options);
  EXPECT_GT(cv::norm(sim::SurveyRenderer(other).Render(1).bgr, first.bgr, cv::NORM_L1), 1e6);
  // Depth is the camera z of the surface seen at each pixel: it agrees with
  // the back-projection and the true projection.
  const cv::Point2i pixel(613, 402);
  Eigen::Vector3d xyz;
  ASSERT_TRUE(renderer.BackProject(1, Eigen::Vector2d(pixel.x + 0.5, pixel.y + 0.5), &xyz));
  const sim::CameraPose& pose = survey.images[1].pose;
  EXPECT_NEAR((pose.R * xyz + pose.t).z(), first.depth.at<float>(pixel), 1e-3);
  Eigen::Vector2d projection;
  ASSERT_TRUE(survey.Project(1, xyz, &projection));
  EXPECT_NEAR(projection.x(), pixel.x + 0.5, 1e-6);
  EXPECT_NEAR(projection.y(), pixel.y + 0.5, 1e-6);
}

// Midpoint triangulation of two true rays: independent of the rendered depth.
Eigen::Vector3d Triangulate(const sim::SimulatedSurvey& survey, size_t i1,
                            const Eigen::Vector2d& x1, size_t i2, const Eigen::Vector2d& x2) {
  const auto ray = [&](size_t i, const Eigen::Vector2d& x) {
    const Eigen::Vector2d n = survey.camera.ImageToCam(x);
    return (survey.images[i].pose.R.transpose() * Eigen::Vector3d(n.x(), n.y(), 1)).normalized();
  };
  const Eigen::Vector3d c1 = survey.images[i1].pose.Center(), c2 = survey.images[i2].pose.Center();
  const Eigen::Vector3d d1 = ray(i1, x1), d2 = ray(i2, x2);
  Eigen::Matrix2d A;
  A << d1.dot(d1), -d1.dot(d2), d1.dot(d2), -d2.dot(d2);
  const Eigen::Vector2d b((c2 - c1).dot(d1), (c2 - c1).dot(d2));
  const Eigen::Vector2d t = A.inverse() * b;
  return 0.5 * (c1 + t[0] * d1 + c2 + t[1] * d2);
}

TEST(PhotoLabels, LabelsOfARenderedPairAgreeWithTheGeometry) {
  ColmapPhotoSurvey photos;
  MakeColmapPhotoSurvey(PhotoSurveyOptions(2, 1, 11), true, &photos);
  if (HasFatalFailure()) return;
  const sim::SimulatedSurvey& survey = photos.survey;
  const sim::SurveyRenderer renderer(survey);
  sim::PhotoMatches matches = sim::ReadPhotoMatches(survey, photos.database_path);
  ASSERT_EQ(matches.pairs.size(), 1u) << photos.log;
  const FeatureMatches verified = matches.verified_matches[0];
  ASSERT_GT(verified.rows(), 300);
  sim::PhotoLabelStats stats;
  const std::vector<sim::PhotoLabel> labels =
      sim::LabelPhotoMatches(survey, renderer, matches, sim::PhotoLabelOptions(), &stats);
  ASSERT_EQ(labels.size(), 2 * static_cast<size_t>(verified.rows()));
  EXPECT_GT(stats.num_inliers, 0.9 * labels.size());  // COLMAP's verified SIFT matches
  std::cout << verified.rows() << " verified matches, " << stats.num_inliers << " of "
            << labels.size() << " observations inliers" << std::endl;

  // Per match, the two labels agree; inliers triangulate (true poses, no
  // depth) onto the rendered surface and reproject within 2 px; outliers do not.
  std::map<std::pair<uint32_t, uint32_t>, bool> label_of;
  for (const sim::PhotoLabel& label : labels)
    label_of[{label.image_id, label.keypoint}] = label.inlier;
  // COLMAP numbers the images in the order its extractor threads finish, so
  // the pair's images are looked up, not assumed to be the survey's 0 and 1.
  const size_t m1 = matches.pairs[0].image_index1, m2 = matches.pairs[0].image_index2;
  const size_t s1 = matches.survey_images[m1], s2 = matches.survey_images[m2];
  const auto pixel = [&](size_t image, uint32_t k) {
    return Eigen::Vector2d(matches.keypoints[image](k, 0), matches.keypoints[image](k, 1));
  };
  for (Eigen::Index r = 0; r < verified.rows(); ++r) {
    const bool inlier1 = label_of.at({matches.image_ids[m1], verified(r, 0)});
    ASSERT_EQ(inlier1, label_of.at({matches.image_ids[m2], verified(r, 1)}));
    const Eigen::Vector2d x1 = pixel(m1, verified(r, 0)), x2 = pixel(m2, verified(r, 1));
    const Eigen::Vector3d X = Triangulate(survey, s1, x1, s2, x2);
    Eigen::Vector2d p1, p2;
    const bool in_front = survey.Project(s1, X, &p1) && survey.Project(s2, X, &p2);
    const double error = in_front ? std::max((p1 - x1).norm(), (p2 - x2).norm()) : 1e9;
    Eigen::Vector3d surface;
    if (inlier1) {
      EXPECT_LT(error, 2.0) << "match " << r;
      ASSERT_TRUE(renderer.BackProject(s1, x1, &surface));
      EXPECT_LT((surface - X).norm(), 1.5) << "match " << r;  // depth resolution at B/H 0.2
    } else {
      // The rule for a two-view track: a surface point lands > 2 px off.
      Eigen::Vector3d on1, on2;
      Eigen::Vector2d q2, q1;
      const bool far12 = !renderer.BackProject(s1, x1, &on1) || !survey.Project(s2, on1, &q2) ||
                         (q2 - x2).norm() > 2.0;
      const bool far21 = !renderer.BackProject(s2, x2, &on2) || !survey.Project(s1, on2, &q1) ||
                         (q1 - x1).norm() > 2.0;
      EXPECT_TRUE(far12 || far21) << "match " << r;
    }
  }

  // Wrong matches (keypoints paired with another match's partner) are outliers.
  std::mt19937_64 rng(3);
  std::vector<Eigen::Index> permutation(verified.rows());
  std::iota(permutation.begin(), permutation.end(), 0);
  std::shuffle(permutation.begin(), permutation.end(), rng);
  FeatureMatches wrong = verified;
  for (Eigen::Index r = 0; r < verified.rows(); ++r) wrong(r, 1) = verified(permutation[r], 1);
  matches.verified_matches[0] = wrong;
  sim::PhotoLabelStats wrong_stats;
  sim::LabelPhotoMatches(survey, renderer, matches, sim::PhotoLabelOptions(), &wrong_stats);
  EXPECT_LT(wrong_stats.num_inliers, 0.02 * wrong_stats.num_observations);
}

}  // namespace
}  // namespace deepaat

namespace deepaat {
namespace {

// Files under `root` (relative paths), recursively.
std::set<std::string> ListFiles(const std::string& root) {
  std::set<std::string> files;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(root)) {
    if (entry.is_regular_file())
      files.insert(std::filesystem::relative(entry.path(), root).string());
  }
  return files;
}

TEST(BundledSample, RegeneratesByteForByte) {
  const std::string sample = test::TestDataDir() + "/rendered_sample";
  test::TempDir dir;
  const test::CommandResult made =
      test::RunCommand("DEEPAAT_BIN=" + test::DeepaatBinary() + " " + test::SourceDir() +
                       "/scripts/make_sample.sh " + (dir / "sample"));
  ASSERT_EQ(made.exit_code, 0) << made.output;
  std::set<std::string> bundled = ListFiles(sample);
  bundled.erase("README.md");
  EXPECT_EQ(ListFiles(dir / "sample"), bundled);
  EXPECT_EQ(bundled.count("images/IMG_00012.JPG"), 1u);
  for (const std::string& file : bundled) {
    EXPECT_TRUE(test::ReadFileBytes(sample + "/" + file) ==
                test::ReadFileBytes(dir / ("sample/" + file)))
        << file << " differs from scripts/make_sample.sh's";
  }
}

}  // namespace
}  // namespace deepaat
