// `deepaat mapper` on surveys whose GPS is wrong for some images: a fix
// that had not settled at the start of the flight and multipath spikes
// (the simulator's --Gps.start_offset_* / spike_*), and the issue's case on
// a copy of the shared brighton_beach database. The images decide where an
// image is; every wrong fix is named; nothing is placed wrongly.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <regex>
#include <set>

#include "colmap_ext/model_io.h"
#include "colmap_ext/util/math.h"
#include "mapper/io/sparse_model_conversion.h"
#include "mapper/pipeline/evaluation.h"
#include "network/pose_network.h"
#include "tests/pipeline/pipeline_test_util.h"

namespace deepaat {
namespace {

namespace fs = std::filesystem;

constexpr int kNumImages = 100;

// The "GPS outliers: N (NAME R m, ...)" summary line of a mapper run.
std::map<std::string, double> NamedGpsOutliers(const std::string& output) {
  std::map<std::string, double> named;
  const size_t at = output.find("GPS outliers: ");
  if (at == std::string::npos) return named;
  const std::string line = output.substr(at, output.find('\n', at) - at);
  const std::regex entry(R"(([A-Za-z0-9_.]+) ([0-9.]+) m)");
  for (auto it = std::sregex_iterator(line.begin(), line.end(), entry);
       it != std::sregex_iterator(); ++it) {
    named[(*it)[1]] = std::stod((*it)[2]);
  }
  return named;
}

// gps_outliers.txt of a simulated survey: the moved images' names.
std::set<std::string> TrueGpsOutliers(const std::string& survey) {
  std::set<std::string> names;
  std::ifstream file(survey + "/gps_outliers.txt");
  std::string name, kind;
  double e, n, u;
  while (file >> name >> kind >> e >> n >> u) names.insert(name);
  return names;
}

test::CommandResult Map(const std::string& database, const std::string& out,
                        const std::string& extra) {
  fs::create_directories(out);
  return test::RunCommand(test::DeepaatBinary() + " mapper --database_path " + database +
                          " --output_path " + out + " " + extra);
}

// Per image name, the centre error against the survey's truth after the
// evaluation's robust sim3.
std::map<std::string, double> CentreErrors(const std::string& model_dir,
                                           const std::string& survey) {
  const EvaluationResult result =
      Evaluate(ReadReconstruction(model_dir), ReadReconstruction(survey + "/reference"),
               EvaluationOptions());
  std::map<std::string, double> errors;
  for (const ImageError& image : result.per_image) errors[image.name] = image.position_error;
  return errors;
}

// Per image name, the distance of its centre from the same image's centre
// in `reference_dir`'s model, after a least-squares sim3 of the common
// centres (a misplaced image pulls that fit, and still shows).
std::map<std::string, double> CentreDeviations(const std::string& model_dir,
                                               const std::string& reference_dir) {
  Reconstruction model = ReadReconstruction(model_dir);
  const Reconstruction reference = ReadReconstruction(reference_dir);
  Sim3 to_reference;
  if (!AlignModels(model, reference, nullptr, &to_reference)) return {};
  TransformModel(to_reference, &model);
  std::map<std::string, double> deviations;
  for (const Image& image : model.images) {
    const Image* other = reference.FindImageByName(image.name);
    if (other != nullptr) {
      deviations[image.name] = (image.ProjectionCenter() - other->ProjectionCenter()).norm();
    }
  }
  return deviations;
}

double MedianOf(const std::map<std::string, double>& values) {
  std::vector<double> v;
  for (const auto& [name, value] : values) v.push_back(value);
  return Median(std::move(v));
}

// Surveys of one flight plan and seed; only their GPS differs (and the
// pairs the spatial matcher picks from it). Matched with COLMAP's default
// spatial_matcher neighbour count (50): a 100 m spike puts an image's GPS
// a footprint away from its neighbours.
class GpsOutlierSurveys : public ::testing::TestWithParam<double> {
 protected:
  // The clean survey and its run serve every test of the fixture: made
  // once per build of the binary (test::CachedFolder), not once per test
  // process.
  static void SetUpTestSuite() {
    if (temp_ != nullptr) return;
    temp_ = std::make_unique<test::TempDir>();
    const std::string cache =
        test::CachedFolder("gps_outlier_clean_survey", [](const std::string& dir) {
          Simulate(dir + "/survey", "");
          const test::CommandResult run =
              Map(dir + "/survey/database.db", dir + "/out", kMapperArgs);
          ASSERT_EQ(run.exit_code, 0) << run.output;
          std::ofstream(dir + "/mapper.log") << run.output;
        });
    clean_ = cache + "/survey";
    clean_out_ = cache + "/out";
    clean_errors_ = CentreErrors(clean_out_ + "/0", clean_);
    clean_median_m_ = MedianOf(clean_errors_);
    for (const auto& [name, error] : clean_errors_) clean_max_m_ = std::max(clean_max_m_, error);
    std::ifstream log(cache + "/mapper.log");
    const std::string output((std::istreambuf_iterator<char>(log)),
                             std::istreambuf_iterator<char>());
    std::printf(
        "[ figures  ] clean survey: %zu images, centre error median %.4f m, max %.4f m; "
        "GPS outliers named %zu\n",
        clean_errors_.size(), clean_median_m_, clean_max_m_, NamedGpsOutliers(output).size());
  }

