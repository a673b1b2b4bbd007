#include "colmap_ext/database.h"

#include <sqlite3.h>

#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>

#include "colmap_ext/sqlite_util.h"
#include "colmap_ext/util/error.h"

namespace deepaat {
namespace {

using sqlite::Statement;

const char* const kRequiredTables[] = {"cameras",     "images",  "keypoints",
                                       "descriptors", "matches", "two_view_geometries"};

std::set<std::string> TableColumns(sqlite3* db, const std::string& path, const std::string& table) {
  Statement stmt(db, path, "PRAGMA table_info(" + table + ")");
  std::set<std::string> columns;
  while (stmt.Step()) columns.insert(stmt.ColumnText(1));
  return columns;
}

// Percent-encodes a file path for an SQLite URI filename.
std::string UriEscape(const std::string& path) {
  static const char* const kHex = "0123456789ABCDEF";
  std::string escaped;
  for (const unsigned char c : path) {
    if (std::isalnum(c) || c == '/' || c == '-' || c == '_' || c == '.' || c == '~') {
      escaped.push_back(static_cast<char>(c));
    } else {
      escaped += {'%', kHex[c >> 4], kHex[c & 15]};
    }
  }
  return escaped;
}

std::string PairName(uint64_t pair_id) {
  uint32_t image_id1, image_id2;
  PairIdToImagePair(pair_id, &image_id1, &image_id2);
  return "image pair (" + std::to_string(image_id1) + ", " + std::to_string(image_id2) + ")";
}

// Reads the (rows, cols, data) columns starting at `rows_col` / `data_col`
// into a row-major Matrix after checking the blob size against rows x cols.
// `where` names the table and row for errors.
template <typename Matrix>
Matrix ReadMatrixBlob(const Statement& stmt, int rows_col, int data_col, const std::string& path,
                      const std::string& where, const std::set<int64_t>& allowed_cols) {
  using Scalar = typename Matrix::Scalar;
  const int64_t rows = stmt.ColumnInt64(rows_col);
  const int64_t cols = stmt.ColumnInt64(rows_col + 1);
  if (rows < 0 || (rows > 0 && allowed_cols.count(cols) == 0)) {
    throw Error(path + ": " + where + ": invalid blob shape " + std::to_string(rows) + " x " +
                std::to_string(cols));
  }
  size_t num_bytes = 0;
  const void* data = stmt.ColumnBlob(data_col, &num_bytes);
  const uint64_t expected = static_cast<uint64_t>(rows) * cols * sizeof(Scalar);
  if (num_bytes != expected) {
    throw Error(path + ": " + where + ": blob has " + std::to_string(num_bytes) +
                " bytes, expected rows*cols*" + std::to_string(sizeof(Scalar)) + " = " +
                std::to_string(expected) + " (rows " + std::to_string(rows) + ", cols " +
                std::to_string(cols) + "); truncated or corrupt");
  }
  Matrix matrix(rows, allowed_cols.count(cols) ? cols : *allowed_cols.begin());
  if (expected > 0) std::memcpy(matrix.data(), data, expected);
  return matrix;
}

// F, E, H are stored row-major as 9 doubles, or empty when there are no
// inliers.
Eigen::Matrix3d ReadMatrix3Blob(const Statement& stmt, int col, const std::string& path,
                                const std::string& where) {
  size_t num_bytes = 0;
  const void* data = stmt.ColumnBlob(col, &num_bytes);
  if (num_bytes == 0) return Eigen::Matrix3d::Zero();
  if (num_bytes != 9 * sizeof(double)) {
    throw Error(path + ": " + where + ": 3x3 matrix blob has " + std::to_string(num_bytes) +
                " bytes, expected 72");
  }
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> matrix;
  std::memcpy(matrix.data(), data, num_bytes);
  return matrix;
}

// Rows of frame_data and pose_priors for images that are not in the images
// table: references to missing rows (the image ids are sorted).
void CheckAllReferenced(const std::string& path, const std::vector<DatabaseImage>& images,
                        const std::map<uint32_t, Database::CameraFrame>& camera_frames,
                        const std::map<uint32_t, PositionPrior>& unused_priors) {
  if (!unused_priors.empty()) {
    throw Error(path + ": table pose_priors: a prior for image (data) id " +
                std::to_string(unused_priors.begin()->first) + ", which is not in images");
  }
  if (camera_frames.size() == images.size()) return;  // each image has its row
  std::set<uint32_t> image_ids;
  for (const DatabaseImage& image : images) image_ids.insert(image.image_id);
  for (const auto& [data_id, frame] : camera_frames) {
    if (image_ids.count(data_id)) continue;
    throw Error(path + ": table frame_data: frame " + std::to_string(frame.frame_id) +
                " names image (data) id " + std::to_string(data_id) + " of camera " +
                std::to_string(frame.camera_id) + ", which is not in images");
  }
}

}  // namespace

uint64_t ImagePairToPairId(uint32_t image_id1, uint32_t image_id2) {
  if (image_id1 > image_id2) std::swap(image_id1, image_id2);
  return kMaxNumImages * image_id1 + image_id2;
}

void PairIdToImagePair(uint64_t pair_id, uint32_t* image_id1, uint32_t* image_id2) {
  *image_id2 = static_cast<uint32_t>(pair_id % kMaxNumImages);
  *image_id1 = static_cast<uint32_t>((pair_id - *image_id2) / kMaxNumImages);
}

Database::Database(const std::string& path) : path_(path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error(path + ": database file not found");
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw Error(path + ": not a regular file (expected a COLMAP database)");
  }
  // Read-only: this class must never modify the user's database. COLMAP
  // leaves its databases in WAL mode, and even a read-only connection to a
  // WAL database creates -wal/-shm files beside it (or fails in a read-only
  // folder). A cleanly closed database (no or an empty -wal file) is
  // therefore opened as immutable: no locks, no side files. A non-empty -wal
  // file (a writer is active or crashed) holds rows we need: open normally.
  const std::string wal_path = path + "-wal";
  const bool has_wal =
      std::filesystem::exists(wal_path, ec) && std::filesystem::file_size(wal_path, ec) > 0;
  const std::string uri = has_wal ? path : "file:" + UriEscape(path) + "?immutable=1";
  const int flags = SQLITE_OPEN_READONLY | (has_wal ? 0 : SQLITE_OPEN_URI);
  if (sqlite3_open_v2(uri.c_str(), &db_, flags, nullptr) != SQLITE_OK) {
    const std::string message = sqlite::Describe(db_, path, "cannot open database");
    sqlite3_close(db_);
    db_ = nullptr;
    throw Error(message);
  }
  try {
    std::set<std::string> tables;
    try {
      Statement stmt(db_, path, "SELECT name FROM sqlite_master WHERE type='table'");
      while (stmt.Step()) tables.insert(stmt.ColumnText(0));
    } catch (const Error&) {
      throw Error(path + ": not an SQLite database (" + sqlite3_errmsg(db_) + ")");
    }
    std::string missing;
    for (const char* table : kRequiredTables) {
      if (tables.count(table) == 0) missing += std::string(missing.empty() ? "" : ", ") + table;
    }
    if (!missing.empty()) {
      throw Error(path + ": not a COLMAP database (missing table(s): " + missing + ")");
    }
    DetectLayout(tables);
    CheckDescriptorTypes();
  } catch (...) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  }
}

