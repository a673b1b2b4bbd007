#pragma once
// Helpers for the colmap_ext tests: raw SQL on test databases, a small
// synthetic database written with DatabaseWriter, and a database made by the
// real `colmap` from the bundled rendered photos.
#include <sqlite3.h>

#include <filesystem>
#include <string>
#include <vector>

#include "colmap_ext/database.h"
#include "colmap_ext/database_writer.h"
#include "tests/test_util.h"

namespace deepaat::test {

// Runs SQL on a test database (read-write); fails the test on error.
inline void ExecSql(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK) << path;
  char* message = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &message);
  const std::string text = message != nullptr ? message : "";
  sqlite3_free(message);
  sqlite3_close(db);
  ASSERT_EQ(rc, SQLITE_OK) << sql << ": " << text;
}

// Opens a database and reads everything in it, as the mapper does.
inline void ReadWholeDatabase(const std::string& path) {
  const Database database(path);
  database.ReadAllCameras();
  for (const DatabaseImage& image : database.ReadAllImages()) {
    database.ReadKeypoints(image.image_id);
    database.ReadDescriptors(image.image_id);
  }
  database.ReadAllMatches();
  database.ReadTwoViewGeometries();
}

// Output of the sqlite3 CLI: an independent reader to check ours against.
// Opened as immutable so that it leaves no -wal/-shm files behind.
inline std::string SqliteQuery(const std::string& path, const std::string& sql) {
  const CommandResult result =
      RunCommand("sqlite3 'file:" + path + "?immutable=1' \"" + sql + "\"");
  EXPECT_EQ(result.exit_code, 0) << result.output;
  std::string output = result.output;
  while (!output.empty() && output.back() == '\n') output.pop_back();
  return output;
}

// What WriteSyntheticDatabase stored, to compare a reader's result with.
struct SyntheticDatabase {
  std::vector<Camera> cameras;
  std::vector<DatabaseImage> images;
  std::vector<FeatureKeypoints> keypoints;  // per image, index = image_id - 1
  std::vector<FeatureDescriptors> descriptors;
  std::vector<ImagePairMatches> matches;
  std::vector<TwoViewGeometry> geometries;
};