  static std::string Simulate(const std::string& dir, const std::string& gps_args) {
    const test::CommandResult sim = test::RunCommand(
        test::DeepaatBinary() + " simulate --output_path " + dir + " --num_images " +
        std::to_string(kNumImages) +
        " --seed 17 --write_plot 0 --Features.num_keypoints 500 --Features.keypoint_noise_px 0.3"
        " --Matching.max_num_neighbors 50 " +
        gps_args);
    EXPECT_EQ(sim.exit_code, 0) << sim.output;
    return dir;
  }

  // Every image where the clean survey's run put it, within twice that
  // run's median centre error of the truth, and the block as accurate.
  // (Each centre's own error against twice the clean median cannot be the
  // bound: the clean run's errors reach ~2.7 x their median.)
  static void ExpectAsAccurateAsTheCleanSurvey(const std::string& model_dir,
                                               const std::string& survey, size_t num_images,
                                               const std::set<std::string>& moved) {
    const std::map<std::string, double> errors = CentreErrors(model_dir, survey);
    const std::map<std::string, double> deviations = CentreDeviations(model_dir, clean_out_ + "/0");
    ASSERT_EQ(errors.size(), num_images);
    ASSERT_EQ(deviations.size(), num_images);
    double worst_error = 0.0, worst_deviation = 0.0;
    for (const auto& [name, deviation] : deviations) {
      worst_error = std::max(worst_error, errors.at(name));
      worst_deviation = std::max(worst_deviation, deviation);
      EXPECT_LE(deviation, 2.0 * clean_median_m_)
          << name << (moved.count(name) ? " (moved GPS)" : "") << ": " << errors.at(name)
          << " m from the truth";
    }
    EXPECT_LE(MedianOf(errors), 2.0 * clean_median_m_);
    EXPECT_LE(worst_error, 2.0 * clean_max_m_);
    std::printf(
        "[ figures  ] centre error median %.4f m, max %.4f m (clean run: %.4f, %.4f); "
        "at most %.4f m from the clean run's centre\n",
        MedianOf(errors), worst_error, clean_median_m_, clean_max_m_, worst_deviation);
  }

  static constexpr const char* kMapperArgs =
      "--DeepAAT.pose_init gps_rotavg --Mapper.ba_refine_principal_point 1";
  static std::unique_ptr<test::TempDir> temp_;
  static std::string clean_, clean_out_;
  static std::map<std::string, double> clean_errors_;
  static double clean_median_m_, clean_max_m_;
};

std::unique_ptr<test::TempDir> GpsOutlierSurveys::temp_;
std::string GpsOutlierSurveys::clean_;
std::string GpsOutlierSurveys::clean_out_;
std::map<std::string, double> GpsOutlierSurveys::clean_errors_;
double GpsOutlierSurveys::clean_median_m_ = 0.0;
double GpsOutlierSurveys::clean_max_m_ = 0.0;

TEST_P(GpsOutlierSurveys, EveryImageRegisteredAccuratelyAndEveryWrongFixNamed) {
  const double metres = GetParam();
  char args[200];
  std::snprintf(args, sizeof(args),
                "--Gps.start_offset_images 4 --Gps.start_offset_m %g --Gps.spike_fraction 0.05 "
                "--Gps.spike_m %g",
                metres, metres);
  const std::string survey = Simulate(*temp_ / ("offset_" + std::to_string(int(metres))), args);
  const std::set<std::string> truth = TrueGpsOutliers(survey);
  ASSERT_EQ(truth.size(), 9u);
  const std::string out = *temp_ / ("out_" + std::to_string(int(metres)));
  const test::CommandResult run = Map(survey + "/database.db", out, kMapperArgs);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("Registered images: 100 / 100"), std::string::npos) << run.output;

  const std::map<std::string, double> named = NamedGpsOutliers(run.output);
  for (const std::string& name : truth) {
    ASSERT_TRUE(named.count(name)) << name << " not named as a GPS outlier:\n" << run.output;
    EXPECT_NEAR(named.at(name), metres, 0.25 * metres) << name;
  }
  for (const auto& [name, residual] : named) {
    EXPECT_TRUE(truth.count(name)) << name << " named (" << residual << " m) but its GPS is good";
  }