Database::~Database() { sqlite3_close(db_); }

std::string DatabaseLayoutName(DatabaseLayout layout) {
  switch (layout) {
    case DatabaseLayout::kColmap38:
      return "COLMAP 3.8-3.9";
    case DatabaseLayout::kColmap310:
      return "COLMAP 3.10";
    case DatabaseLayout::kColmap311:
      return "COLMAP 3.11";
    case DatabaseLayout::kColmap312:
      return "COLMAP 3.12-3.13";
    case DatabaseLayout::kColmap40:
      return "COLMAP 4.0-4.1";
  }
  return "unknown";
}

// From the columns, not PRAGMA user_version: databases pass through tools
// (pycolmap, hand-made SQL, our converter) that do not keep it.
void Database::DetectLayout(const std::set<std::string>& tables) {
  const std::set<std::string> image_columns = TableColumns(db_, path_, "images");
  has_image_prior_columns_ = image_columns.count("prior_tx") && image_columns.count("prior_ty") &&
                             image_columns.count("prior_tz");
  has_descriptor_type_ = TableColumns(db_, path_, "descriptors").count("type") > 0;
  std::string missing_rig_tables;
  size_t num_rig_tables = 0;
  for (const char* table : {"rigs", "rig_sensors", "frames", "frame_data"}) {
    if (tables.count(table)) {
      ++num_rig_tables;
    } else {
      missing_rig_tables += std::string(missing_rig_tables.empty() ? "" : ", ") + table;
    }
  }
  if (num_rig_tables > 0 && num_rig_tables < 4) {
    throw Error(path_ +
                ": incomplete rig tables (COLMAP >= 3.12 has rigs, rig_sensors, frames "
                "and frame_data; missing " +
                missing_rig_tables + ")");
  }
  const bool has_rig_tables = num_rig_tables == 4;
  layout_ = has_rig_tables ? DatabaseLayout::kColmap312 : DatabaseLayout::kColmap38;
  if (tables.count("pose_priors")) {
    const std::set<std::string> columns = TableColumns(db_, path_, "pose_priors");
    const auto has = [&columns](const char* name) { return columns.count(name) > 0; };
    has_pose_priors_table_ = true;
    if (has("corr_data_id") && has("corr_sensor_id") && has("corr_sensor_type") &&
        has("position") && has("position_covariance") && has("coordinate_system")) {
      layout_ = DatabaseLayout::kColmap40;
    } else if (has("image_id") && has("position") && has("coordinate_system")) {
      if (!has_rig_tables) {
        layout_ =
            has("position_covariance") ? DatabaseLayout::kColmap311 : DatabaseLayout::kColmap310;
      }
    } else {
      throw Error(path_ +
                  ": unsupported pose_priors table (expected the columns of COLMAP 3.10 "
                  "(image_id, position, coordinate_system), 3.11-3.13 (+ position_covariance) "
                  "or 4.0-4.1 (corr_data_id, corr_sensor_id, corr_sensor_type, position, "
                  "position_covariance, gravity, coordinate_system))");
    }
  }
  if (has_descriptor_type_) layout_ = DatabaseLayout::kColmap40;
  if (layout_ == DatabaseLayout::kColmap40 && !has_rig_tables) {
    throw Error(path_ +
                ": COLMAP 4 pose_priors or descriptors.type without the rig and frame "
                "tables (missing " +
                missing_rig_tables + ")");
  }
}

