// The cameras' radial distortion from their pairs (camera_calibration.h) and
// the mapper's run through them after a run that lost most images, on a
// randomised survey (seed 310007 flown tilted: 90-degree lens, true k =
// -0.054, the database's k = 0 as COLMAP writes it) whose classical start
// through k = 0 was degrees off: without the calibration the BA slid into a
// wrong camera and block (a quarter of the images lost, the rest ~28 m off).
#include "mapper/sfm/camera_calibration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "colmap_ext/database.h"
#include "mapper/io/sparse_model_conversion.h"
#include "mapper/pipeline/evaluation.h"
#include "mapper/pipeline/mapper.h"
#include "mapper/sim/domain_randomization.h"
#include "mapper/sim/survey.h"
#include "mapper/sim/survey_writer.h"
#include "tests/test_util.h"

namespace deepaat {
namespace {

class WideLensSurvey : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    temp_ = new test::TempDir();
    survey_ = *temp_ / "survey";
    sim::DomainRandomizationOptions ranges;
    ranges.oblique_probability = 1.0;
    SimulationOptions options = sim::RandomizeSimulation(SimulationOptions(), ranges, 310007);
    options.num_images = 100;
    true_k_ = options.camera.radial_k;
    sim::WriteSurveyOptions write;
    write.write_plot = false;
    sim::WriteSurvey(sim::SimulateSurvey(options), survey_, write);
  }
  static void TearDownTestSuite() {
    delete temp_;
    temp_ = nullptr;
  }
  static Scene LoadSurvey() {
    SceneLoaderOptions options;
    options.load_descriptors = false;
    return LoadScene(Database(survey_ + "/database.db"), options);
  }

  static test::TempDir* temp_;
  static std::string survey_;
  static double true_k_;
};
test::TempDir* WideLensSurvey::temp_ = nullptr;
std::string WideLensSurvey::survey_;
double WideLensSurvey::true_k_ = 0.0;

TEST_F(WideLensSurvey, PairsGiveTheLensDistortionTheDatabaseLeftAtZero) {
  ASSERT_LT(true_k_, -0.04);  // the wide lens this survey is for
  Scene scene = LoadSurvey();
  ASSERT_EQ(scene.cameras.size(), 1u);
  ASSERT_EQ(scene.cameras[0].params[3], 0.0);
  const std::vector<CameraCalibration> calibrations =
      CalibrateRadialDistortion(CameraCalibrationOptions(), &scene);
  ASSERT_EQ(calibrations.size(), 1u);
  const CameraCalibration& c = calibrations[0];
  EXPECT_TRUE(c.applied);
  EXPECT_GE(c.num_pairs, 30);
  EXPECT_NEAR(c.k_estimated, true_k_, 0.15 * std::abs(true_k_));
  EXPECT_LT(c.median_error_px_after, c.median_error_px_before);
  EXPECT_EQ(scene.cameras[0].params[3], c.k_estimated);
  EXPECT_TRUE(scene.Recalibrated(scene.images[0]));
}

TEST_F(WideLensSurvey, CalibratedCamerasAndSkippedRunsAreKept) {
  Scene scene = LoadSurvey();
  scene.cameras[0].params[3] = 0.01;  // a k the database has: someone calibrated it
  EXPECT_TRUE(CalibrateRadialDistortion(CameraCalibrationOptions(), &scene).empty());
  EXPECT_EQ(scene.cameras[0].params[3], 0.01);
  EXPECT_FALSE(scene.Recalibrated(scene.images[0]));
  scene.cameras[0].params[3] = 0.0;
  CameraCalibrationOptions skip;
  skip.skip = true;
  EXPECT_TRUE(CalibrateRadialDistortion(skip, &scene).empty());
  EXPECT_EQ(scene.cameras[0].params[3], 0.0);
}

MapperResult SolveFromAveragedRotations(const CameraCalibrationOptions& calibration,
                                        const Scene& scene) {
  MapperOptions options;
  options.pose_init.type = PoseInitType::kGpsRotationAveraging;
  options.calibration = calibration;
  return Mapper(options).Solve(scene);
}

// Through the calibrated camera the start is good enough for the BA to find
// the block (through k = 0 whether it does depends on the last digits of the
// first rounds: 75, 83 or all 100 images, the first ~28 m off).
TEST_F(WideLensSurvey, ThroughTheCalibratedCameraTheMapperFindsTheBlock) {
  Scene scene = LoadSurvey();
  ASSERT_TRUE(CalibrateRadialDistortion(CameraCalibrationOptions(), &scene)[0].applied);
  const MapperResult result = SolveFromAveragedRotations(CameraCalibrationOptions(), scene);
  EXPECT_TRUE(result.report.camera_calibrations.empty());  // nothing lost: no second run
  ASSERT_EQ(result.models.size(), 1u);
  EXPECT_EQ(result.models[0].images.size(), 100u);
  const EvaluationResult accuracy =
      Evaluate(result.models[0], ReadReconstruction(survey_ + "/reference"), EvaluationOptions());
  EXPECT_LT(accuracy.position_error_m.mean, 2.0);
  EXPECT_LT(accuracy.rotation_error_deg.mean, 1.0);
  EXPECT_LT(result.models[0].MeanReprojectionError(), 1.0);
  EXPECT_NEAR(result.models[0].cameras[0].params[3], true_k_, 0.1 * std::abs(true_k_));
}

// A run below min_registered_fraction (here: any run) is made again through
// the calibrated camera; the run registering more is kept, the database's
// on a tie; the caller's scene stays the database's either way.
TEST_F(WideLensSurvey, ALossyRunIsMadeAgainAndTheInputSceneStaysAsItWas) {
  const Scene scene = LoadSurvey();
  CameraCalibrationOptions calibration;
  calibration.min_registered_fraction = 1.01;
  const MapperResult result = SolveFromAveragedRotations(calibration, scene);
  ASSERT_EQ(result.report.camera_calibrations.size(), 1u);
  const CameraCalibration& c = result.report.camera_calibrations[0];
  EXPECT_TRUE(c.applied);
  EXPECT_GT(result.report.timings.calibration_s, 0.0);
  ASSERT_EQ(result.models.size(), 1u);
  EXPECT_EQ(scene.cameras[0].params[3], 0.0);
  EXPECT_FALSE(scene.Recalibrated(scene.images[0]));
  // The model's camera is the kept run's: when that is the calibrated one,
  // its k (refined by the BA from the calibrated value) is nearer the
  // calibrated k than the database's 0.
  ASSERT_EQ(result.models[0].cameras.size(), 1u);
  const double k = result.models[0].cameras[0].params[3];
  if (result.report.kept_recalibrated) EXPECT_LT(std::abs(k - c.k_estimated), std::abs(k));
  // Either way the kept run is the one through the calibrated camera or one
  // registering at least as many images: the calibrated run registers all.
  EXPECT_EQ(result.models[0].images.size(), 100u);
}

}  // namespace
}  // namespace deepaat
