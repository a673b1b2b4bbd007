// The files COLMAP 4.1.1 itself wrote (../shared/data/colmap4_brighton_beach,
// skipped without it): its database read and mapped, its model read, its
// rigs.bin and frames.bin reproduced byte for byte by our writer.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>

#include "colmap_ext/database.h"
#include "colmap_ext/model_io.h"
#include "mapper/scene/enu_frame.h"
#include "tests/colmap_ext/colmap_ext_test_util.h"

namespace deepaat {
namespace {

namespace fs = std::filesystem;
using test::CommandResult;
using test::ReadFileBytes;
using test::RunCommand;
using test::TempDir;

std::map<std::string, PositionPrior> PriorsByName(const std::string& database_path) {
  std::map<std::string, PositionPrior> priors;
  for (const DatabaseImage& image : Database(database_path).ReadAllImages()) {
    if (image.position_prior) priors[image.name] = *image.position_prior;
  }
  return priors;
}

TEST(Colmap4Fixture, DatabaseGpsEqualsTheColmap38Database) {
  DEEPAAT_REQUIRE_SHARED_DATA_SET(colmap4, "colmap4_brighton_beach");
  DEEPAAT_REQUIRE_SHARED_DATA_SET(colmap38, "brighton_beach");
  const Database database(colmap4 + "/database.db");
  EXPECT_EQ(database.layout(), DatabaseLayout::kColmap40);
  const std::vector<DatabaseRig> rigs = database.ReadAllRigs();
  ASSERT_EQ(rigs.size(), 1u);
  EXPECT_EQ(rigs[0].camera_ids.size(), 1u);
  const std::map<std::string, PositionPrior> ours = PriorsByName(colmap4 + "/database.db");
  const std::map<std::string, PositionPrior> theirs = PriorsByName(colmap38 + "/database.db");
  ASSERT_EQ(ours.size(), 18u);
  ASSERT_EQ(theirs.size(), 18u);
  double max_degrees = 0.0, max_metres = 0.0;
  for (const auto& [name, prior] : ours) {
    ASSERT_TRUE(theirs.count(name)) << name;
    const Eigen::Vector3d difference = prior.position - theirs.at(name).position;
    max_degrees = std::max({max_degrees, std::abs(difference.x()), std::abs(difference.y())});
    max_metres = std::max(max_metres, std::abs(difference.z()));
    EXPECT_EQ(prior.coordinate_system, PriorCoordinateSystem::kWGS84);
    EXPECT_FALSE(prior.HasCovariance());  // EXIF has none: NaN
  }
  std::printf("[ figures  ] 4.1.1 vs 3.8 GPS: max %.3g deg, %.3g m\n", max_degrees, max_metres);
  EXPECT_LE(max_degrees, 2e-6);
  EXPECT_LE(max_metres, 1e-4);
}

TEST(Colmap4Fixture, MapsEveryImageAndLeavesTheDatabaseAsItWas) {
  DEEPAAT_REQUIRE_SHARED_DATA_SET(colmap4, "colmap4_brighton_beach");
  const std::string database_path = colmap4 + "/database.db";
  const std::string before = ReadFileBytes(database_path);
  TempDir dir;
  const std::string out = dir / "out";
  fs::create_directories(out);
  const CommandResult run = RunCommand(
      test::DeepaatBinary() + " mapper --database_path " + database_path + " --image_path " +
      test::SharedDataDir() + "/brighton_beach/images --output_path " + out +
      " --DeepAAT.pose_init gps_rotavg --DeepAAT.write_rigs_and_frames 1");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_EQ(ReadFileBytes(database_path), before);
  const SparseModel model = ReadModel(out + "/0");
  EXPECT_EQ(model.images.size(), 18u);
  std::printf("[ figures  ] 4.1.1 database: %zu images, %zu points, %.3f px\n", model.images.size(),
              model.points3D.size(), model.MeanReprojectionError());
  // The database's frames and rig, as COLMAP 4 would pair them with it.
  EXPECT_TRUE(model.rigs_and_frames);
  std::map<uint32_t, uint32_t> frame_of;
  for (const DatabaseImage& image : Database(database_path).ReadAllImages()) {
    frame_of[image.image_id] = image.frame_id;
  }
  for (const ModelImage& image : model.images) {
    EXPECT_EQ(image.frame_id, frame_of.at(image.image_id));
    EXPECT_EQ(image.rig_id, 1u);
  }
  // Its own reference model, rigs and frames included, is read by evaluate.
  const CommandResult evaluate =
      RunCommand(test::DeepaatBinary() + " evaluate --model_path " + out + "/0 --reference_path " +
                 colmap4 + "/reference --json");
  ASSERT_EQ(evaluate.exit_code, 0) << evaluate.output;
  EXPECT_NE(evaluate.output.find("\"common_images\": 18"), std::string::npos) << evaluate.output;
}

TEST(Colmap4Fixture, RigsAndFramesWriterReproducesColmapsFiles) {
  DEEPAAT_REQUIRE_SHARED_DATA_SET(colmap4, "colmap4_brighton_beach");
  const std::string reference = colmap4 + "/reference";
  TempDir dir;
  // From the 3.x part of the model alone (COLMAP 4's defaults) ...
  fs::create_directories(dir / "three");
  for (const char* name : {"cameras.bin", "images.bin", "points3D.bin"}) {
    fs::copy_file(reference + "/" + name, dir / (std::string("three/") + name));
  }
  SparseModel model = ReadModel(dir / "three");
  EXPECT_FALSE(model.rigs_and_frames);
  model.rigs_and_frames = true;
  fs::create_directories(dir / "derived");
  WriteModel(model, dir / "derived", ModelFormat::kBinary);
  // ... and from the whole model, its rigs and frames read.
  const SparseModel whole = ReadModel(reference);
  EXPECT_TRUE(whole.rigs_and_frames);
  fs::create_directories(dir / "whole");
  WriteModel(whole, dir / "whole", ModelFormat::kBinary);
  for (const char* name : {"rigs.bin", "frames.bin"}) {
    const std::string expected = ReadFileBytes(reference + "/" + name);
    ASSERT_FALSE(expected.empty()) << name;
    EXPECT_EQ(ReadFileBytes(dir / (std::string("derived/") + name)), expected) << name;
    EXPECT_EQ(ReadFileBytes(dir / (std::string("whole/") + name)), expected) << name;
  }
  for (const char* name : {"cameras.bin", "images.bin", "points3D.bin"}) {
    EXPECT_EQ(ReadFileBytes(dir / (std::string("whole/") + name)),
              ReadFileBytes(reference + "/" + name))
        << name;
  }
  // bundle_adjuster reads the whole model and keeps its rigs and frames.
  fs::create_directories(dir / "adjusted");
  const CommandResult adjust = RunCommand(test::DeepaatBinary() + " bundle_adjuster --input_path " +
                                          reference + " --output_path " + dir / "adjusted");
  ASSERT_EQ(adjust.exit_code, 0) << adjust.output;
  const SparseModel adjusted = ReadModel(dir / "adjusted");
  EXPECT_TRUE(adjusted.rigs_and_frames);
  EXPECT_EQ(adjusted.images.size(), 18u);
}

}  // namespace
}  // namespace deepaat