// COLMAP 4's FeatureExtractorType (src/colmap/feature/types.h at 4.1.1):
// UNDEFINED = -1, SIFT, ALIKED_N16ROT, ALIKED_N32. UNDEFINED rows are what
// older writers leave; they are SIFT when they have 128 byte columns.
void Database::CheckDescriptorTypes() const {
  if (!has_descriptor_type_) return;
  Statement stmt(db_, path_,
                 "SELECT type, COUNT(*), MIN(image_id), MIN(cols), MAX(cols) FROM descriptors "
                 "WHERE rows > 0 GROUP BY type");
  while (stmt.Step()) {
    const int64_t type = stmt.ColumnInt64(0);
    const std::string count = std::to_string(stmt.ColumnInt64(1));
    const std::string example = "e.g. image_id " + std::to_string(stmt.ColumnInt64(2));
    if (type == -1 && (stmt.ColumnInt64(3) != 128 || stmt.ColumnInt64(4) != 128)) {
      throw Error(path_ + ": table descriptors: " + count +
                  " images have descriptors of type "
                  "UNDEFINED that are not 128-byte SIFT (" +
                  example + ")");
    }
    if (type == 0 || type == -1) continue;
    const std::string name = type == 1   ? "ALIKED_N16ROT"
                             : type == 2 ? "ALIKED_N32"
                                         : "unknown type " + std::to_string(type);
    throw Error(path_ + ": table descriptors: " + count + " images have " + name +
                " descriptors (" + example +
                "); DeepAAT reads SIFT only (extract with "
                "--FeatureExtraction.type SIFT)");
  }
}

