// `deepaat mapper` end to end on a simulated 160-image survey (several
// clusters): registration, accuracy against the ground truth, COLMAP
// interop, input database untouched.
#include <gtest/gtest.h>

#include <filesystem>

#include "colmap_ext/model_io.h"
#include "mapper/sfm/evaluation.h"
#include "network/pose_network.h"
#include "tests/pipeline/pipeline_test_util.h"

namespace deepaat {
namespace {

namespace fs = std::filesystem;

// One simulated survey shared by the tests of this file. Keypoint noise
// 0.3 px: a perfect reconstruction then has a mean reprojection error of
// about 0.3 * sqrt(pi / 2) = 0.38 px, plus the wrong matches that pass the
// 4 px filter.
class MapperIntegration : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    temp_ = new test::TempDir();
    survey_ = *temp_ / "survey";
    const test::CommandResult sim = test::RunCommand(
        test::DeepaatBinary() + " simulate --output_path " + survey_ +
        " --num_images 160 --seed 5 --write_plot 0 --Features.num_keypoints 500"
        " --Features.keypoint_noise_px 0.3");
    ASSERT_EQ(sim.exit_code, 0) << sim.output;
  }
  static void TearDownTestSuite() {
    delete temp_;
    temp_ = nullptr;
  }

  // Runs the mapper into a fresh OUT; returns the result.
  test::CommandResult Map(const std::string& out, const std::string& extra) {
    fs::create_directories(out);
    return test::RunCommand(test::DeepaatBinary() + " mapper --database_path " + survey_ +
                            "/database.db --output_path " + out +
                            " --DeepAAT.max_cluster_size 60 " + extra);
  }

  // Bounds on the block's shape after a sim3 alignment to the truth.
  struct Bounds {
    double max_reprojection_px;
    double max_mean_centre_m;
    double max_mean_rotation_deg;
  };

  void ExpectAccurate(const std::string& model_dir, const Bounds& bounds) {
    const SparseModel model = test::ReadModelInFrameOf(model_dir, survey_ + "/reference");
    const SparseModel truth = ReadModel(survey_ + "/reference");
    EXPECT_EQ(model.images.size(), 160u);
    EXPECT_GT(model.points3D.size(), 3000u);
    EvaluationOptions absolute;
    absolute.align = false;
    const EvaluationResult in_enu = Evaluate(model, truth, absolute);
    const EvaluationResult shape = Evaluate(model, truth, EvaluationOptions());
    std::printf("[ figures  ] %zu images, %zu points, %.3f px; centres %.3f m (ENU, GPS-bias "
                "limited), %.3f m aligned; rotations %.3f deg (max %.3f)\n",
                model.images.size(), model.points3D.size(), in_enu.mean_reprojection_error_px,
                in_enu.position_error_m.mean, shape.position_error_m.mean,
                shape.rotation_error_deg.mean, shape.rotation_error_deg.max);
    EXPECT_EQ(in_enu.common_images, 160u);
    EXPECT_LE(in_enu.mean_reprojection_error_px, bounds.max_reprojection_px);
    // Georeferenced by the GPS prior alone: within the simulated GPS bias.
    EXPECT_LT(in_enu.position_error_m.mean, 5.0);
    EXPECT_LT(shape.position_error_m.mean, bounds.max_mean_centre_m);
    EXPECT_LT(shape.rotation_error_deg.mean, bounds.max_mean_rotation_deg);
    EXPECT_LT(shape.rotation_error_deg.max, 5 * bounds.max_mean_rotation_deg);
  }

