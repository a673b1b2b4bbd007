// The mapper end to end on a simulated 160-image survey (several
// clusters): registration, accuracy against the ground truth, the run
// report, COLMAP interop, input database untouched. Mapper::Solve runs
// in-process; two runs of the `deepaat` binary cover the command itself
// (flags, the written models and --report_path) and a killed run.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <regex>
#include <sstream>

#include "colmap_ext/database.h"
#include "colmap_ext/util/error.h"
#include "mapper/io/sparse_model_conversion.h"
#include "mapper/pipeline/evaluation.h"
#include "mapper/pipeline/mapper.h"
#include "mapper/sim/survey.h"
#include "mapper/sim/survey_writer.h"
#include "network/pose_network.h"
#include "network/weights_file.h"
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
    SimulationOptions options;
    options.num_images = 160;
    options.seed = 5;
    options.features.num_keypoints = 500;
    options.features.keypoint_noise_px = 0.3;
    sim::WriteSurveyOptions write;
    write.write_plot = false;
    sim::WriteSurvey(sim::SimulateSurvey(options), survey_, write);
  }
  static void TearDownTestSuite() {
    delete temp_;
    temp_ = nullptr;
  }

  // The options `deepaat mapper --DeepAAT.max_cluster_size 60` runs with.
  static MapperOptions Options(PoseInitType type, bool refine_principal_point) {
    MapperOptions options;
    options.pose_init.type = type;
    options.clustering.max_cluster_size = 60;
    options.refinement.bundle_adjustment.refine_principal_point = refine_principal_point;
    return options;
  }

  // Reads the survey's database and solves it in-process.
  static MapperResult Solve(const MapperOptions& options, Scene* scene = nullptr) {
    Mapper mapper(options);
    const Database database(survey_ + "/database.db");
    Scene loaded = LoadScene(database, mapper.SceneOptions());
    MapperResult result = mapper.Solve(loaded);
    if (scene != nullptr) *scene = std::move(loaded);
    return result;
  }

  // Runs the binary into a fresh OUT; returns the result.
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

  void ExpectAccurate(const Reconstruction& model, const Bounds& bounds) {
    const Reconstruction truth = ReadReconstruction(survey_ + "/reference");
    EXPECT_EQ(model.images.size(), 160u);
    EXPECT_GT(model.points3D.size(), 3000u);
    EvaluationOptions absolute;
    absolute.align = false;
    const EvaluationResult in_enu = Evaluate(model, truth, absolute);
    const EvaluationResult shape = Evaluate(model, truth, EvaluationOptions());
    std::printf(
        "[ figures  ] %zu images, %zu points, %.3f px; centres %.3f m (ENU, GPS-bias "
        "limited), %.3f m aligned; rotations %.3f deg (max %.3f)\n",
        model.images.size(), model.points3D.size(), in_enu.mean_reprojection_error_px,
        in_enu.position_error_m.mean, shape.position_error_m.mean, shape.rotation_error_deg.mean,
        shape.rotation_error_deg.max);
    EXPECT_EQ(in_enu.common_images, 160u);
    EXPECT_LE(in_enu.mean_reprojection_error_px, bounds.max_reprojection_px);
    // Georeferenced by the GPS prior alone: within the simulated GPS bias.
    EXPECT_LT(in_enu.position_error_m.mean, 5.0);
    EXPECT_LT(shape.position_error_m.mean, bounds.max_mean_centre_m);
    EXPECT_LT(shape.rotation_error_deg.mean, bounds.max_mean_rotation_deg);
    EXPECT_LT(shape.rotation_error_deg.max, 5 * bounds.max_mean_rotation_deg);
  }

  // A model of Solve (the scene's ENU frame) in the reference's frame.
  Reconstruction InReferenceFrame(Reconstruction model, const Scene& scene) {
    TransformModel(
        test::EnuToEnu(scene.enu_frame, EnuFrame::Read(survey_ + "/reference/origin.txt")), &model);
    model.RebuildIndex();
    return model;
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
    const test::CommandResult ba =
        test::RunCommand("colmap bundle_adjuster --input_path " + model_dir + " --output_path " +
                         adjusted + " --BundleAdjustment.max_num_iterations 20");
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

// "image NAME left unregistered: REASON" lines of a log, by name.
std::map<std::string, std::string> UnregisteredInLog(const std::string& log) {
  std::map<std::string, std::string> reasons;
  const std::regex line("  image (\\S+) left unregistered: ([^\\n]*)");
  for (auto it = std::sregex_iterator(log.begin(), log.end(), line); it != std::sregex_iterator();
       ++it) {
    reasons[(*it)[1]] = (*it)[2];
  }
  return reasons;
}

TEST_F(MapperIntegration, GpsRotationAveragingRegistersEveryImageAccurately) {
  // The simulated cameras' principal points are off the image centre by
  // ~10 px: with it fixed (COLMAP's default) strips flown in opposite
  // directions end up ~1 m apart; refined, the block is exact.
  Scene scene;
  const MapperResult result = Solve(Options(PoseInitType::kGpsRotationAveraging, true), &scene);
  const MapperReport& report = result.report;
  EXPECT_EQ(report.num_components, 1u);
  EXPECT_GE(report.num_clusters, 3u);  // 160 images, at most 60 per cluster
  ASSERT_EQ(result.models.size(), 1u);
  EXPECT_EQ(report.NumRegisteredImages(), 160u);
  for (const ImageOutcome& image : report.images) {
    EXPECT_TRUE(image.registered) << image.name << ": " << image.reason;
    EXPECT_EQ(image.model, 0);
    // GPS initialisation judges no observation.
    EXPECT_TRUE(image.rejected_point2D_idxs.empty()) << image.name;
  }
  EXPECT_GT(report.timings.ba_s, 0.0);
  EXPECT_GE(report.adjustments.size(), 2u);  // a coarse round and the global BA at least
  ExpectAccurate(InReferenceFrame(result.models.front(), scene), {0.45, 0.1, 0.1});
}

// A network whose rotations the pairs contradict on most of a cluster is
// not trusted there: the cluster starts from gps_rotavg's initialisation
// (the same model as gps_rotavg), and the report counts every rotation
// replaced.
TEST_F(MapperIntegration, ClustersWhosePredictionThePairsContradictStartClassically) {
  if (!fs::exists(DefaultWeightsPath())) {
    GTEST_SKIP() << "no shipped weights at " << DefaultWeightsPath();
  }
  WeightsFile weights = ReadWeightsFile(DefaultWeightsPath());
  std::mt19937 random(3);
  std::normal_distribution<float> value(0.0f, 1.0f);
  for (const char* name : {"rot2.weight", "rot2.bias"}) {  // the rotation read-out, scrambled
    for (float& v : weights.tensors.at(name).values) v = value(random);
  }
  const std::string scrambled = *temp_ / "scrambled_rotations.weights";
  WriteWeightsFile(weights, scrambled);
  MapperOptions options = Options(PoseInitType::kNetwork, true);
  options.pose_init.weights_path = scrambled;
  test::LogCapture capture;
  const MapperResult network = Solve(options);
  const std::string log = capture.Stop();
  const MapperResult classical = Solve(Options(PoseInitType::kGpsRotationAveraging, true));
  ASSERT_GE(network.report.clusters.size(), 3u);
  for (const ClusterOutcome& cluster : network.report.clusters) {
    EXPECT_EQ(cluster.replaced_rotations.size(), cluster.images.size());
    EXPECT_EQ(cluster.num_rejected_observations, 0u);
  }
  EXPECT_NE(log.find("the cluster starts from GPS centres and averaged pair rotations"),
            std::string::npos)
      << log;
  ASSERT_EQ(network.report.models.size(), 1u);
  ASSERT_EQ(classical.report.models.size(), 1u);
  // The same model, up to the last digits a loaded machine's thread schedule
  // can change (docs/benchmarks.md): measured equal points, error within 1e-11 px.
  const ModelFigures& ours = network.report.models[0];
  const ModelFigures& theirs = classical.report.models[0];
  EXPECT_EQ(ours.num_images, theirs.num_images);
  EXPECT_NEAR(static_cast<double>(ours.num_points), static_cast<double>(theirs.num_points),
              0.002 * theirs.num_points);
  EXPECT_NEAR(ours.mean_reprojection_error_px, theirs.mean_reprojection_error_px, 1e-4);

  // Trusted whatever the pairs say (>= 1), the scrambled prediction starts
  // the BA (the guard swaps in pair rotations image by image, in its frame)
  // and, without the classical restart, loses images (measured: no model).
  options.pose_init.max_replaced_rotation_fraction = 1.0;
  options.skip_classical_restart = true;
  std::string outcome;
  bool as_good = false;
  try {
    const MapperResult trusted = Solve(options);
    const ModelFigures& figures = trusted.report.models.at(0);
    outcome = std::to_string(figures.num_images) + " registered, " +
              std::to_string(figures.mean_reprojection_error_px) + " px";
    as_good = figures.num_images == 160 &&
              figures.mean_reprojection_error_px <
                  classical.report.models[0].mean_reprojection_error_px + 0.01;
  } catch (const Error& error) {
    outcome = error.what();
  }
  std::printf("[ figures  ] trusted scrambled rotations: %s\n", outcome.c_str());
  EXPECT_FALSE(as_good) << "the scrambled start did as well: the test shows nothing";

  // With the restart (the default), the lost images send the run back to
  // the classical start, whose model is kept and said to be.
  options.skip_classical_restart = false;
  test::LogCapture restart_capture;
  const MapperResult restarted = Solve(options);
  const std::string restart_log = restart_capture.Stop();
  EXPECT_TRUE(restarted.report.restarted_classically);
  EXPECT_TRUE(restarted.report.kept_classical);
  EXPECT_NE(restart_log.find("kept the classical start's run"), std::string::npos) << restart_log;
  ASSERT_EQ(restarted.report.models.size(), 1u);
  EXPECT_EQ(restarted.report.models[0].num_images, theirs.num_images);
  EXPECT_NEAR(restarted.report.models[0].mean_reprojection_error_px,
              theirs.mean_reprojection_error_px, 1e-4);
  // A run that lost nothing is not made again.
  EXPECT_FALSE(network.report.restarted_classically);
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
  const test::CommandResult run =
      test::RunCommand("LD_DEBUG=files LD_DEBUG_OUTPUT=" + log + " " + test::DeepaatBinary() +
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
  ASSERT_NE(opened.find("file=libGeographicLib"), std::string::npos)
      << "no loader log at " << log << ".*";
  EXPECT_EQ(opened.find("libtorch"), std::string::npos);
  EXPECT_EQ(opened.find("libdeepaat_torch"), std::string::npos);
}

TEST_F(MapperIntegration, NetworkWithColmapDefaultsStaysBelowGpsNoise) {
  if (!fs::exists(DefaultWeightsPath())) {
    GTEST_SKIP() << "no shipped weights at " << DefaultWeightsPath();
  }
  // COLMAP's defaults (principal point fixed): limited by the simulated
  // principal-point offset, still far below the GPS noise.
  Scene scene;
  const MapperResult result = Solve(Options(PoseInitType::kNetwork, false), &scene);
  ASSERT_EQ(result.models.size(), 1u);
  ExpectAccurate(InReferenceFrame(result.models.front(), scene), {0.6, 1.0, 0.2});
  // The network judged the observations, cluster by cluster; the report
  // holds its rejections per image and per cluster alike.
  size_t per_image = 0, per_cluster = 0, scored = 0;
  for (const ImageOutcome& image : result.report.images) {
    per_image += image.rejected_point2D_idxs.size();
  }
  for (const ClusterOutcome& cluster : result.report.clusters) {
    per_cluster += cluster.num_rejected_observations;
    scored += cluster.num_scored_observations;
  }
  EXPECT_GT(per_image, 0u);
  EXPECT_EQ(per_image, per_cluster);
  EXPECT_LT(per_cluster, scored);
}

TEST_F(MapperIntegration, ImagesFailingTheChecksAreReportedWithTheLoggedReason) {
  // A strict observation count leaves the weakest images out: each is
  // named in the log, and the report gives the same reason.
  MapperOptions options = Options(PoseInitType::kGpsRotationAveraging, false);
  options.checks.min_num_observations = 250;
  test::LogCapture capture;
  Scene scene;
  const MapperResult result = Solve(options, &scene);
  const std::string log = capture.Stop();
  const std::map<std::string, std::string> logged = UnregisteredInLog(log);
  std::map<std::string, std::string> reported;
  for (const ImageOutcome& image : result.report.images) {
    if (!image.registered) reported[image.name] = image.reason;
    EXPECT_EQ(image.registered, image.reason.empty()) << image.name;
  }
  EXPECT_GT(reported.size(), 0u) << "no image failed: the test checks nothing";
  EXPECT_LT(reported.size(), 80u);
  EXPECT_EQ(reported, logged);
  for (const auto& [name, reason] : reported) {
    EXPECT_NE(reason.find("observations < 250"), std::string::npos) << name << ": " << reason;
  }
}

TEST_F(MapperIntegration, PredictGivesUnadjustedModel) {
  if (!fs::exists(DefaultWeightsPath())) {
    GTEST_SKIP() << "no shipped weights at " << DefaultWeightsPath();
  }
  MapperOptions options = Options(PoseInitType::kNetwork, false);
  options.mode = MapperMode::kPredict;
  options.pose_init.skip_rotation_guard = true;  // as `deepaat predict`
  const MapperResult result = Solve(options);
  EXPECT_TRUE(result.report.adjustments.empty());
  EXPECT_EQ(result.report.timings.ba_s, 0.0);
  ASSERT_FALSE(result.models.empty());
  EXPECT_GT(result.models.front().images.size(), 100u);
  EXPECT_GT(result.models.front().points3D.size(), 1000u);
}

TEST_F(MapperIntegration, CommandWritesModelsAndReport) {
  if (!fs::exists(DefaultWeightsPath())) {
    GTEST_SKIP() << "no shipped weights at " << DefaultWeightsPath();
  }
  // The default pipeline (network + rotation guard), principal point
  // refined as above, as users run it.
  const std::string db_before = test::ReadFileBytes(survey_ + "/database.db");
  const std::string out = *temp_ / "out_network";
  const std::string report_path = *temp_ / "report.json";
  const test::CommandResult run =
      Map(out, "--Mapper.ba_refine_principal_point 1 --report_path " + report_path);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("DeepAAT network"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("cluster 3/"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("Registered images: 160 / 160"), std::string::npos);
  EXPECT_TRUE(fs::exists(out + "/0/cameras.bin"));
  EXPECT_TRUE(fs::exists(out + "/0/origin.txt"));
  EXPECT_FALSE(fs::exists(out + "/1"));
  for (const auto& entry : fs::directory_iterator(out)) {  // no staging folder left
    EXPECT_EQ(entry.path().filename(), "0");
  }
  ExpectAccurate(test::ReadModelInFrameOf(out + "/0", survey_ + "/reference"), {0.45, 0.1, 0.1});
  ExpectColmapReadsAndKeeps(out + "/0");
  EXPECT_EQ(test::ReadFileBytes(survey_ + "/database.db"), db_before)
      << "the input database changed";

  // The report: every documented key (docs/formats.md), figures as logged.
  const nlohmann::json report = nlohmann::json::parse(test::ReadFileBytes(report_path));
  for (const char* key : {"format", "version", "summary", "timings", "models", "images", "clusters",
                          "gps_outliers", "bundle_adjustments"}) {
    EXPECT_TRUE(report.contains(key)) << key;
  }
  EXPECT_EQ(report["format"], "deepaat_mapper_report");
  EXPECT_EQ(report["summary"]["num_registered_images"], 160);
  EXPECT_EQ(report["summary"]["num_images"], 160);
  for (const char* key :
       {"read_s", "clustering_s", "pose_init_s", "triangulation_s", "bundle_adjustment_s",
        "image_checks_s", "point_colors_s", "write_s", "total_s"}) {
    EXPECT_TRUE(report["timings"].contains(key)) << key;
  }
  ASSERT_EQ(report["models"].size(), 1u);
  EXPECT_EQ(report["models"][0]["path"], out + "/0");
  const std::string points_line =
      "Points: " + std::to_string(report["summary"]["num_points"].get<size_t>()) + "\n";
  EXPECT_NE(run.output.find(points_line), std::string::npos) << points_line;
  ASSERT_EQ(report["images"].size(), 160u);
  for (const auto& image : report["images"]) {
    for (const char* key :
         {"name", "image_id", "registered", "model", "reason", "rejected_point2D_idxs"}) {
      EXPECT_TRUE(image.contains(key)) << key;
    }
  }
  EXPECT_EQ(UnregisteredInLog(run.output).size(), 0u);
  EXPECT_GE(report["clusters"].size(), 3u);
  for (const auto& cluster : report["clusters"]) {
    EXPECT_TRUE(cluster.contains("replaced_rotations"));
    EXPECT_GT(cluster["num_scored_observations"].get<size_t>(), 0u);
  }
  EXPECT_TRUE(report["gps_outliers"].is_array());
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