std::vector<Camera> Database::ReadAllCameras() const {
  Statement stmt(db_, path_,
                 "SELECT camera_id, model, width, height, params, prior_focal_length FROM cameras "
                 "ORDER BY camera_id");
  std::vector<Camera> cameras;
  while (stmt.Step()) {
    Camera camera;
    camera.camera_id = static_cast<uint32_t>(stmt.ColumnInt64(0));
    const std::string where = "table cameras, camera_id " + std::to_string(camera.camera_id);
    try {
      camera.model = CameraModelFromId(static_cast<int>(stmt.ColumnInt64(1)));
    } catch (const Error& error) {
      throw Error(path_ + ": " + where + ": " + error.what());
    }
    const int64_t width = stmt.ColumnInt64(2), height = stmt.ColumnInt64(3);
    if (width <= 0 || height <= 0) {
      throw Error(path_ + ": " + where + ": invalid image size " + std::to_string(width) + " x " +
                  std::to_string(height));
    }
    camera.width = static_cast<uint64_t>(width);
    camera.height = static_cast<uint64_t>(height);
    size_t num_bytes = 0;
    const void* data = stmt.ColumnBlob(4, &num_bytes);
    const size_t num_params = CameraModelNumParams(camera.model);
    if (num_bytes != num_params * sizeof(double)) {
      throw Error(path_ + ": " + where + ": params blob has " + std::to_string(num_bytes) +
                  " bytes, model " + CameraModelName(camera.model) + " needs " +
                  std::to_string(num_params * sizeof(double)));
    }
    camera.params.resize(num_params);
    std::memcpy(camera.params.data(), data, num_bytes);
    camera.has_prior_focal_length = stmt.ColumnInt64(5) != 0;
    cameras.push_back(std::move(camera));
  }
  return cameras;
}

std::vector<DatabaseImage> Database::ReadAllImages() const {
  const std::map<uint32_t, CameraFrame> camera_frames =
      HasRigTables() ? ReadCameraFrames() : std::map<uint32_t, CameraFrame>();
  std::map<uint32_t, PositionPrior> pose_priors =
      has_pose_priors_table_ ? ReadPosePriors(camera_frames) : std::map<uint32_t, PositionPrior>();
  Statement stmt(db_, path_,
                 std::string("SELECT image_id, name, camera_id") +
                     (has_image_prior_columns_ ? ", prior_tx, prior_ty, prior_tz" : "") +
                     " FROM images ORDER BY image_id");
  std::vector<DatabaseImage> images;
  while (stmt.Step()) {
    DatabaseImage image;
    image.image_id = static_cast<uint32_t>(stmt.ColumnInt64(0));
    image.name = stmt.ColumnText(1);
    image.camera_id = static_cast<uint32_t>(stmt.ColumnInt64(2));
    const std::string where =
        "image '" + image.name + "' (image_id " + std::to_string(image.image_id) + ")";
    if (HasRigTables()) {
      const auto frame = camera_frames.find(image.image_id);
      if (frame == camera_frames.end()) {
        throw Error(path_ + ": " + where +
                    " has no frame_data row (every image of a COLMAP "
                    ">= 3.12 database belongs to a frame)");
      }
      if (frame->second.camera_id != image.camera_id) {
        throw Error(path_ + ": " + where + " has camera_id " + std::to_string(image.camera_id) +
                    " but its frame_data row names camera " +
                    std::to_string(frame->second.camera_id));
      }
      image.frame_id = frame->second.frame_id;
      image.rig_id = frame->second.rig_id;
    }
    const auto pose_prior = pose_priors.find(image.image_id);
    if (pose_prior != pose_priors.end()) {
      image.position_prior = pose_prior->second;
      pose_priors.erase(pose_prior);
    } else if (has_image_prior_columns_ && !stmt.ColumnIsNull(3) && !stmt.ColumnIsNull(4) &&
               !stmt.ColumnIsNull(5)) {
      // COLMAP 3.8: EXIF latitude, longitude, altitude; NULL (NaN) = none.
      PositionPrior prior;
      prior.position =
          Eigen::Vector3d(stmt.ColumnDouble(3), stmt.ColumnDouble(4), stmt.ColumnDouble(5));
      prior.coordinate_system = PriorCoordinateSystem::kWGS84;
      image.position_prior = prior;
    }
    images.push_back(std::move(image));
  }
  CheckAllReferenced(path_, images, camera_frames, pose_priors);
  return images;
}

