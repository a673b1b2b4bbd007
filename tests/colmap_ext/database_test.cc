// Database reader and writer against the real colmap: a database made by
// `colmap feature_extractor` + `exhaustive_matcher`, ours accepted by
// `colmap database_merger` and `colmap exhaustive_matcher`, the >= 3.10 pose_priors
// layout, and databases left unmodified by reading.
#include "colmap_ext/database.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "colmap_ext/database_writer.h"
#include "colmap_ext/util/error.h"
#include "tests/colmap_ext/colmap_ext_test_util.h"

namespace deepaat {
namespace {

using test::ExecSql;
using test::GetColmapSample;
using test::ReadFileBytes;
using test::RunCommand;
using test::SqliteQuery;
using test::TempDir;

std::map<std::string, Eigen::Vector3d> ReadGpsList(const std::string& path) {
  std::map<std::string, Eigen::Vector3d> gps;
  std::ifstream file(path);
  std::string name;
  double lat, lon, alt;
  while (file >> name >> lat >> lon >> alt) gps[name] = Eigen::Vector3d(lat, lon, alt);
  return gps;
}

// Sampson distance of a correspondence under F (pixels).
double SampsonDistance(const Eigen::Matrix3d& F, const Eigen::Vector2d& x1,
                       const Eigen::Vector2d& x2) {
  const Eigen::Vector3d p1 = x1.homogeneous(), p2 = x2.homogeneous();
  const Eigen::Vector3d Fx1 = F * p1, Ftx2 = F.transpose() * p2;
  const double numerator = p2.dot(Fx1);
  return std::abs(numerator) /
         std::sqrt(Fx1.head<2>().squaredNorm() + Ftx2.head<2>().squaredNorm());
}

TEST(PairIds, FollowColmapEncoding) {
  EXPECT_EQ(ImagePairToPairId(1, 2), 2147483647ull + 2);
  EXPECT_EQ(ImagePairToPairId(2, 1), ImagePairToPairId(1, 2));
  EXPECT_EQ(ImagePairToPairId(57, 1000), 2147483647ull * 57 + 1000);
  uint32_t id1 = 0, id2 = 0;
  PairIdToImagePair(ImagePairToPairId(123456, 7), &id1, &id2);
  EXPECT_EQ(id1, 7u);
  EXPECT_EQ(id2, 123456u);
}

TEST(ColmapDatabase, ReadsWhatColmapFeatureExtractorAndMatcherWrote) {
  const test::ColmapSample& sample = GetColmapSample();
  ASSERT_TRUE(sample.ok) << sample.log;
  const std::string before = ReadFileBytes(sample.database_path);
  const Database database(sample.database_path);
  EXPECT_FALSE(database.HasPosePriorsTable());

  const std::vector<Camera> cameras = database.ReadAllCameras();
  ASSERT_EQ(std::to_string(cameras.size()),
            SqliteQuery(sample.database_path, "SELECT COUNT(*) FROM cameras"));
  std::map<uint32_t, const Camera*> camera_by_id;
  for (const Camera& camera : cameras) {
    camera_by_id[camera.camera_id] = &camera;
    EXPECT_EQ(camera.model, CameraModelId::kSimpleRadial);  // colmap's default
    EXPECT_EQ(camera.width, 1000u);
    EXPECT_EQ(camera.height, 750u);
    EXPECT_TRUE(camera.has_prior_focal_length);  // from the EXIF focal length
    EXPECT_DOUBLE_EQ(camera.params[1], 500.0);   // principal point at the centre
    EXPECT_DOUBLE_EQ(camera.params[2], 375.0);
    EXPECT_GT(camera.params[0], 300.0);
  }

  // GPS priors: images.prior_tx/ty/tz = EXIF latitude, longitude, altitude.
  const std::map<std::string, Eigen::Vector3d> gps =
      ReadGpsList(test::TestDataDir() + "/rendered_sample/exif_gps.txt");
  const std::vector<DatabaseImage> images = database.ReadAllImages();
  ASSERT_EQ(images.size(), sample.image_names.size());
  ASSERT_EQ(database.NumImages(), images.size());
  std::set<std::string> names;
  for (size_t i = 0; i < images.size(); ++i) {
    const DatabaseImage& image = images[i];
    if (i > 0) {
      EXPECT_LT(images[i - 1].image_id, image.image_id);
    }
    names.insert(image.name);
    EXPECT_TRUE(camera_by_id.count(image.camera_id)) << image.name;
    ASSERT_TRUE(image.position_prior.has_value()) << image.name;
    EXPECT_EQ(image.position_prior->coordinate_system, PriorCoordinateSystem::kWGS84);
    ASSERT_TRUE(gps.count(image.name));
    // colmap 3.8 rounds the EXIF seconds to 0.01" (2.8e-6 degrees).
    EXPECT_NEAR(image.position_prior->position.x(), gps.at(image.name).x(), 2e-6) << image.name;
    EXPECT_NEAR(image.position_prior->position.y(), gps.at(image.name).y(), 2e-6) << image.name;
    EXPECT_NEAR(image.position_prior->position.z(), gps.at(image.name).z(), 0.01) << image.name;
  }
  EXPECT_EQ(names, std::set<std::string>(sample.image_names.begin(), sample.image_names.end()));

  // Keypoints and descriptors, cross-checked with the sqlite3 CLI.
  std::map<uint32_t, int> num_keypoints;
  for (const DatabaseImage& image : images) {
    const FeatureKeypoints keypoints = database.ReadKeypoints(image.image_id);
    const FeatureDescriptors descriptors = database.ReadDescriptors(image.image_id);
    const std::string where = " WHERE image_id = " + std::to_string(image.image_id);
    EXPECT_EQ(
        std::to_string(keypoints.rows()) + "|" + std::to_string(keypoints.cols()),
        SqliteQuery(sample.database_path, "SELECT rows || '|' || cols FROM keypoints" + where));
    EXPECT_EQ(keypoints.cols(), 6);  // colmap 3.8 stores affine keypoints
    EXPECT_GT(keypoints.rows(), 100);
    EXPECT_EQ(descriptors.rows(), keypoints.rows());
    EXPECT_GE(keypoints.col(0).minCoeff(), 0.0f);
    EXPECT_LE(keypoints.col(0).maxCoeff(), 1000.0f);
    EXPECT_GE(keypoints.col(1).minCoeff(), 0.0f);
    EXPECT_LE(keypoints.col(1).maxCoeff(), 750.0f);
    // SIFT descriptors are L2-normalised before quantisation: never all zero.
    EXPECT_GT(descriptors.row(0).cast<int>().sum(), 0);
    num_keypoints[image.image_id] = static_cast<int>(keypoints.rows());
  }

  // Raw matches: all 6 pairs of the exhaustive matcher.
  const std::vector<ImagePairMatches> matches = database.ReadAllMatches();
  EXPECT_EQ(std::to_string(matches.size()),
            SqliteQuery(sample.database_path, "SELECT COUNT(*) FROM matches"));
  std::map<std::pair<uint32_t, uint32_t>, const FeatureMatches*> match_by_pair;
  for (const ImagePairMatches& pair : matches) {
    EXPECT_LT(pair.image_id1, pair.image_id2);
    match_by_pair[{pair.image_id1, pair.image_id2}] = &pair.matches;
    if (pair.matches.rows() == 0) continue;
    EXPECT_LT(static_cast<int>(pair.matches.col(0).maxCoeff()), num_keypoints[pair.image_id1]);
    EXPECT_LT(static_cast<int>(pair.matches.col(1).maxCoeff()), num_keypoints[pair.image_id2]);
  }
  EXPECT_EQ(SqliteQuery(sample.database_path, "SELECT MIN(pair_id) FROM matches"),
            std::to_string(ImagePairToPairId(images[0].image_id, images[1].image_id)));

  // Verified geometries: inliers are a subset of the raw matches and fit
  // the stored model: H for planar configurations (the nadir beach scene),
  // F otherwise. This checks the row-major matrix layout and column order.
  const std::vector<TwoViewGeometry> geometries = database.ReadTwoViewGeometries();
  EXPECT_EQ(
      std::to_string(database.NumMatchedPairs()),
      SqliteQuery(sample.database_path, "SELECT COUNT(*) FROM two_view_geometries WHERE rows > 0"));
  int num_checked = 0;
  for (const TwoViewGeometry& geometry : geometries) {
    if (geometry.inlier_matches.rows() == 0) continue;
    EXPECT_NE(geometry.config, TwoViewConfig::kUndefined);
    ASSERT_TRUE(match_by_pair.count({geometry.image_id1, geometry.image_id2}));
    const FeatureMatches& raw = *match_by_pair.at({geometry.image_id1, geometry.image_id2});
    std::set<std::pair<uint32_t, uint32_t>> raw_set;
    for (int i = 0; i < raw.rows(); ++i) raw_set.insert({raw(i, 0), raw(i, 1)});
    for (int i = 0; i < geometry.inlier_matches.rows(); ++i) {
      EXPECT_TRUE(raw_set.count({geometry.inlier_matches(i, 0), geometry.inlier_matches(i, 1)}));
    }
    const bool planar = geometry.config == TwoViewConfig::kPlanar ||
                        geometry.config == TwoViewConfig::kPanoramic ||
                        geometry.config == TwoViewConfig::kPlanarOrPanoramic;
    const FeatureKeypoints k1 = database.ReadKeypoints(geometry.image_id1);
    const FeatureKeypoints k2 = database.ReadKeypoints(geometry.image_id2);
    std::vector<double> errors;
    for (int i = 0; i < geometry.inlier_matches.rows(); ++i) {
      const Eigen::Vector2d x1 =
          k1.row(geometry.inlier_matches(i, 0)).head<2>().cast<double>().transpose();
      const Eigen::Vector2d x2 =
          k2.row(geometry.inlier_matches(i, 1)).head<2>().cast<double>().transpose();
      errors.push_back(planar ? ((geometry.H * x1.homogeneous()).hnormalized() - x2).norm()
                              : SampsonDistance(geometry.F, x1, x2));
    }
    std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
    EXPECT_LT(errors[errors.size() / 2], 4.0)  // colmap's RANSAC threshold
        << "pair " << geometry.image_id1 << "-" << geometry.image_id2 << " config "
        << static_cast<int>(geometry.config);
    ++num_checked;
  }
  EXPECT_GE(num_checked, 2) << "the overlapping images must give verified pairs";
  EXPECT_EQ(ReadFileBytes(sample.database_path), before) << "reading modified the database";
}

// Pairs with at least one match; colmap's database_merger drops the others.
template <typename Pairs, typename Matches>
Pairs NonEmpty(const Pairs& pairs, Matches matches_of) {
  Pairs kept;
  for (const auto& pair : pairs) {
    if (matches_of(pair).rows() > 0) kept.push_back(pair);
  }
  return kept;
}

// `colmap_copy`: the database went through colmap, which stores keypoints as
// 6-column affine shapes (only x, y survive from 2/4 columns) and drops pairs
// without matches.
void ExpectSameContent(const test::SyntheticDatabase& expected, const Database& database,
                       bool colmap_copy) {
  const std::vector<Camera> cameras = database.ReadAllCameras();
  ASSERT_EQ(cameras.size(), expected.cameras.size());
  for (size_t i = 0; i < cameras.size(); ++i) {
    EXPECT_EQ(cameras[i].camera_id, expected.cameras[i].camera_id);
    EXPECT_EQ(cameras[i].model, expected.cameras[i].model);
    EXPECT_EQ(cameras[i].width, expected.cameras[i].width);
    EXPECT_EQ(cameras[i].height, expected.cameras[i].height);
    EXPECT_EQ(cameras[i].params, expected.cameras[i].params);
    EXPECT_EQ(cameras[i].has_prior_focal_length, expected.cameras[i].has_prior_focal_length);
  }
  const std::vector<DatabaseImage> images = database.ReadAllImages();
  ASSERT_EQ(images.size(), expected.images.size());
  for (size_t i = 0; i < images.size(); ++i) {
    EXPECT_EQ(images[i].image_id, expected.images[i].image_id);
    EXPECT_EQ(images[i].name, expected.images[i].name);
    EXPECT_EQ(images[i].camera_id, expected.images[i].camera_id);
    ASSERT_EQ(images[i].position_prior.has_value(), expected.images[i].position_prior.has_value());
    if (images[i].position_prior) {
      EXPECT_EQ(images[i].position_prior->position, expected.images[i].position_prior->position);
    }
    const FeatureKeypoints keypoints = database.ReadKeypoints(images[i].image_id);
    const FeatureKeypoints& expected_keypoints = expected.keypoints[i];
    ASSERT_EQ(keypoints.rows(), expected_keypoints.rows());
    if (colmap_copy) {
      EXPECT_EQ(keypoints.leftCols(2), expected_keypoints.leftCols(2));
    } else {
      EXPECT_EQ(keypoints, expected_keypoints);
    }
    EXPECT_EQ(database.ReadDescriptors(images[i].image_id), expected.descriptors[i]);
  }
  const auto matches_of = [](const ImagePairMatches& pair) { return pair.matches; };
  const std::vector<ImagePairMatches> matches = database.ReadAllMatches();
  const std::vector<ImagePairMatches> expected_matches =
      colmap_copy ? NonEmpty(expected.matches, matches_of) : expected.matches;
  ASSERT_EQ(matches.size(), expected_matches.size());
  for (size_t i = 0; i < matches.size(); ++i) {
    EXPECT_EQ(matches[i].image_id1, expected_matches[i].image_id1);
    EXPECT_EQ(matches[i].image_id2, expected_matches[i].image_id2);
    EXPECT_EQ(matches[i].matches, expected_matches[i].matches);
  }
  const auto inliers_of = [](const TwoViewGeometry& geometry) { return geometry.inlier_matches; };
  const std::vector<TwoViewGeometry> geometries = database.ReadTwoViewGeometries();
  const std::vector<TwoViewGeometry> expected_geometries =
      colmap_copy ? NonEmpty(expected.geometries, inliers_of) : expected.geometries;
  ASSERT_EQ(geometries.size(), expected_geometries.size());
  for (size_t i = 0; i < geometries.size(); ++i) {
    EXPECT_EQ(geometries[i].image_id1, expected_geometries[i].image_id1);
    EXPECT_EQ(geometries[i].image_id2, expected_geometries[i].image_id2);
    EXPECT_EQ(geometries[i].config, expected_geometries[i].config);
    EXPECT_EQ(geometries[i].inlier_matches, expected_geometries[i].inlier_matches);
    EXPECT_EQ(geometries[i].F, expected_geometries[i].F);
    EXPECT_EQ(geometries[i].E, expected_geometries[i].E);
    EXPECT_EQ(geometries[i].H, expected_geometries[i].H);
  }
}

TEST(DatabaseWriter, RoundTripsThroughOurReader) {
  TempDir dir;
  const test::SyntheticDatabase data = test::WriteSyntheticDatabase(dir / "db.db");
  const Database database(dir / "db.db");
  ExpectSameContent(data, database, /*colmap_copy=*/false);
  EXPECT_EQ(SqliteQuery(dir / "db.db", "SELECT cols FROM keypoints ORDER BY image_id"), "6\n4\n2");
  EXPECT_EQ(database.NumMatchedPairs(), 1u);
  EXPECT_EQ(database.NumImages(), 3u);
  // Only the finished database is left behind.
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()),
                          std::filesystem::directory_iterator()),
            1);
}

