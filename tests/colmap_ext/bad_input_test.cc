// Malformed inputs: each a deepaat::Error naming the file (library) and a
// one-line `error:` with a non-zero exit (`deepaat database_info`).
#include <gtest/gtest.h>

#include <fstream>
#include <functional>

#include "colmap_ext/database.h"
#include "colmap_ext/model_io.h"
#include "colmap_ext/util/error.h"
#include "tests/colmap_ext/colmap_ext_test_util.h"

namespace deepaat {
namespace {

using test::ExecSql;
using test::ReadFileBytes;
using test::RunCommand;
using test::TempDir;

// The library error names the file and contains `expected`; the CLI prints
// exactly one line "error: ..." with the same message and exits 1; the file
// is not modified by either.
void ExpectBadDatabase(const std::string& path, const std::string& expected) {
  const std::string before = std::filesystem::exists(path) ? ReadFileBytes(path) : "";
  std::string message;
  try {
    test::ReadWholeDatabase(path);
  } catch (const Error& error) {
    message = error.what();
  }
  ASSERT_FALSE(message.empty()) << "no deepaat::Error for " << path;
  EXPECT_NE(message.find(path), std::string::npos) << message;
  EXPECT_NE(message.find(expected), std::string::npos) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;

  const test::CommandResult cli =
      RunCommand(test::DeepaatBinary() + " database_info --database_path '" + path + "'");
  EXPECT_EQ(cli.exit_code, 1) << cli.output;
  EXPECT_EQ(cli.output, "error: " + message + "\n");
  if (!before.empty()) {
    EXPECT_EQ(ReadFileBytes(path), before);
  }
}

TEST(BadDatabase, MissingFile) {
  TempDir dir;
  ExpectBadDatabase(dir / "nope.db", "not found");
}

TEST(BadDatabase, NotSqlite) {
  TempDir dir;
  std::ofstream(dir / "text.db") << "this is a text file, not a database\n";
  ExpectBadDatabase(dir / "text.db", "not an SQLite database");
}

TEST(BadDatabase, SqliteWithoutColmapTables) {
  TempDir dir;
  ExecSql(dir / "other.db", "CREATE TABLE people (name TEXT); INSERT INTO people VALUES ('x')");
  ExpectBadDatabase(dir / "other.db", "not a COLMAP database (missing table(s): cameras, images");
}

TEST(BadDatabase, MissingSomeColmapTables) {
  TempDir dir;
  test::WriteSyntheticDatabase(dir / "db.db");
  ExecSql(dir / "db.db", "DROP TABLE two_view_geometries");
  ExpectBadDatabase(dir / "db.db", "missing table(s): two_view_geometries");
}

struct Corruption {
  const char* name;
  const char* sql;
  const char* expected;
};

void PrintTo(const Corruption& corruption, std::ostream* os) { *os << corruption.name; }

class CorruptBlob : public ::testing::TestWithParam<Corruption> {};

TEST_P(CorruptBlob, IsOneLineErrorNamingTableAndRow) {
  TempDir dir;
  const std::string path = dir / "db.db";
  test::WriteSyntheticDatabase(path);
  ExecSql(path, GetParam().sql);
  ExpectBadDatabase(path, GetParam().expected);
}

INSTANTIATE_TEST_SUITE_P(
    Database, CorruptBlob,
    ::testing::Values(
        Corruption{"TruncatedKeypoints",
                   "UPDATE keypoints SET data = substr(data, 1, 100) WHERE image_id = 2",
                   "table keypoints, image_id 2: blob has 100 bytes, expected rows*cols*4 = 960"},
        Corruption{"KeypointRowsTooLarge",
                   "UPDATE keypoints SET rows = rows + 1 WHERE image_id = 1",
                   "table keypoints, image_id 1: blob has 1200 bytes"},
        Corruption{"KeypointsWithOddColumns", "UPDATE keypoints SET cols = 3 WHERE image_id = 1",
                   "table keypoints, image_id 1: invalid blob shape 50 x 3"},
        Corruption{"TruncatedDescriptors",
                   "UPDATE descriptors SET data = substr(data, 1, 1000) WHERE image_id = 3",
                   "table descriptors, image_id 3: blob has 1000 bytes"},
        Corruption{"TruncatedMatches",
                   "UPDATE matches SET data = substr(data, 1, 17) WHERE pair_id = 2147483649",
                   "table matches, image pair (1, 2): blob has 17 bytes"},
        Corruption{"TruncatedInliers",
                   "UPDATE two_view_geometries SET data = substr(data, 1, 8) WHERE pair_id = "
                   "2147483649",
                   "table two_view_geometries, image pair (1, 2): blob has 8 bytes"},
        Corruption{"TruncatedFundamentalMatrix",
                   "UPDATE two_view_geometries SET F = substr(F, 1, 64) WHERE pair_id = 2147483649",
                   "table two_view_geometries, image pair (1, 2): 3x3 matrix blob has 64 bytes"},
        Corruption{"UnknownCameraModel", "UPDATE cameras SET model = 11 WHERE camera_id = 2",
                   "table cameras, camera_id 2: unsupported camera model id 11"},
        Corruption{"CameraParamsOfWrongModel", "UPDATE cameras SET model = 0 WHERE camera_id = 1",
                   "table cameras, camera_id 1: params blob has 32 bytes, model SIMPLE_PINHOLE "
                   "needs 24"}),
    [](const ::testing::TestParamInfo<Corruption>& info) { return info.param.name; });

TEST(BadModel, MissingAndCorruptModelFilesNameTheFile) {
  TempDir dir;
  EXPECT_THROW(ReadModel(dir / "absent"), Error);
  std::filesystem::create_directories(dir / "empty");
  try {
    ReadModel(dir / "empty");
    ADD_FAILURE() << "no error for an empty model folder";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find(dir / "empty"), std::string::npos);
  }
  // A cameras.bin whose camera uses an unknown model id, and a truncated one.
  std::filesystem::create_directories(dir / "bad");
  for (const char* name : {"images.bin", "points3D.bin"}) {
    std::ofstream(dir / ("bad/" + std::string(name)), std::ios::binary)
        << std::string(8, '\0');  // zero items
  }
  {
    std::ofstream file(dir / "bad/cameras.bin", std::ios::binary);
    const uint64_t count = 1;
    const uint32_t camera_id = 1;
    const int32_t model = 42;
    file.write(reinterpret_cast<const char*>(&count), 8);
    file.write(reinterpret_cast<const char*>(&camera_id), 4);
    file.write(reinterpret_cast<const char*>(&model), 4);
    file << std::string(16, '\0');
  }
  try {
    ReadModel(dir / "bad");
    ADD_FAILURE() << "no error for unknown model id";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find(dir / "bad/cameras.bin"), std::string::npos);
    EXPECT_NE(std::string(error.what()).find("unsupported model id 42"), std::string::npos)
        << error.what();
  }
  std::filesystem::resize_file(dir / "bad/cameras.bin", 12);
  try {
    ReadModel(dir / "bad");
    ADD_FAILURE() << "no error for truncated cameras.bin";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("cameras.bin: corrupt model file"), std::string::npos)
        << error.what();
  }
  // A text model with a malformed number names file and line.
  std::filesystem::create_directories(dir / "badtxt");
  std::ofstream(dir / "badtxt/cameras.txt") << "# comment\n1 PINHOLE 640 480 500 500 320 abc\n";
  std::ofstream(dir / "badtxt/images.txt") << "";
  std::ofstream(dir / "badtxt/points3D.txt") << "";
  try {
    ReadModel(dir / "badtxt");
    ADD_FAILURE() << "no error for a malformed cameras.txt";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("cameras.txt:2: not a number: 'abc'"),
              std::string::npos)
        << error.what();
  }
}

TEST(BadCli, MissingRequiredFlagIsNonZero) {
  const test::CommandResult result = RunCommand(test::DeepaatBinary() + " database_info");
  EXPECT_NE(result.exit_code, 0);
  EXPECT_NE(result.output.find("--database_path"), std::string::npos) << result.output;
}

}  // namespace
}  // namespace deepaat