  ExpectAsAccurateAsTheCleanSurvey(out + "/0", survey, kNumImages, truth);
}

INSTANTIATE_TEST_SUITE_P(Offsets, GpsOutlierSurveys, ::testing::Values(20.0, 50.0, 100.0),
                         [](const ::testing::TestParamInfo<double>& info) {
                           return std::to_string(int(info.param)) + "m";
                         });

TEST_F(GpsOutlierSurveys, AnImageWithTooFewObservationsIsLeftOutNotPlacedByItsGps) {
  // IMG_00050 keeps one pair of 12 matches (below the 15-observation gate;
  // the run admits pairs from 10, which changes no other pair: the
  // simulated matcher stores none below 15) and its GPS is moved 60 m north.
  const std::string database = *temp_ / "weak.db";
  fs::copy_file(clean_ + "/database.db", database);
  const long long kept_pair = 50LL * 2147483647 + 51;
  const test::CommandResult sql = test::RunCommand(
      "sqlite3 " + database +
      " \"DELETE FROM two_view_geometries WHERE (pair_id / 2147483647 = "
      "50 OR pair_id % 2147483647 = 50) AND pair_id != " +
      std::to_string(kept_pair) +
      "; UPDATE two_view_geometries SET rows = 12, data = substr(data, 1, 96) WHERE pair_id = " +
      std::to_string(kept_pair) +
      "; UPDATE images SET prior_tx = prior_tx + 0.00054 WHERE image_id = 50;\"");
  ASSERT_EQ(sql.exit_code, 0) << sql.output;
  const std::string out = *temp_ / "weak_out";
  const test::CommandResult run =
      Map(database, out, std::string(kMapperArgs) + " --Mapper.min_num_matches 10");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("image IMG_00050.JPG left unregistered: "), std::string::npos)
      << run.output;
  EXPECT_NE(run.output.find("Registered images: 99 / 100"), std::string::npos) << run.output;
  EXPECT_EQ(ReadReconstruction(out + "/0").FindImageByName("IMG_00050.JPG"), nullptr);
  ExpectAsAccurateAsTheCleanSurvey(out + "/0", clean_, kNumImages - 1, {});
}

// The issue's case: DJI_0018's GPS moved 60 m north, DJI_0019's 60 m east,
// on a copy of the shared database.
class GpsOutliersBrightonBeach : public ::testing::TestWithParam<const char*> {};

TEST_P(GpsOutliersBrightonBeach, TwoMovedFixesAreNamedAndTheBlockKeepsItsShape) {
  DEEPAAT_REQUIRE_SHARED_DATA_SET(dir, "brighton_beach");
  const std::string pose_init = GetParam();
  if (pose_init == "network" && !fs::exists(DefaultWeightsPath())) {
    GTEST_SKIP() << "no shipped weights at " << DefaultWeightsPath();
  }
  test::TempDir temp;
  const std::string moved = temp / "moved.db";
  fs::copy_file(dir + "/database.db", moved);
  const test::CommandResult sql =
      test::RunCommand("sqlite3 " + moved +
                       " \"UPDATE images SET prior_tx = prior_tx + 0.00054 WHERE image_id = 1; "
                       "UPDATE images SET prior_ty = prior_ty + 0.00079 WHERE image_id = 2;\"");
  ASSERT_EQ(sql.exit_code, 0) << sql.output;
  const std::string args = "--DeepAAT.pose_init " + pose_init;
  const test::CommandResult untouched = Map(dir + "/database.db", temp / "untouched", args);
  ASSERT_EQ(untouched.exit_code, 0) << untouched.output;
  const test::CommandResult run = Map(moved, temp / "moved", args);
  ASSERT_EQ(run.exit_code, 0) << run.output;

  EXPECT_NE(run.output.find("Registered images: 18 / 18"), std::string::npos) << run.output;
  const std::map<std::string, double> named = NamedGpsOutliers(run.output);
  EXPECT_TRUE(named.count("DJI_0018.JPG")) << run.output;
  EXPECT_TRUE(named.count("DJI_0019.JPG")) << run.output;
  EXPECT_EQ(named.size(), 2u) << run.output;
  EXPECT_TRUE(NamedGpsOutliers(untouched.output).empty()) << untouched.output;

  const Reconstruction reference = ReadReconstruction(temp / "untouched/0");
  Reconstruction model = ReadReconstruction(temp / "moved/0");
  ASSERT_EQ(model.images.size(), 18u);
  Sim3 to_reference;
  ASSERT_TRUE(AlignModels(model, reference, nullptr, &to_reference));
  TransformModel(to_reference, &model);
  double worst = 0.0;
  for (const Image& image : model.images) {
    const Image* other = reference.FindImageByName(image.name);
    ASSERT_NE(other, nullptr) << image.name;
    const double distance = (image.ProjectionCenter() - other->ProjectionCenter()).norm();
    worst = std::max(worst, distance);
    EXPECT_LT(distance, 0.5) << image.name;
  }
  std::printf(
      "[ figures  ] brighton_beach (%s), two fixes moved 60 m: named %zu, centres at "
      "most %.3f m from the untouched run's\n",
      pose_init.c_str(), named.size(), worst);
}

INSTANTIATE_TEST_SUITE_P(PoseStarts, GpsOutliersBrightonBeach,
                         ::testing::Values("gps_rotavg", "network"));

}  // namespace
}  // namespace deepaat