FeatureKeypoints Database::ReadKeypoints(uint32_t image_id) const {
  Statement stmt(db_, path_, "SELECT rows, cols, data FROM keypoints WHERE image_id = ?");
  stmt.BindInt64(1, image_id);
  if (!stmt.Step()) return FeatureKeypoints(0, 2);
  return ReadMatrixBlob<FeatureKeypoints>(
      stmt, 0, 2, path_, "table keypoints, image_id " + std::to_string(image_id), {2, 4, 6});
}

FeatureDescriptors Database::ReadDescriptors(uint32_t image_id) const {
  Statement stmt(db_, path_, "SELECT rows, cols, data FROM descriptors WHERE image_id = ?");
  stmt.BindInt64(1, image_id);
  if (!stmt.Step()) return FeatureDescriptors(0, 128);
  return ReadMatrixBlob<FeatureDescriptors>(
      stmt, 0, 2, path_, "table descriptors, image_id " + std::to_string(image_id), {128});
}

std::vector<ImagePairMatches> Database::ReadAllMatches() const {
  Statement stmt(db_, path_, "SELECT pair_id, rows, cols, data FROM matches ORDER BY pair_id");
  std::vector<ImagePairMatches> all_matches;
  while (stmt.Step()) {
    const uint64_t pair_id = static_cast<uint64_t>(stmt.ColumnInt64(0));
    ImagePairMatches matches;
    PairIdToImagePair(pair_id, &matches.image_id1, &matches.image_id2);
    matches.matches = ReadMatrixBlob<FeatureMatches>(stmt, 1, 3, path_,
                                                     "table matches, " + PairName(pair_id), {2});
    all_matches.push_back(std::move(matches));
  }
  return all_matches;
}

std::vector<TwoViewGeometry> Database::ReadTwoViewGeometries() const {
  Statement stmt(db_, path_,
                 "SELECT pair_id, rows, cols, data, config, F, E, H FROM two_view_geometries "
                 "ORDER BY pair_id");
  std::vector<TwoViewGeometry> geometries;
  while (stmt.Step()) {
    const uint64_t pair_id = static_cast<uint64_t>(stmt.ColumnInt64(0));
    const std::string where = "table two_view_geometries, " + PairName(pair_id);
    TwoViewGeometry geometry;
    PairIdToImagePair(pair_id, &geometry.image_id1, &geometry.image_id2);
    geometry.inlier_matches = ReadMatrixBlob<FeatureMatches>(stmt, 1, 3, path_, where, {2});
    const int64_t config = stmt.ColumnInt64(4);
    if (config < 0 || config > static_cast<int>(TwoViewConfig::kMultiple)) {
      throw Error(path_ + ": " + where + ": unknown configuration " + std::to_string(config));
    }
    geometry.config = static_cast<TwoViewConfig>(config);
    geometry.F = ReadMatrix3Blob(stmt, 5, path_, where);
    geometry.E = ReadMatrix3Blob(stmt, 6, path_, where);
    geometry.H = ReadMatrix3Blob(stmt, 7, path_, where);
    geometries.push_back(std::move(geometry));
  }
  return geometries;
}

size_t Database::NumImages() const {
  Statement stmt(db_, path_, "SELECT COUNT(*) FROM images");
  stmt.Step();
  return static_cast<size_t>(stmt.ColumnInt64(0));
}

size_t Database::NumMatchedPairs() const {
  Statement stmt(db_, path_, "SELECT COUNT(*) FROM two_view_geometries WHERE rows > 0");
  stmt.Step();
  return static_cast<size_t>(stmt.ColumnInt64(0));
}

}  // namespace deepaat
