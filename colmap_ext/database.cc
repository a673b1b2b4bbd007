#include "colmap_ext/database.h"

#include <sqlite3.h>

#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>

#include "colmap_ext/error.h"
#include "colmap_ext/sqlite_util.h"

namespace deepaat {
namespace {

using sqlite::Statement;

const char* const kRequiredTables[] = {"cameras",     "images",  "keypoints",
                                       "descriptors", "matches", "two_view_geometries"};

std::set<std::string> TableColumns(sqlite3* db, const std::string& path,
                                   const std::string& table) {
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
Matrix ReadMatrixBlob(const Statement& stmt, int rows_col, int data_col,
                      const std::string& path, const std::string& where,
                      const std::set<int64_t>& allowed_cols) {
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
    const std::set<std::string> image_columns = TableColumns(db_, path, "images");
    has_image_prior_columns_ = image_columns.count("prior_tx") && image_columns.count("prior_ty") &&
                               image_columns.count("prior_tz");
    if (tables.count("pose_priors")) {
      const std::set<std::string> columns = TableColumns(db_, path, "pose_priors");
      if (!columns.count("image_id") || !columns.count("position") ||
          !columns.count("coordinate_system")) {
        throw Error(path +
                    ": unsupported pose_priors table (expected columns image_id, position, "
                    "coordinate_system as in COLMAP 3.10)");
      }
      has_pose_priors_table_ = true;
    }
  } catch (...) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  }
}

Database::~Database() { sqlite3_close(db_); }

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
  std::map<uint32_t, PositionPrior> pose_priors;
  if (has_pose_priors_table_) {
    Statement stmt(db_, path_, "SELECT image_id, position, coordinate_system FROM pose_priors");
    while (stmt.Step()) {
      const uint32_t image_id = static_cast<uint32_t>(stmt.ColumnInt64(0));
      size_t num_bytes = 0;
      const void* data = stmt.ColumnBlob(1, &num_bytes);
      if (num_bytes != 3 * sizeof(double)) {
        throw Error(path_ + ": table pose_priors, image_id " + std::to_string(image_id) +
                    ": position blob has " + std::to_string(num_bytes) + " bytes, expected 24");
      }
      PositionPrior prior;
      std::memcpy(prior.position.data(), data, num_bytes);
      if (!prior.position.allFinite()) continue;  // COLMAP writes NaN for "no prior"
      const int64_t system = stmt.ColumnInt64(2);
      prior.coordinate_system = system == 0   ? PriorCoordinateSystem::kWGS84
                                : system == 1 ? PriorCoordinateSystem::kCartesian
                                              : PriorCoordinateSystem::kUnknown;
      pose_priors[image_id] = prior;
    }
  }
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
    const auto pose_prior = pose_priors.find(image.image_id);
    if (pose_prior != pose_priors.end()) {
      image.position_prior = pose_prior->second;
    } else if (has_image_prior_columns_ && !stmt.ColumnIsNull(3) && !stmt.ColumnIsNull(4) &&
               !stmt.ColumnIsNull(5)) {
      // COLMAP 3.8: EXIF latitude, longitude, altitude; NULL (NaN) = none.
      PositionPrior prior;
      prior.position = Eigen::Vector3d(stmt.ColumnDouble(3), stmt.ColumnDouble(4),
                                       stmt.ColumnDouble(5));
      prior.coordinate_system = PriorCoordinateSystem::kWGS84;
      image.position_prior = prior;
    }
    images.push_back(std::move(image));
  }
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
    matches.matches = ReadMatrixBlob<FeatureMatches>(
        stmt, 1, 3, path_, "table matches, " + PairName(pair_id), {2});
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
