// `deepaat mapper` / `predict` on bad and degenerate input: one-line errors,
// non-zero exit, nothing written, the input database untouched, no crash.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "tests/pipeline/pipeline_test_util.h"

namespace deepaat {
namespace {

namespace fs = std::filesystem;

class MapperBadInput : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    temp_ = new test::TempDir();
    survey_ = *temp_ / "survey";
    const test::CommandResult sim =
        test::RunCommand(test::DeepaatBinary() + " simulate --output_path " + survey_ +
                         " --num_images 24 --seed 3 --write_plot 0 --Features.num_keypoints 300");
    ASSERT_EQ(sim.exit_code, 0) << sim.output;
  }
  static void TearDownTestSuite() {
    delete temp_;
    temp_ = nullptr;
  }

  // A copy of the survey database changed by an SQL statement.
  std::string ModifiedDatabase(const std::string& name, const std::string& sql) {
    const std::string path = *temp_ / name;
    fs::copy_file(survey_ + "/database.db", path, fs::copy_options::overwrite_existing);
    const test::CommandResult result = test::RunCommand("sqlite3 " + path + " \"" + sql + "\"");
    EXPECT_EQ(result.exit_code, 0) << result.output;
    return path;
  }

  // Runs the mapper on `database`; expects a one-line error containing
  // `expected`, exit 1, an empty OUT and an unchanged database.
  void ExpectError(const std::string& database, const std::string& extra,
                   const std::string& expected, const std::string& command = "mapper") {
    const std::string out = *temp_ / ("out_" + std::to_string(counter_++));
    fs::create_directories(out);
    const std::string before = test::ReadFileBytes(database);
    const test::CommandResult run =
        test::RunCommand(test::DeepaatBinary() + " " + command + " --database_path " + database +
                         " --output_path " + out + " " + extra);
    EXPECT_EQ(run.exit_code, 1) << run.output;
    const size_t at = run.output.find("error: ");
    ASSERT_NE(at, std::string::npos) << run.output;
    const std::string message = run.output.substr(at, run.output.find('\n', at) - at);
    EXPECT_NE(message.find(expected), std::string::npos) << message;
    EXPECT_TRUE(fs::is_empty(out)) << "something was written to " << out;
    EXPECT_EQ(test::ReadFileBytes(database), before) << "the input database changed";
  }

  static test::TempDir* temp_;
  static std::string survey_;
  int counter_ = 0;
};

test::TempDir* MapperBadInput::temp_ = nullptr;
std::string MapperBadInput::survey_;

TEST_F(MapperBadInput, MissingOrCorruptDatabase) {
  ExpectError(*temp_ / "absent.db", "--DeepAAT.pose_init gps", "absent.db");
  const std::string corrupt = *temp_ / "corrupt.db";
  std::ofstream(corrupt) << "this is not an SQLite database\n";
  ExpectError(corrupt, "--DeepAAT.pose_init gps", "corrupt.db");
}

TEST_F(MapperBadInput, DatabaseWithoutGps) {
  const std::string db = ModifiedDatabase(
      "no_gps.db", "UPDATE images SET prior_tx = NULL, prior_ty = NULL, prior_tz = NULL;");
  ExpectError(db, "--DeepAAT.pose_init gps_rotavg", "GPS");
}

TEST_F(MapperBadInput, DatabaseWithoutMatches) {
  const std::string db =
      ModifiedDatabase("no_matches.db", "DELETE FROM two_view_geometries; DELETE FROM matches;");
  ExpectError(db, "--DeepAAT.pose_init gps_rotavg", "no verified image pairs");
}

TEST_F(MapperBadInput, MissingWeights) {
  ExpectError(survey_ + "/database.db", "--DeepAAT.weights_path " + (*temp_ / "absent.pt"),
              "absent.pt");
  ExpectError(survey_ + "/database.db", "--DeepAAT.weights_path " + (*temp_ / "absent.pt"),
              "absent.pt", "predict");
  // Not a torch archive.
  const std::string garbage = *temp_ / "garbage.pt";
  std::ofstream(garbage) << "not weights\n";
  ExpectError(survey_ + "/database.db", "--DeepAAT.weights_path " + garbage, "garbage.pt");
}

TEST_F(MapperBadInput, OutputPathMissingOrHoldingAModel) {
  const test::CommandResult missing = test::RunCommand(
      test::DeepaatBinary() + " mapper --database_path " + survey_ + "/database.db --output_path " +
      (*temp_ / "no_such_folder") + " --DeepAAT.pose_init gps");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.output.find("error: --output_path: " + (*temp_ / "no_such_folder") +
                                " does not exist"),
            std::string::npos)
      << missing.output;
  EXPECT_FALSE(fs::exists(*temp_ / "no_such_folder"));

  const std::string out = *temp_ / "has_model";
  fs::create_directories(out + "/0");
  std::ofstream(out + "/0/keep.txt") << "user data\n";
  const test::CommandResult taken =
      test::RunCommand(test::DeepaatBinary() + " mapper --database_path " + survey_ +
                       "/database.db --output_path " + out + " --DeepAAT.pose_init gps");
  EXPECT_EQ(taken.exit_code, 1);
  EXPECT_NE(taken.output.find("already holds a model folder 0"), std::string::npos) << taken.output;
  EXPECT_EQ(test::ReadFileBytes(out + "/0/keep.txt"), "user data\n");
}

