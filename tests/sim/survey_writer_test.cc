// The files `deepaat simulate` writes, read back with colmap_ext and colmap.
#include "mapper/sim/survey_writer.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "colmap_ext/database.h"
#include "colmap_ext/model_io.h"
#include "colmap_ext/util/error.h"
#include "mapper/sim/descriptors.h"
#include "tests/sim/sim_test_util.h"
#include "tests/test_util.h"

namespace deepaat {
namespace {

namespace fs = std::filesystem;

size_t CountLines(const std::string& path) {
  std::ifstream file(path);
  size_t n = 0;
  for (std::string line; std::getline(file, line);) ++n;
  return n;
}

TEST(SurveyWriter, DatabaseAndGroundTruthReadBack) {
  test::TempDir temp;
  const sim::SimulatedSurvey survey = sim::SimulateSurvey(test::SmallSurveyOptions(21));
  const std::string dir = temp / "survey";
  sim::WriteSurvey(survey, dir);

  const Database database(dir + "/database.db");
  const std::vector<Camera> cameras = database.ReadAllCameras();
  ASSERT_EQ(cameras.size(), 1u);
  EXPECT_EQ(cameras[0].model, CameraModelId::kSimpleRadial);
  EXPECT_TRUE(cameras[0].has_prior_focal_length);
  EXPECT_EQ(cameras[0].params, survey.prior_camera.params);
  const std::vector<DatabaseImage> images = database.ReadAllImages();
  ASSERT_EQ(images.size(), survey.images.size());
  const EnuFrame frame = EnuFrame::Read(dir + "/reference/origin.txt");
  for (size_t i = 0; i < images.size(); ++i) {
    EXPECT_EQ(images[i].name, survey.images[i].name);
    ASSERT_TRUE(images[i].position_prior.has_value());
    EXPECT_EQ(images[i].position_prior->coordinate_system, PriorCoordinateSystem::kWGS84);
    const Eigen::Vector3d enu = frame.Wgs84ToEnu(images[i].position_prior->position);
    EXPECT_LT((enu - survey.images[i].gps_enu).norm(), 1e-3);
    const FeatureKeypoints keypoints = database.ReadKeypoints(images[i].image_id);
    EXPECT_EQ(keypoints.cols(), 6);
    EXPECT_EQ(keypoints, sim::SurveyKeypoints(survey, i));
    EXPECT_EQ(database.ReadDescriptors(images[i].image_id), sim::SurveyDescriptors(survey, i));
  }
  const auto matches = database.ReadAllMatches();
  const auto geometries = database.ReadTwoViewGeometries();
  ASSERT_EQ(matches.size(), survey.pairs.size());
  ASSERT_EQ(geometries.size(), survey.pairs.size());
  size_t verified = 0;
  for (const TwoViewGeometry& geometry : geometries) {
    if (geometry.inlier_matches.rows() == 0) continue;
    ++verified;
    EXPECT_TRUE(geometry.config == TwoViewConfig::kCalibrated ||
                geometry.config == TwoViewConfig::kPlanarOrPanoramic);
    EXPECT_GT(geometry.E.norm(), 0.0);
    EXPECT_GT(geometry.H.norm(), 0.0);
    EXPECT_GT(geometry.F.norm(), 0.0);
  }
  EXPECT_EQ(verified, survey.stats.num_verified_pairs);
  for (const ImagePairMatches& pair : matches) {
    const TwoViewGeometry* geometry = nullptr;
    for (const auto& g : geometries) {
      if (g.image_id1 == pair.image_id1 && g.image_id2 == pair.image_id2) geometry = &g;
    }
    ASSERT_NE(geometry, nullptr);
    EXPECT_GE(pair.matches.rows(), geometry->inlier_matches.rows());
  }

  const SparseModel reference = ReadModel(dir + "/reference");
  EXPECT_EQ(reference.images.size(), survey.images.size());
  EXPECT_GT(reference.points3D.size(), 100u);
  EXPECT_LT(reference.MeanReprojectionError(), 2.0 * survey.options.features.keypoint_noise_px);
  EXPECT_EQ(CountLines(dir + "/labels.txt"), survey.stats.num_labelled);
  EXPECT_EQ(CountLines(dir + "/gps.txt"), survey.images.size());
  {
    std::ifstream gps(dir + "/gps.txt");
    std::string name;
    double te, tn, tu, ge, gn, gu;
    gps >> name >> te >> tn >> tu >> ge >> gn >> gu;
    EXPECT_EQ(name, survey.images[0].name);
    EXPECT_NEAR(te, survey.images[0].pose.Center().x(), 1e-3);
    EXPECT_NEAR(gu, survey.images[0].gps_enu.z(), 1e-3);
  }
  EXPECT_GT(fs::file_size(dir + "/flight_plan.png"), 1000u);
  // Nothing but the output itself is left in the parent folder.
  size_t entries = 0;
  for (const auto& entry : fs::directory_iterator(temp.path())) entries += entry.path() != dir;
  EXPECT_EQ(entries, 0u);
}

TEST(SurveyWriter, ColmapModelAnalyzerReadsTheReference) {
  test::TempDir temp;
  const sim::SimulatedSurvey survey = sim::SimulateSurvey(test::SmallSurveyOptions(22));
  sim::WriteSurvey(survey, temp / "survey", sim::WriteSurveyOptions{false});
  const test::CommandResult result =
      test::RunCommand("colmap model_analyzer --path " + (temp / "survey") + "/reference");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_NE(result.output.find("Images: " + std::to_string(survey.images.size())),
            std::string::npos)
      << result.output;
}

TEST(SurveyWriter, SameSeedGivesAByteIdenticalDatabase) {
  test::TempDir temp;
  for (const char* name : {"a", "b"}) {
    sim::WriteSurvey(sim::SimulateSurvey(test::SmallSurveyOptions(31)), temp / name,
                     sim::WriteSurveyOptions{false});
  }
  sim::WriteSurvey(sim::SimulateSurvey(test::SmallSurveyOptions(32)), temp / "c",
                   sim::WriteSurveyOptions{false});
  const std::string a = test::ReadFileBytes(temp / "a/database.db");
  ASSERT_GT(a.size(), 100000u);
  EXPECT_TRUE(a == test::ReadFileBytes(temp / "b/database.db"));
  EXPECT_FALSE(a == test::ReadFileBytes(temp / "c/database.db"));
  EXPECT_EQ(test::ReadFileBytes(temp / "a/labels.txt"), test::ReadFileBytes(temp / "b/labels.txt"));
}

TEST(SurveyWriter, RefusesANonEmptyOutputFolder) {
  test::TempDir temp;
  fs::create_directories(temp / "out");
  std::ofstream(temp / "out/keep.txt") << "user data";
  const sim::SimulatedSurvey survey = sim::SimulateSurvey(test::SmallSurveyOptions(23));
  try {
    sim::WriteSurvey(survey, temp / "out");
    FAIL() << "expected deepaat::Error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("not an empty folder"), std::string::npos);
  }
  EXPECT_TRUE(fs::exists(temp / "out/keep.txt"));
  // An existing empty folder is fine.
  fs::create_directories(temp / "empty");
  sim::WriteSurvey(survey, temp / "empty", sim::WriteSurveyOptions{false});
  EXPECT_TRUE(fs::exists(temp / "empty/database.db"));
}

TEST(SurveyWriter, InvalidOptionsAreAClearError) {
  SimulationOptions options = test::SmallSurveyOptions(1);
  options.flight.forward_overlap = 1.5;
  try {
    sim::SimulateSurvey(options);
    FAIL() << "expected deepaat::Error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("--Flight.forward_overlap"), std::string::npos);
  }
}

TEST(SimulateCommand, WritesASurveyAndRefusesToOverwriteIt) {
  test::TempDir temp;
  const std::string command = test::DeepaatBinary() + " simulate --output_path " + (temp / "s") +
                              " --num_images 12 --seed 4 --Features.num_keypoints 400 "
                              "--Flight.altitude_agl_m 80 --Gps.rtk 1";
  const test::CommandResult first = test::RunCommand(command);
  ASSERT_EQ(first.exit_code, 0) << first.output;
  for (const char* file : {"database.db", "labels.txt", "gps.txt", "gps_outliers.txt",
                           "flight_plan.png", "reference/cameras.bin", "reference/images.bin",
                           "reference/points3D.bin", "reference/origin.txt"}) {
    EXPECT_TRUE(fs::exists(temp.path() / "s" / file)) << file;
  }
  EXPECT_EQ(Database(temp / "s/database.db").NumImages(), 12u);
  // RTK: GPS within centimetres of the truth.
  std::ifstream gps(temp / "s/gps.txt");
  std::string name;
  double t[3], g[3];
  while (gps >> name >> t[0] >> t[1] >> t[2] >> g[0] >> g[1] >> g[2]) {
    EXPECT_LT(std::abs(t[0] - g[0]) + std::abs(t[1] - g[1]) + std::abs(t[2] - g[2]), 0.3);
  }
  const test::CommandResult second = test::RunCommand(command);
  EXPECT_EQ(second.exit_code, 1);
  EXPECT_NE(second.output.find("error: output path"), std::string::npos) << second.output;
  const test::CommandResult bad = test::RunCommand(
      test::DeepaatBinary() + " simulate --output_path " + (temp / "t") + " --num_images 1");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("--num_images"), std::string::npos) << bad.output;
}

}  // namespace
}  // namespace deepaat