// Three images (keypoints with 6, 4 and 2 columns), two cameras, GPS on two
// images, matches and verified geometries for two of the three pairs.
inline SyntheticDatabase WriteSyntheticDatabase(const std::string& path) {
  SyntheticDatabase data;
  Camera camera1;
  camera1.camera_id = 1;
  camera1.model = CameraModelId::kSimpleRadial;
  camera1.width = 800;
  camera1.height = 450;
  camera1.params = {457.14285714285717, 400, 225, -0.0123};
  camera1.has_prior_focal_length = true;
  Camera camera2;
  camera2.camera_id = 2;
  camera2.model = CameraModelId::kOpenCV;
  camera2.width = 640;
  camera2.height = 480;
  camera2.params = {500, 501, 320.5, 239.5, -0.1, 0.01, 0.001, -0.0005};
  data.cameras = {camera1, camera2};

  for (uint32_t id = 1; id <= 3; ++id) {
    DatabaseImage image;
    image.image_id = id;
    image.name = "img_" + std::to_string(id) + ".jpg";
    image.camera_id = id == 3 ? 2 : 1;
    if (id != 2) {
      PositionPrior prior;
      prior.position = Eigen::Vector3d(46.8426 + 1e-5 * id, -91.9945 - 2e-5 * id, 198.3 + id);
      image.position_prior = prior;
    }
    data.images.push_back(image);
    const int num_points = 40 + 10 * id;
    const int cols = 8 - 2 * id;  // 6, 4, 2
    FeatureKeypoints keypoints(num_points, cols);
    for (int r = 0; r < num_points; ++r) {
      for (int c = 0; c < cols; ++c) keypoints(r, c) = 0.5f + r * 3.25f + c * 0.125f + id;
    }
    data.keypoints.push_back(keypoints);
    FeatureDescriptors descriptors(num_points, 128);
    for (int r = 0; r < num_points; ++r) {
      for (int c = 0; c < 128; ++c)
        descriptors(r, c) = static_cast<uint8_t>((r * 7 + c * 3 + id) % 256);
    }
    data.descriptors.push_back(descriptors);
  }
  const auto make_matches = [](int n, int offset) {
    FeatureMatches matches(n, 2);
    for (int i = 0; i < n; ++i) matches.row(i) << i, (i + offset) % 50;
    return matches;
  };
  data.matches = {
      {1, 2, make_matches(30, 3)}, {1, 3, make_matches(20, 5)}, {2, 3, make_matches(0, 0)}};
  TwoViewGeometry geometry12;
  geometry12.image_id1 = 1;
  geometry12.image_id2 = 2;
  geometry12.config = TwoViewConfig::kCalibrated;
  geometry12.inlier_matches = make_matches(25, 3);
  geometry12.F << 1e-7, 2e-6, -3e-4, 4e-6, 5e-7, 6e-3, -7e-4, 8e-3, 1;
  geometry12.E << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9;
  geometry12.H << 1.1, 0.01, 5, -0.02, 0.98, -3, 1e-5, 2e-5, 1;
  TwoViewGeometry geometry13;
  geometry13.image_id1 = 1;
  geometry13.image_id2 = 3;
  geometry13.config = TwoViewConfig::kDegenerate;  // no inliers: matrices stay empty
  data.geometries = {geometry12, geometry13};

  DatabaseWriter writer(path);
  for (const Camera& camera : data.cameras) writer.WriteCamera(camera);
  for (size_t i = 0; i < data.images.size(); ++i) {
    writer.WriteImage(data.images[i]);
    writer.WriteKeypoints(data.images[i].image_id, data.keypoints[i]);
    writer.WriteDescriptors(data.images[i].image_id, data.descriptors[i]);
  }
  for (const ImagePairMatches& pair : data.matches) {
    writer.WriteMatches(pair.image_id1, pair.image_id2, pair.matches);
  }
  for (const TwoViewGeometry& geometry : data.geometries) writer.WriteTwoViewGeometry(geometry);
  writer.Commit();
  return data;
}

// A database made by the real `colmap feature_extractor` + `exhaustive_matcher`
// from four photos (one strip) of the bundled rendered sample
// (tests/data/rendered_sample, scripts/make_sample.sh); built once per process.
struct ColmapSample {
  TempDir dir;
  std::string image_path;
  std::string database_path;
  std::vector<std::string> image_names;
  std::string log;  // colmap output, for failure messages
  bool ok = false;
};

inline const ColmapSample& GetColmapSample() {
  static ColmapSample sample;  // its TempDir is removed at exit
  static const bool built = [] {
    ColmapSample* s = &sample;
    s->image_path = s->dir / "images";
    s->database_path = s->dir / "database.db";
    std::filesystem::create_directories(s->image_path);
    s->image_names = {"IMG_00001.JPG", "IMG_00002.JPG", "IMG_00003.JPG", "IMG_00004.JPG"};
    for (const std::string& name : s->image_names) {
      std::filesystem::copy_file(TestDataDir() + "/rendered_sample/images/" + name,
                                 s->image_path + "/" + name);
    }
    const CommandResult extract =
        RunCommand("colmap feature_extractor --database_path " + s->database_path +
                   " --image_path " + s->image_path +
                   " --SiftExtraction.use_gpu 0 --SiftExtraction.num_threads 2"
                   " --SiftExtraction.max_image_size 400 --SiftExtraction.max_num_features 600");
    const CommandResult match =
        extract.exit_code == 0
            ? RunCommand("colmap exhaustive_matcher --database_path " + s->database_path +
                         " --SiftMatching.use_gpu 0 --SiftMatching.num_threads 2")
            : CommandResult{};
    s->log = extract.output + match.output;
    s->ok = extract.exit_code == 0 && match.exit_code == 0;
    return true;
  }();
  (void)built;
  return sample;
}

}  // namespace deepaat::test