TEST(DatabaseWriter, CreatesColmapDatabaseCreatorSchema) {
  TempDir dir;
  const test::CommandResult created =
      RunCommand("colmap database_creator --database_path " + (dir / "colmap.db"));
  ASSERT_EQ(created.exit_code, 0) << created.output;
  {
    DatabaseWriter writer(dir / "ours.db");
    writer.Commit();
  }
  EXPECT_EQ(SqliteQuery(dir / "ours.db", ".schema"), SqliteQuery(dir / "colmap.db", ".schema"));
  EXPECT_EQ(SqliteQuery(dir / "ours.db", "PRAGMA user_version"),
            SqliteQuery(dir / "colmap.db", "PRAGMA user_version"));
  EXPECT_EQ(SqliteQuery(dir / "ours.db", "PRAGMA journal_mode"),
            SqliteQuery(dir / "colmap.db", "PRAGMA journal_mode"));
}

TEST(DatabaseWriter, RefusesExistingFileAndLeavesNothingWithoutCommit) {
  TempDir dir;
  { std::ofstream(dir / "exists.db") << "keep me"; }
  EXPECT_THROW(DatabaseWriter(dir / "exists.db"), Error);
  EXPECT_EQ(ReadFileBytes(dir / "exists.db"), "keep me");
  {
    DatabaseWriter writer(dir / "abandoned.db");
    Camera camera;
    camera.camera_id = 1;
    camera.params = {1, 2, 3, 4};
    writer.WriteCamera(camera);
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "abandoned.db"));
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()),
                          std::filesystem::directory_iterator()),
            1);
}