  // COLMAP reads the model, and its bundle adjuster does not improve it
  // materially (nor make it worse).
  void ExpectColmapReadsAndKeeps(const std::string& model_dir) {
    const test::CommandResult analyzer =
        test::RunCommand("colmap model_analyzer --path " + model_dir);
    ASSERT_EQ(analyzer.exit_code, 0) << analyzer.output;
    EXPECT_EQ(test::ParseAnalyzerCount(analyzer.output, "Registered images"), 160u);
    const double ours = test::ParseAnalyzerReprojectionError(analyzer.output);
    EXPECT_GT(ours, 0.0);
    EXPECT_LE(ours, 0.6);
    const std::string adjusted = model_dir + "_colmap_ba";
    fs::create_directories(adjusted);
    const test::CommandResult ba = test::RunCommand(
        "colmap bundle_adjuster --input_path " + model_dir + " --output_path " + adjusted +
        " --BundleAdjustment.max_num_iterations 20");
    ASSERT_EQ(ba.exit_code, 0) << ba.output;
    const test::CommandResult after = test::RunCommand("colmap model_analyzer --path " + adjusted);
    const double theirs = test::ParseAnalyzerReprojectionError(after.output);
    std::printf("[ figures  ] colmap bundle_adjuster: %.4f px -> %.4f px\n", ours, theirs);
    EXPECT_GT(theirs, 0.0);
    EXPECT_GE(theirs, ours - 0.05) << "COLMAP's BA found a much better optimum";
    EXPECT_EQ(test::ParseAnalyzerCount(after.output, "Registered images"), 160u);
  }

  static test::TempDir* temp_;
  static std::string survey_;
};

test::TempDir* MapperIntegration::temp_ = nullptr;
std::string MapperIntegration::survey_;