TEST_F(MapperBadInput, BadOptionValues) {
  ExpectError(survey_ + "/database.db", "--DeepAAT.pose_init magic", "magic");
  ExpectError(survey_ + "/database.db", "--DeepAAT.pose_init gps --output_type PLY", "PLY");
  ExpectError(survey_ + "/database.db", "--DeepAAT.pose_init gps --DeepAAT.output_frame UTM",
              "UTM");
  ExpectError(survey_ + "/database.db", "--DeepAAT.pose_init gps --DeepAAT.max_cluster_size 1",
              "max_cluster_size");
  ExpectError(survey_ + "/database.db",
              "--DeepAAT.pose_init gps --DeepAAT.ba_trust_region gauss_newton", "gauss_newton");
}

TEST_F(MapperBadInput, OneOrTwoImagesNeverCrash) {
  const Reconstruction truth = ReadReconstruction(survey_ + "/reference");
  const std::string one = *temp_ / "one.txt", two = *temp_ / "two.txt";
  std::ofstream(one) << truth.images[0].name << "\n";
  std::ofstream(two) << truth.images[0].name << "\n" << truth.images[1].name << "\n";
  ExpectError(survey_ + "/database.db", "--DeepAAT.pose_init gps --image_list_path " + one,
              "at least 2");
  // Two overlapping images: a two-view model or a clear error, never a crash.
  const std::string out = *temp_ / "out_two";
  fs::create_directories(out);
  const test::CommandResult run = test::RunCommand(
      test::DeepaatBinary() + " mapper --database_path " + survey_ + "/database.db --output_path " +
      out + " --DeepAAT.pose_init gps_rotavg --image_list_path " + two);
  ASSERT_TRUE(run.exit_code == 0 || run.exit_code == 1) << run.output;
  if (run.exit_code == 0) {
    const Reconstruction model = ReadReconstruction(out + "/0");
    EXPECT_LE(model.images.size(), 2u);
  } else {
    EXPECT_NE(run.output.find("error: "), std::string::npos) << run.output;
    EXPECT_TRUE(fs::is_empty(out));
  }
}

TEST_F(MapperBadInput, GpsOnlyBaselineWritesTextInEcef) {
  const std::string out = *temp_ / "out_gps_ecef";
  fs::create_directories(out);
  const test::CommandResult run = test::RunCommand(
      test::DeepaatBinary() + " mapper --database_path " + survey_ + "/database.db --output_path " +
      out + " --DeepAAT.pose_init gps --output_type TXT --DeepAAT.output_frame ECEF");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_TRUE(fs::exists(out + "/0/images.txt"));
  EXPECT_FALSE(fs::exists(out + "/0/origin.txt"));  // ECEF needs no origin
  const Reconstruction model = ReadReconstruction(out + "/0");
  ASSERT_FALSE(model.images.empty());
  // ECEF: camera centres are about one Earth radius from its centre.
  const double radius = model.images.front().ProjectionCenter().norm();
  EXPECT_GT(radius, 6.3e6);
  EXPECT_LT(radius, 6.4e6);
}

TEST_F(MapperBadInput, DisconnectedImagesAreLeftOutWithAReason) {
  // Remove every verified pair of one image: it cannot be registered.
  const Reconstruction truth = ReadReconstruction(survey_ + "/reference");
  const uint32_t id = truth.images[5].image_id;
  const std::string db = ModifiedDatabase(
      "isolated.db",
      "DELETE FROM two_view_geometries WHERE pair_id / 2147483647 = " + std::to_string(id) +
          " OR pair_id % 2147483647 = " + std::to_string(id) + ";");
  const std::string out = *temp_ / "out_isolated";
  fs::create_directories(out);
  const test::CommandResult run =
      test::RunCommand(test::DeepaatBinary() + " mapper --database_path " + db + " --output_path " +
                       out + " --DeepAAT.pose_init gps_rotavg");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("image " + truth.images[5].name + " left unregistered"),
            std::string::npos)
      << run.output;
  const Reconstruction model = ReadReconstruction(out + "/0");
  EXPECT_EQ(model.images.size(), truth.images.size() - 1);
  EXPECT_EQ(model.FindImageByName(truth.images[5].name), nullptr);
}

}  // namespace
}  // namespace deepaat