// colmap's database_merger reads every table of our database through
// COLMAP's own Database class and writes them to a new one.
TEST(DatabaseWriter, ColmapDatabaseMergerReadsOurDatabase) {
  TempDir dir;
  const test::SyntheticDatabase data = test::WriteSyntheticDatabase(dir / "ours.db");
  ASSERT_EQ(RunCommand("colmap database_creator --database_path " + (dir / "empty.db")).exit_code,
            0);
  const test::CommandResult merged = RunCommand(
      "colmap database_merger --database_path1 " + (dir / "ours.db") + " --database_path2 " +
      (dir / "empty.db") + " --merged_database_path " + (dir / "merged.db"));
  ASSERT_EQ(merged.exit_code, 0) << merged.output;
  const Database database(dir / "merged.db");
  ExpectSameContent(data, database, /*colmap_copy=*/true);
}

// colmap's exhaustive_matcher reads cameras, images, keypoints and
// descriptors of our copy of a real database and finds the matches it found
// on its own database. (COLMAP 3.8 matches on the CPU with randomised FLANN
// trees, so a few matches differ from run to run; garbled descriptors or
// keypoints would leave almost none in common.)
TEST(DatabaseWriter, ColmapMatcherFindsTheSameMatchesOnOurCopyOfARealDatabase) {
  const test::ColmapSample& sample = GetColmapSample();
  ASSERT_TRUE(sample.ok) << sample.log;
  TempDir dir;
  const Database source(sample.database_path);
  {
    DatabaseWriter writer(dir / "copy.db");
    for (const Camera& camera : source.ReadAllCameras()) writer.WriteCamera(camera);
    for (const DatabaseImage& image : source.ReadAllImages()) {
      writer.WriteImage(image);
      writer.WriteKeypoints(image.image_id, source.ReadKeypoints(image.image_id));
      writer.WriteDescriptors(image.image_id, source.ReadDescriptors(image.image_id));
    }
    writer.Commit();
  }
  const test::CommandResult matcher =
      RunCommand("colmap exhaustive_matcher --database_path " + (dir / "copy.db") +
                 " --SiftMatching.use_gpu 0 --SiftMatching.num_threads 2");
  ASSERT_EQ(matcher.exit_code, 0) << matcher.output;
  const Database copy(dir / "copy.db");
  const std::vector<ImagePairMatches> expected = source.ReadAllMatches();
  const std::vector<ImagePairMatches> actual = copy.ReadAllMatches();
  ASSERT_EQ(actual.size(), expected.size());
  size_t num_expected = 0, num_common = 0;
  for (size_t i = 0; i < actual.size(); ++i) {
    EXPECT_EQ(actual[i].image_id1, expected[i].image_id1);
    EXPECT_EQ(actual[i].image_id2, expected[i].image_id2);
    std::set<std::pair<uint32_t, uint32_t>> expected_set;
    for (int r = 0; r < expected[i].matches.rows(); ++r) {
      expected_set.insert({expected[i].matches(r, 0), expected[i].matches(r, 1)});
    }
    for (int r = 0; r < actual[i].matches.rows(); ++r) {
      num_common += expected_set.count({actual[i].matches(r, 0), actual[i].matches(r, 1)});
    }
    num_expected += expected_set.size();
  }
  EXPECT_GT(num_expected, 50u);
  EXPECT_GT(num_common, 0.8 * num_expected) << num_common << " of " << num_expected;
  EXPECT_GE(copy.NumMatchedPairs(), 2u);  // geometric verification with our cameras
}