TEST_F(MapperIntegration, GpsRotationAveragingRegistersEveryImageAccurately) {
  const std::string db_before = test::ReadFileBytes(survey_ + "/database.db");
  const std::string out = *temp_ / "out_rotavg";
  // The simulated cameras' principal points are off the image centre by
  // ~10 px: with it fixed (COLMAP's default) strips flown in opposite
  // directions end up ~1 m apart; refined, the block is exact.
  const test::CommandResult run =
      Map(out, "--DeepAAT.pose_init gps_rotavg --Mapper.ba_refine_principal_point 1");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  // Several clusters (160 images, at most 60 per cluster).
  EXPECT_NE(run.output.find("Clustering: 1 components"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("cluster 3/"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("Registered images: 160 / 160"), std::string::npos);
  EXPECT_NE(run.output.find("bundle adjustment"), std::string::npos);
  EXPECT_TRUE(fs::exists(out + "/0/cameras.bin"));
  EXPECT_TRUE(fs::exists(out + "/0/origin.txt"));
  EXPECT_FALSE(fs::exists(out + "/1"));
  // No staging folder left behind.
  for (const auto& entry : fs::directory_iterator(out)) {
    EXPECT_EQ(entry.path().filename(), "0");
  }
  ExpectAccurate(out + "/0", {0.45, 0.1, 0.1});
  EXPECT_EQ(test::ReadFileBytes(survey_ + "/database.db"), db_before)
      << "the input database changed";

  ExpectColmapReadsAndKeeps(out + "/0");
}

TEST_F(MapperIntegration, NetworkInitialisationWithShippedWeights) {
  if (!fs::exists(DefaultWeightsPath())) {
    GTEST_SKIP() << "no shipped weights at " << DefaultWeightsPath();
  }
  // The default pipeline (network + rotation guard), principal point
  // refined as above.
  const std::string db_before = test::ReadFileBytes(survey_ + "/database.db");
  const std::string out = *temp_ / "out_network";
  const test::CommandResult run = Map(out, "--Mapper.ba_refine_principal_point 1");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("DeepAAT network"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("Registered images: 160 / 160"), std::string::npos);
  ExpectAccurate(out + "/0", {0.45, 0.1, 0.1});
  ExpectColmapReadsAndKeeps(out + "/0");
  EXPECT_EQ(test::ReadFileBytes(survey_ + "/database.db"), db_before)
      << "the input database changed";
}

TEST_F(MapperIntegration, NetworkRunNeverLoadsLibtorch) {
  if (!fs::exists(DefaultWeightsPath())) {
    GTEST_SKIP() << "no shipped weights at " << DefaultWeightsPath();
  }
  // The dynamic loader's own log of every file it opens (LD_DEBUG=files,
  // one log per process), for a network-initialised mapper run.
  const std::string out = *temp_ / "out_no_torch";
  const std::string log = *temp_ / "loader";
  fs::create_directories(out);
  const test::CommandResult run = test::RunCommand(
      "LD_DEBUG=files LD_DEBUG_OUTPUT=" + log + " " + test::DeepaatBinary() +
      " mapper --database_path " + survey_ + "/database.db --output_path " + out +
      " --DeepAAT.max_cluster_size 60 --DeepAAT.pose_init network");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("DeepAAT network"), std::string::npos) << run.output;
  std::string opened;
  for (const auto& entry : fs::directory_iterator(temp_->path())) {
    if (entry.path().filename().string().rfind("loader", 0) == 0) {
      opened += test::ReadFileBytes(entry.path().string());
    }
  }
  // The log is the loader's: it names what deepaat does link.
  ASSERT_NE(opened.find("file=libGeographicLib"), std::string::npos) << "no loader log at " << log << ".*";
  EXPECT_EQ(opened.find("libtorch"), std::string::npos);
  EXPECT_EQ(opened.find("libdeepaat_torch"), std::string::npos);
}

TEST_F(MapperIntegration, NetworkWithColmapDefaultsStaysBelowGpsNoise) {
  if (!fs::exists(DefaultWeightsPath())) {
    GTEST_SKIP() << "no shipped weights at " << DefaultWeightsPath();
  }
  // COLMAP's defaults (principal point fixed): limited by the simulated
  // principal-point offset, still far below the GPS noise.
  const std::string out = *temp_ / "out_network_pp_fixed";
  const test::CommandResult run = Map(out, "");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  ExpectAccurate(out + "/0", {0.6, 1.0, 0.2});
}

TEST_F(MapperIntegration, PredictWritesUnadjustedModel) {
  if (!fs::exists(DefaultWeightsPath())) {
    GTEST_SKIP() << "no shipped weights at " << DefaultWeightsPath();
  }
  const std::string out = *temp_ / "out_predict";
  fs::create_directories(out);
  const test::CommandResult run =
      test::RunCommand(test::DeepaatBinary() + " predict --database_path " + survey_ +
                       "/database.db --output_path " + out);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_EQ(run.output.find("Global bundle adjustment"), std::string::npos);
  const SparseModel model = ReadModel(out + "/0");
  EXPECT_GT(model.images.size(), 100u);
  EXPECT_GT(model.points3D.size(), 1000u);
}

TEST_F(MapperIntegration, KilledRunLeavesNoModel) {
  const std::string out = *temp_ / "out_killed";
  fs::create_directories(out);
  // SIGKILL mid-run: once the log reaches the global BA (a fixed point, not
  // a timeout a faster mapper could outrun).
  const std::string log = *temp_ / "killed.log";
  const test::CommandResult run = test::RunCommand(
      "bash -c '" + test::DeepaatBinary() + " mapper --database_path " + survey_ +
      "/database.db --output_path " + out + " --DeepAAT.pose_init gps_rotavg > " + log +
      " 2>&1 & pid=$!; for i in $(seq 1200); do grep -q \"Global bundle adjustment\" " + log +
      " && break; sleep 0.01; done; kill -KILL $pid; wait $pid'");
  EXPECT_NE(run.exit_code, 0);
  const std::string output = test::ReadFileBytes(log);
  EXPECT_NE(output.find("Global bundle adjustment"), std::string::npos) << output;
  EXPECT_EQ(output.find("Wrote "), std::string::npos) << "the run finished before the kill";
  EXPECT_FALSE(fs::exists(out + "/0"));
}

}  // namespace
}  // namespace deepaat
