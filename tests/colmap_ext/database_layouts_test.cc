// The five database layouts of COLMAP 3.8 to 4.1 (layout_converter.h turns
// the database the real `colmap` 3.8 makes from the bundled sample into
// each): the same scene and model from each, descriptor types and
// malformed rig / frame / prior tables, each a one-line error that leaves
// the file as it was. The 4.x cases that need a block that maps well
// (Cartesian priors, covariances, a two-camera rig) convert the shared
// brighton_beach database, which COLMAP 3.8 made from the full-size photos
// (skipped without ../shared).
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <iterator>
#include <optional>
#include <sstream>

#include "colmap_ext/database.h"
#include "colmap_ext/model_io.h"
#include "mapper/scene/enu_frame.h"
#include "mapper/scene/scene_loader.h"
#include "tests/colmap_ext/colmap_ext_test_util.h"
#include "tests/colmap_ext/layout_converter.h"

namespace deepaat {
namespace {

namespace fs = std::filesystem;
using test::CommandResult;
using test::ConvertDatabaseLayout;
using test::ExecSql;
using test::LayoutOptions;
using test::ReadFileBytes;
using test::RunCommand;
using test::TempDir;

const DatabaseLayout kLayouts[] = {DatabaseLayout::kColmap38, DatabaseLayout::kColmap310,
                                   DatabaseLayout::kColmap311, DatabaseLayout::kColmap312,
                                   DatabaseLayout::kColmap40};

// The sample database in `layout`, at DIR/NAME.
std::string Converted(const TempDir& dir, DatabaseLayout layout, const LayoutOptions& options = {},
                      const std::string& name = "database.db") {
  const test::ColmapSample& sample = test::GetColmapSample();
  EXPECT_TRUE(sample.ok) << sample.log;
  const std::string path = dir / name;
  ConvertDatabaseLayout(sample.database_path, path, layout, options);
  return path;
}

// The shared brighton_beach database (COLMAP 3.8, 18 images) in `layout`.
std::string ConvertedShared(const std::string& shared_dir, const TempDir& dir,
                            DatabaseLayout layout, const LayoutOptions& options,
                            const std::string& name) {
  const std::string path = dir / name;
  ConvertDatabaseLayout(shared_dir + "/database.db", path, layout, options);
  return path;
}

Scene Load(const std::string& path) {
  const Database database(path);
  SceneLoaderOptions options;
  return LoadScene(database, options);
}

// `deepaat mapper` into DIR/out_NAME; the run's result.
CommandResult Map(const TempDir& dir, const std::string& database, const std::string& name,
                  const std::string& extra = "") {
  const std::string out = dir / ("out_" + name);
  fs::create_directories(out);
  return RunCommand(test::DeepaatBinary() + " mapper --database_path " + database +
                    " --output_path " + out + " --DeepAAT.pose_init gps_rotavg " + extra);
}

// Exactly one line of the output is an error, and it names `what`.
void ExpectOneLineError(const CommandResult& result, const std::string& what) {
  EXPECT_NE(result.exit_code, 0) << result.output;
  std::istringstream lines(result.output);
  std::string line, error;
  size_t num_errors = 0;
  while (std::getline(lines, line)) {
    if (line.rfind("error: ", 0) == 0) {
      ++num_errors;
      error = line;
    }
  }
  EXPECT_EQ(num_errors, 1u) << result.output;
  EXPECT_NE(error.find(what), std::string::npos) << "'" << what << "' not in: " << result.output;
}

TEST(DatabaseLayouts, EachLayoutIsDetectedAndGivesTheSameScene) {
  TempDir dir;
  const std::string reference_path = Converted(dir, DatabaseLayout::kColmap38, {}, "38.db");
  const Scene reference = Load(reference_path);
  ASSERT_GE(reference.images.size(), 4u);
  ASSERT_FALSE(reference.tracks.empty());
  for (const DatabaseLayout layout : kLayouts) {
    SCOPED_TRACE(DatabaseLayoutName(layout));
    const std::string path =
        Converted(dir, layout, {}, "layout" + std::to_string(static_cast<int>(layout)) + ".db");
    const std::string before = ReadFileBytes(path);
    EXPECT_EQ(Database(path).layout(), layout);
    const Scene scene = Load(path);
    EXPECT_EQ(ReadFileBytes(path), before);
    ASSERT_EQ(scene.images.size(), reference.images.size());
    EXPECT_EQ(scene.enu_frame.origin_wgs84(), reference.enu_frame.origin_wgs84());
    for (size_t i = 0; i < scene.images.size(); ++i) {
      EXPECT_EQ(scene.images[i].name, reference.images[i].name);
      EXPECT_EQ(scene.images[i].camera_id, reference.images[i].camera_id);
      EXPECT_TRUE(scene.images[i].has_gps);
      EXPECT_EQ(scene.images[i].gps_enu, reference.images[i].gps_enu);  // same doubles
      EXPECT_FALSE(scene.images[i].has_gps_covariance);                 // NaN, as EXIF
      EXPECT_EQ(scene.images[i].keypoints, reference.images[i].keypoints);
      // >= 3.12: the frame of each image is its own (frame id = image id).
      EXPECT_EQ(scene.images[i].frame_id,
                layout >= DatabaseLayout::kColmap312 ? scene.images[i].image_id : 0u);
    }
    ASSERT_EQ(scene.image_pairs.size(), reference.image_pairs.size());
    for (size_t p = 0; p < scene.image_pairs.size(); ++p) {
      EXPECT_EQ(scene.image_pairs[p].image_index1, reference.image_pairs[p].image_index1);
      EXPECT_EQ(scene.image_pairs[p].image_index2, reference.image_pairs[p].image_index2);
      EXPECT_EQ(scene.image_pairs[p].num_inliers, reference.image_pairs[p].num_inliers);
    }
    ASSERT_EQ(scene.tracks.size(), reference.tracks.size());
    EXPECT_EQ(scene.NumObservations(), reference.NumObservations());
    EXPECT_EQ(scene.descriptors, reference.descriptors);
  }
}

// Mean distance (m) of the model's camera centres from their priors, both
// in the model's frame; `to_model` maps a prior's database position there.
double MeanDistanceFromPriors(
    const std::string& model_dir, const std::string& database_path,
    const std::function<Eigen::Vector3d(const Eigen::Vector3d&)>& to_model) {
  const SparseModel model = ReadModel(model_dir);
  const std::vector<DatabaseImage> images = Database(database_path).ReadAllImages();
  double sum = 0.0;
  size_t count = 0;
  for (const DatabaseImage& image : images) {
    const ModelImage* posed = model.FindImage(image.image_id);
    if (posed == nullptr || !image.position_prior) continue;
    sum += (posed->ProjectionCenter() - to_model(image.position_prior->position)).norm();
    ++count;
  }
  EXPECT_EQ(count, images.size());
  return count == 0 ? 0.0 : sum / count;
}

// Every layout of the bundled sample's database maps to the same model.
TEST(DatabaseLayouts, EachLayoutGivesTheSameModel) {
  TempDir dir;
  std::optional<SparseModel> reference;
  for (const DatabaseLayout layout : kLayouts) {
    SCOPED_TRACE(DatabaseLayoutName(layout));
    const std::string name = "layout" + std::to_string(static_cast<int>(layout));
    const std::string path = Converted(dir, layout, {}, name + ".db");
    const std::string before = ReadFileBytes(path);
    const CommandResult run = Map(dir, path, name);
    EXPECT_EQ(ReadFileBytes(path), before);
    ASSERT_EQ(run.exit_code, 0) << run.output;
    const SparseModel model = ReadModel(dir / ("out_" + name + "/0"));
    if (!reference) {
      reference = model;
      std::printf("[ figures  ] %zu images, %zu points, %.4f px in every layout\n",
                  model.images.size(), model.points3D.size(), model.MeanReprojectionError());
      EXPECT_GE(model.images.size(), 2u);
      continue;
    }
    EXPECT_EQ(model.images.size(), reference->images.size());
    for (const ModelImage& image : reference->images)
      EXPECT_NE(model.FindImage(image.image_id), nullptr);
    EXPECT_EQ(model.points3D.size(), reference->points3D.size());
    EXPECT_NEAR(model.MeanReprojectionError(), reference->MeanReprojectionError(), 0.001);
  }
}

// CARTESIAN priors: the model stays in their frame (here ENU shifted by
// kilometres, so a WGS84 reading would be far off), origin.txt says so,
// ECEF output is an error before any work.
TEST(DatabaseLayouts, CartesianPriorsKeepTheirFrame) {
  DEEPAAT_REQUIRE_SHARED_DATA_SET(shared, "brighton_beach");
  TempDir dir;
  const EnuFrame enu =
      Load(ConvertedShared(shared, dir, DatabaseLayout::kColmap38, {}, "38.db")).enu_frame;
  const Eigen::Vector3d offset(1000.0, 2000.0, 50.0);
  LayoutOptions options;
  options.coordinate_system = 1;
  options.position_transform = [&](const Eigen::Vector3d& lla) {
    return Eigen::Vector3d(enu.Wgs84ToEnu(lla) + offset);
  };
  const std::string path =
      ConvertedShared(shared, dir, DatabaseLayout::kColmap40, options, "cartesian.db");
  const Scene scene = Load(path);
  EXPECT_TRUE(scene.enu_frame.is_cartesian());
  const CommandResult run = Map(dir, path, "cartesian");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const std::string model_dir = dir / "out_cartesian/0";
  EXPECT_EQ(ReadFileBytes(model_dir + "/origin.txt").rfind("CARTESIAN", 0), 0u);
  EXPECT_TRUE(EnuFrame::Read(model_dir + "/origin.txt").is_cartesian());
  const double distance =
      MeanDistanceFromPriors(model_dir, path, [](const Eigen::Vector3d& p) { return p; });
  std::printf("[ figures  ] Cartesian priors: centres %.3f m from them\n", distance);
  EXPECT_LT(distance, 5.0);

  const CommandResult ecef = Map(dir, path, "ecef", "--DeepAAT.output_frame ECEF");
  ExpectOneLineError(ecef, "CARTESIAN");
  EXPECT_FALSE(fs::exists(dir / "out_ecef/0"));
}

// A 5 cm position_covariance on every image holds the centres to their
// priors tighter than the 3 m default sigma; NaN and non-positive-
// definite covariances fall back to the sigma, counted in a warning.
TEST(DatabaseLayouts, PositionCovariancesWeighTheGpsPriors) {
  DEEPAAT_REQUIRE_SHARED_DATA_SET(shared, "brighton_beach");
  TempDir dir;
  LayoutOptions tight;
  tight.covariance = Eigen::Matrix3d::Identity() * 0.05 * 0.05;
  const std::string loose_path =
      ConvertedShared(shared, dir, DatabaseLayout::kColmap40, {}, "loose.db");
  const std::string tight_path =
      ConvertedShared(shared, dir, DatabaseLayout::kColmap40, tight, "tight.db");
  const CommandResult loose_run = Map(dir, loose_path, "loose");
  const CommandResult tight_run = Map(dir, tight_path, "tight");
  ASSERT_EQ(loose_run.exit_code, 0) << loose_run.output;
  ASSERT_EQ(tight_run.exit_code, 0) << tight_run.output;
  EXPECT_NE(tight_run.output.find("GPS priors: 18 weighted by their position_covariance; 0 "
                                  "without one (NaN) and 0 not positive definite"),
            std::string::npos)
      << tight_run.output;
  const auto in_model = [&](const std::string& model_dir) {
    const EnuFrame frame = EnuFrame::Read(model_dir + "/origin.txt");
    return [frame](const Eigen::Vector3d& lla) { return frame.Wgs84ToEnu(lla); };
  };
  const double loose =
      MeanDistanceFromPriors(dir / "out_loose/0", loose_path, in_model(dir / "out_loose/0"));
  const double tight_distance =
      MeanDistanceFromPriors(dir / "out_tight/0", tight_path, in_model(dir / "out_tight/0"));
  std::printf(
      "[ figures  ] centres from their priors: %.4f m with sigma 3 m, %.4f m with a "
      "0.05 m covariance\n",
      loose, tight_distance);
  // EXIF GPS is noisier than 5 cm: the reprojection terms keep the block
  // from meeting every prior, but the covariance pulls it measurably closer
  // (measured 0.37 -> 0.21 m).
  EXPECT_LT(tight_distance, 0.7 * loose);

  // One NaN and one indefinite covariance among the 5 cm ones.
  const std::string mixed_path =
      ConvertedShared(shared, dir, DatabaseLayout::kColmap40, tight, "mixed.db");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Eigen::Matrix3d nan_covariance = Eigen::Matrix3d::Constant(nan);
  const Eigen::Matrix3d indefinite = Eigen::Vector3d(1.0, -1.0, 1.0).asDiagonal();
  ExecSql(mixed_path,
          "UPDATE pose_priors SET position_covariance = " +
              test::layout_internal::Blob(nan_covariance.data(), 9) +
              " WHERE pose_prior_id = 1; UPDATE pose_priors SET position_covariance = " +
              test::layout_internal::Blob(indefinite.data(), 9) + " WHERE pose_prior_id = 2;");
  test::LogCapture capture;
  const Scene mixed = Load(mixed_path);
  const std::string log = capture.Stop();
  const size_t warning = log.find(
      "GPS priors: 16 weighted by their position_covariance; 1 "
      "without one (NaN) and 1 not positive definite use "
      "--DeepAAT.gps_prior_sigma_m");
  ASSERT_NE(warning, std::string::npos) << log;
  const size_t line_start = log.rfind('\n', warning);
  EXPECT_EQ(log[line_start == std::string::npos ? 0 : line_start + 1], 'W')
      << "logged as a warning: " << log;
  size_t num_weighted = 0;
  for (const SceneImage& image : mixed.images) num_weighted += image.has_gps_covariance;
  EXPECT_EQ(num_weighted, 16u);
}

TEST(DatabaseLayouts, DescriptorTypes) {
  TempDir dir;
  LayoutOptions undefined;
  undefined.descriptor_type = -1;  // what older writers leave: 128 uint8 columns are SIFT
  EXPECT_NO_THROW(test::ReadWholeDatabase(
      Converted(dir, DatabaseLayout::kColmap40, undefined, "undefined.db")));
  for (const auto& [type, name] : {std::pair<int, std::string>(1, "ALIKED_N16ROT"),
                                   std::pair<int, std::string>(2, "ALIKED_N32"),
                                   std::pair<int, std::string>(7, "unknown type 7")}) {
    LayoutOptions options;
    options.descriptor_type = type;
    const std::string path =
        Converted(dir, DatabaseLayout::kColmap40, options, std::to_string(type) + ".db");
    const std::string before = ReadFileBytes(path);
    ExpectOneLineError(Map(dir, path, std::to_string(type)), name + " descriptors");
    EXPECT_EQ(ReadFileBytes(path), before);
  }
}

// Each camera of a two-camera rig is mapped on its own, the rig noted.
TEST(DatabaseLayouts, TwoCameraRigMapsEachCameraOnItsOwn) {
  DEEPAAT_REQUIRE_SHARED_DATA_SET(shared, "brighton_beach");
  TempDir dir;
  LayoutOptions options;
  options.two_camera_rig = true;
  const std::string path =
      ConvertedShared(shared, dir, DatabaseLayout::kColmap40, options, "rig.db");
  const std::vector<DatabaseRig> rigs = Database(path).ReadAllRigs();
  ASSERT_FALSE(rigs.empty());
  EXPECT_EQ(rigs.front().camera_ids.size(), 2u);
  const CommandResult run = Map(dir, path, "rig", "--DeepAAT.write_rigs_and_frames 1");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("Rig " + std::to_string(rigs.front().rig_id) + " has 2 cameras"),
            std::string::npos)
      << run.output;
  const SparseModel model = ReadModel(dir / "out_rig/0");
  EXPECT_EQ(model.images.size(), 18u);
  EXPECT_EQ(model.cameras.size(), 2u);
  // Written as one-camera rigs and one-image frames (COLMAP 4's defaults).
  EXPECT_TRUE(model.rigs_and_frames);
  for (const ModelImage& image : model.images) {
    EXPECT_EQ(image.frame_id, image.image_id);
    EXPECT_EQ(image.rig_id, image.camera_id);
  }
}

struct MalformedCase {
  DatabaseLayout layout;
  const char* sql;
  const char* error;
};

// Each a one-line error from database_info and the mapper, the file unchanged.
TEST(DatabaseLayouts, MalformedTablesAreOneLineErrors) {
  const MalformedCase cases[] = {
      {DatabaseLayout::kColmap40, "DELETE FROM frame_data WHERE data_id = 2",
       "has no frame_data row"},
      {DatabaseLayout::kColmap312, "DELETE FROM frame_data WHERE data_id = 2",
       "has no frame_data row"},
      {DatabaseLayout::kColmap40,
       "UPDATE pose_priors SET corr_data_id = 999 WHERE pose_prior_id = 1",
       "corr_data_id 999 of camera"},
      {DatabaseLayout::kColmap310, "UPDATE pose_priors SET image_id = 999 WHERE image_id = 1",
       "image (data) id 999, which is not in images"},
      {DatabaseLayout::kColmap40,
       "UPDATE pose_priors SET position = X'0000' WHERE pose_prior_id = 1",
       "position blob has 2 bytes, expected 24"},
      {DatabaseLayout::kColmap311, "UPDATE pose_priors SET position_covariance = zeroblob(16)",
       "position_covariance blob has 16 bytes, expected 72"},
      {DatabaseLayout::kColmap40, "UPDATE pose_priors SET coordinate_system = 7",
       "unknown coordinate_system 7"},
      {DatabaseLayout::kColmap40, "UPDATE pose_priors SET corr_sensor_type = 5",
       "unknown sensor type 5"},
      {DatabaseLayout::kColmap40, "UPDATE frame_data SET sensor_type = 3 WHERE data_id = 1",
       "unknown sensor type 3"},
      {DatabaseLayout::kColmap40, "UPDATE frames SET rig_id = 99 WHERE frame_id = 1",
       "rig 99 is not in table rigs"},
      {DatabaseLayout::kColmap40, "UPDATE frame_data SET frame_id = 99 WHERE data_id = 1",
       "no such frame in frames"},
      {DatabaseLayout::kColmap40, "INSERT INTO rig_sensors VALUES (99, 1, 0, NULL)",
       "no such rig in table rigs"},
      {DatabaseLayout::kColmap312, "UPDATE rigs SET ref_sensor_id = 99 WHERE rig_id = 1",
       "camera 99 is not in the cameras table"},
      {DatabaseLayout::kColmap40, "INSERT INTO frame_data VALUES (1, 999, 1, 0)",
       "names image (data) id 999 of camera 1, which is not in images"},
      {DatabaseLayout::kColmap40, "DROP TABLE frames", "incomplete rig tables"},
  };
  TempDir dir;
  for (size_t i = 0; i < std::size(cases); ++i) {
    const MalformedCase& c = cases[i];
    SCOPED_TRACE(DatabaseLayoutName(c.layout) + ": " + c.sql);
    const std::string path = Converted(dir, c.layout, {}, "bad" + std::to_string(i) + ".db");
    ExecSql(path, c.sql);
    const std::string before = ReadFileBytes(path);
    ExpectOneLineError(RunCommand(test::DeepaatBinary() + " database_info --database_path " + path),
                       c.error);
    if (i % 4 == 0)
      ExpectOneLineError(Map(dir, path, std::to_string(i)), c.error);  // the same reader
    EXPECT_EQ(ReadFileBytes(path), before);
  }
}

}  // namespace
}  // namespace deepaat