// COLMAP >= 3.10 layout: no prior columns in images, a pose_priors table.
TEST(Database, ReadsPosePriorsTableOfNewerColmap) {
  TempDir dir;
  const std::string path = dir / "colmap310.db";
  ExecSql(path,
          "CREATE TABLE cameras (camera_id INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL, model "
          "INTEGER NOT NULL, width INTEGER NOT NULL, height INTEGER NOT NULL, params BLOB, "
          "prior_focal_length INTEGER NOT NULL);"
          "CREATE TABLE images (image_id INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL, name TEXT "
          "NOT NULL UNIQUE, camera_id INTEGER NOT NULL);"
          "CREATE TABLE pose_priors (image_id INTEGER PRIMARY KEY NOT NULL, position BLOB, "
          "coordinate_system INTEGER NOT NULL, position_covariance BLOB);"
          "CREATE TABLE keypoints (image_id INTEGER PRIMARY KEY NOT NULL, rows INTEGER NOT NULL, "
          "cols INTEGER NOT NULL, data BLOB);"
          "CREATE TABLE descriptors (image_id INTEGER PRIMARY KEY NOT NULL, rows INTEGER NOT "
          "NULL, cols INTEGER NOT NULL, data BLOB);"
          "CREATE TABLE matches (pair_id INTEGER PRIMARY KEY NOT NULL, rows INTEGER NOT NULL, "
          "cols INTEGER NOT NULL, data BLOB);"
          "CREATE TABLE two_view_geometries (pair_id INTEGER PRIMARY KEY NOT NULL, rows INTEGER "
          "NOT NULL, cols INTEGER NOT NULL, data BLOB, config INTEGER NOT NULL, F BLOB, E BLOB, "
          "H BLOB, qvec BLOB, tvec BLOB);"
          "INSERT INTO images VALUES (1, 'a.jpg', 1), (2, 'b.jpg', 1), (3, 'c.jpg', 1), (4, "
          "'d.jpg', 1);");
  // Positions as little-endian doubles: (46.5, -91.25, 198.0), (10, -20.5, 3.25),
  // and NaNs (COLMAP's "no prior").
  const auto blob = [](double a, double b, double c) {
    std::ostringstream hex;
    for (const double value : {a, b, c}) {
      unsigned char bytes[8];
      std::memcpy(bytes, &value, 8);
      for (const unsigned char byte : bytes) {
        hex << "0123456789ABCDEF"[byte >> 4] << "0123456789ABCDEF"[byte & 15];
      }
    }
    return "X'" + hex.str() + "'";
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  ExecSql(path, "INSERT INTO pose_priors VALUES (1, " + blob(46.5, -91.25, 198.0) +
                    ", 0, NULL), (2, " + blob(10, -20.5, 3.25) + ", 1, NULL), (4, " +
                    blob(nan, nan, nan) + ", -1, NULL)");
  const Database database(path);
  EXPECT_TRUE(database.HasPosePriorsTable());
  const std::vector<DatabaseImage> images = database.ReadAllImages();
  ASSERT_EQ(images.size(), 4u);
  ASSERT_TRUE(images[0].position_prior.has_value());
  EXPECT_EQ(images[0].position_prior->coordinate_system, PriorCoordinateSystem::kWGS84);
  EXPECT_EQ(images[0].position_prior->position, Eigen::Vector3d(46.5, -91.25, 198.0));
  ASSERT_TRUE(images[1].position_prior.has_value());
  EXPECT_EQ(images[1].position_prior->coordinate_system, PriorCoordinateSystem::kCartesian);
  EXPECT_EQ(images[1].position_prior->position, Eigen::Vector3d(10, -20.5, 3.25));
  EXPECT_FALSE(images[2].position_prior.has_value());  // no row
  EXPECT_FALSE(images[3].position_prior.has_value());  // NaN row

  // And `deepaat database_info` reports them.
  const test::CommandResult info =
      RunCommand(test::DeepaatBinary() + " database_info --database_path " + path);
  EXPECT_EQ(info.exit_code, 0) << info.output;
  EXPECT_NE(info.output.find("images with GPS prior: 2"), std::string::npos) << info.output;
  EXPECT_NE(info.output.find("pose_priors"), std::string::npos) << info.output;
}

// A database another process still has open in WAL mode: its committed
// rows live in the -wal file, which the reader must see.
TEST(Database, SeesRowsStillInTheWriteAheadLog) {
  TempDir dir;
  const std::string path = dir / "db.db";
  test::WriteSyntheticDatabase(path);
  sqlite3* writer = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &writer), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(writer,
                         "PRAGMA wal_autocheckpoint=0; INSERT INTO images(image_id, name, "
                         "camera_id) VALUES (9, 'late.jpg', 1)",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  ASSERT_TRUE(std::filesystem::exists(path + "-wal"));
  {
    const Database database(path);
    const std::vector<DatabaseImage> images = database.ReadAllImages();
    ASSERT_EQ(images.size(), 4u);
    EXPECT_EQ(images.back().name, "late.jpg");
  }
  sqlite3_close(writer);
}

TEST(Database, ReadingLeavesTheFileAndItsFolderUntouched) {
  TempDir dir;
  const std::string path = dir / "db.db";
  test::WriteSyntheticDatabase(path);
  const std::string before = ReadFileBytes(path);
  test::ReadWholeDatabase(path);
  const test::CommandResult info =
      RunCommand(test::DeepaatBinary() + " database_info --database_path " + path);
  EXPECT_EQ(info.exit_code, 0) << info.output;
  for (const char* line : {"\nimages: 3\n", "\nimages with GPS prior: 2 (2 WGS84",
                           "\nkeypoints: 180 total, 60.0 per image\n", "\ndescriptors: 180\n",
                           "\nmatched pairs: 2 (25.0 matches per pair)\n",
                           "\nverified pairs: 1 (25.0 inliers per pair)\n", "\nread time: "}) {
    EXPECT_NE(info.output.find(line), std::string::npos) << line << " not in:\n" << info.output;
  }
  EXPECT_EQ(ReadFileBytes(path), before);
  // COLMAP databases are in WAL mode; no -wal / -shm files may appear.
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()),
                          std::filesystem::directory_iterator()),
            1);
}

}  // namespace
}  // namespace deepaat
