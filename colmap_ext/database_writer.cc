#include "colmap_ext/database_writer.h"

#include <sqlite3.h>
#include <unistd.h>

#include <Eigen/LU>
#include <filesystem>

#include "colmap_ext/sqlite_util.h"
#include "colmap_ext/util/error.h"

namespace deepaat {
namespace {

using sqlite::Statement;

// Verbatim the statements `colmap database_creator` (3.8) leaves in
// sqlite_master, so `sqlite3 DB .schema` prints the same text.
const char* const kSchema[] = {
    "CREATE TABLE cameras   (camera_id            INTEGER  PRIMARY KEY AUTOINCREMENT  NOT "
    "NULL,    model                INTEGER                             NOT NULL,    width       "
    "         INTEGER                             NOT NULL,    height               INTEGER      "
    "                       NOT NULL,    params               BLOB,    prior_focal_length   "
    "INTEGER                             NOT NULL)",
    "CREATE TABLE images   (image_id   INTEGER  PRIMARY KEY AUTOINCREMENT  NOT NULL,    name    "
    "   TEXT                                NOT NULL UNIQUE,    camera_id  INTEGER             "
    "                NOT NULL,    prior_qw   REAL,    prior_qx   REAL,    prior_qy   REAL,    "
    "prior_qz   REAL,    prior_tx   REAL,    prior_ty   REAL,    prior_tz   REAL,CONSTRAINT "
    "image_id_check CHECK(image_id >= 0 and image_id < 2147483647),FOREIGN KEY(camera_id) "
    "REFERENCES cameras(camera_id))",
    "CREATE UNIQUE INDEX index_name ON images(name)",
    "CREATE TABLE keypoints   (image_id  INTEGER  PRIMARY KEY  NOT NULL,    rows      INTEGER   "
    "            NOT NULL,    cols      INTEGER               NOT NULL,    data      "
    "BLOB,FOREIGN KEY(image_id) REFERENCES images(image_id) ON DELETE CASCADE)",
    "CREATE TABLE descriptors   (image_id  INTEGER  PRIMARY KEY  NOT NULL,    rows      INTEGER "
    "              NOT NULL,    cols      INTEGER               NOT NULL,    data      "
    "BLOB,FOREIGN KEY(image_id) REFERENCES images(image_id) ON DELETE CASCADE)",
    "CREATE TABLE matches   (pair_id  INTEGER  PRIMARY KEY  NOT NULL,    rows     INTEGER       "
    "        NOT NULL,    cols     INTEGER               NOT NULL,    data     BLOB)",
    "CREATE TABLE two_view_geometries   (pair_id  INTEGER  PRIMARY KEY  NOT NULL,    rows     "
    "INTEGER               NOT NULL,    cols     INTEGER               NOT NULL,    data     "
    "BLOB,    config   INTEGER               NOT NULL,    F        BLOB,    E        BLOB,    H  "
    "      BLOB,    qvec     BLOB,    tvec     BLOB)",
};

constexpr int kColmapVersionNumber = 3800;  // PRAGMA user_version of COLMAP 3.8

std::string TempPath(const std::string& path) {
  return path + ".partial-" + std::to_string(getpid());
}

void RemoveDatabaseFiles(const std::string& path) {
  std::error_code ec;
  for (const char* suffix : {"", "-wal", "-shm", "-journal"}) {
    std::filesystem::remove(path + suffix, ec);
  }
}

// Binds a matrix's raw bytes (or NULL when empty, as COLMAP does).
template <typename Matrix>
void BindMatrix(Statement* stmt, int index, const Matrix& matrix) {
  if (matrix.size() == 0) {
    stmt->BindNull(index);
  } else {
    stmt->BindBlob(index, matrix.data(), matrix.size() * sizeof(typename Matrix::Scalar));
  }
}

}  // namespace

DatabaseWriter::DatabaseWriter(const std::string& path) : path_(path) {
  std::error_code ec;
  if (std::filesystem::exists(path, ec)) {
    throw Error(path + ": already exists (DatabaseWriter creates a new database)");
  }
  // Filled under a temporary name and renamed by Commit(), so a failed run
  // never leaves a half-written database at `path`.
  const std::string temp_path = TempPath(path);
  RemoveDatabaseFiles(temp_path);
  if (sqlite3_open_v2(temp_path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE,
                      nullptr) != SQLITE_OK) {
    const std::string message = sqlite::Describe(db_, path, "cannot create database");
    sqlite3_close(db_);
    db_ = nullptr;
    throw Error(message);
  }
  try {
    // The pragmas COLMAP 3.8's Database::Open sets (journal mode is stored
    // in the file).
    sqlite::Exec(db_, path, "PRAGMA synchronous=OFF; PRAGMA journal_mode=WAL;");
    for (const char* statement : kSchema) sqlite::Exec(db_, path, statement);
    sqlite::Exec(db_, path, "PRAGMA user_version = " + std::to_string(kColmapVersionNumber));
    sqlite::Exec(db_, path, "BEGIN TRANSACTION");
  } catch (...) {
    sqlite3_close(db_);
    db_ = nullptr;
    RemoveDatabaseFiles(temp_path);
    throw;
  }
}

DatabaseWriter::~DatabaseWriter() {
  if (db_ == nullptr) return;
  sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  sqlite3_close(db_);
  RemoveDatabaseFiles(TempPath(path_));
}

void DatabaseWriter::CheckOpen() const {
  if (db_ == nullptr) throw Error(path_ + ": DatabaseWriter already committed");
}

void DatabaseWriter::WriteCamera(const Camera& camera) {
  CheckOpen();
  camera.Validate();
  Statement stmt(db_, path_,
                 "INSERT INTO cameras(camera_id, model, width, height, params, "
                 "prior_focal_length) VALUES(?, ?, ?, ?, ?, ?)");
  stmt.BindInt64(1, camera.camera_id);
  stmt.BindInt64(2, static_cast<int>(camera.model));
  stmt.BindInt64(3, static_cast<int64_t>(camera.width));
  stmt.BindInt64(4, static_cast<int64_t>(camera.height));
  stmt.BindBlob(5, camera.params.data(), camera.params.size() * sizeof(double));
  stmt.BindInt64(6, camera.has_prior_focal_length ? 1 : 0);
  stmt.Step();
}

void DatabaseWriter::WriteImage(const DatabaseImage& image) {
  CheckOpen();
  Statement stmt(db_, path_,
                 "INSERT INTO images(image_id, name, camera_id, prior_qw, prior_qx, prior_qy, "
                 "prior_qz, prior_tx, prior_ty, prior_tz) VALUES(?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  stmt.BindInt64(1, image.image_id);
  stmt.BindText(2, image.name);
  stmt.BindInt64(3, image.camera_id);
  for (int i = 4; i <= 10; ++i) stmt.BindNull(i);
  if (image.position_prior) {
    if (image.position_prior->coordinate_system != PriorCoordinateSystem::kWGS84) {
      throw Error(path_ + ": image " + image.name +
                  ": the COLMAP 3.8 schema stores only WGS84 position priors");
    }
    for (int i = 0; i < 3; ++i) stmt.BindDouble(8 + i, image.position_prior->position(i));
  }
  stmt.Step();
}

void DatabaseWriter::WriteKeypoints(uint32_t image_id, const FeatureKeypoints& keypoints) {
  CheckOpen();
  if (keypoints.cols() != 2 && keypoints.cols() != 4 && keypoints.cols() != 6) {
    throw Error(path_ + ": image_id " + std::to_string(image_id) +
                ": keypoints need 2, 4 or 6 "
                "columns, got " +
                std::to_string(keypoints.cols()));
  }
  Statement stmt(db_, path_,
                 "INSERT INTO keypoints(image_id, rows, cols, data) VALUES(?, ?, ?, ?)");
  stmt.BindInt64(1, image_id);
  stmt.BindInt64(2, keypoints.rows());
  stmt.BindInt64(3, keypoints.cols());
  BindMatrix(&stmt, 4, keypoints);
  stmt.Step();
}

void DatabaseWriter::WriteDescriptors(uint32_t image_id, const FeatureDescriptors& descriptors) {
  CheckOpen();
  Statement stmt(db_, path_,
                 "INSERT INTO descriptors(image_id, rows, cols, data) VALUES(?, ?, ?, ?)");
  stmt.BindInt64(1, image_id);
  stmt.BindInt64(2, descriptors.rows());
  stmt.BindInt64(3, descriptors.cols());
  BindMatrix(&stmt, 4, descriptors);
  stmt.Step();
}

void DatabaseWriter::WriteMatches(uint32_t image_id1, uint32_t image_id2,
                                  const FeatureMatches& matches) {
  CheckOpen();
  // Stored with image_id1 < image_id2, as COLMAP does.
  FeatureMatches ordered = matches;
  if (image_id1 > image_id2) ordered.col(0).swap(ordered.col(1));
  Statement stmt(db_, path_, "INSERT INTO matches(pair_id, rows, cols, data) VALUES(?, ?, ?, ?)");
  stmt.BindInt64(1, static_cast<int64_t>(ImagePairToPairId(image_id1, image_id2)));
  stmt.BindInt64(2, ordered.rows());
  stmt.BindInt64(3, 2);
  BindMatrix(&stmt, 4, ordered);
  stmt.Step();
}

void DatabaseWriter::WriteTwoViewGeometry(const TwoViewGeometry& geometry) {
  CheckOpen();
  // COLMAP's Database::WriteTwoViewGeometry: swap to image_id1 < image_id2
  // (which transposes F and E and inverts H), store matrices row-major and
  // leave them empty when there are no inliers.
  FeatureMatches inliers = geometry.inlier_matches;
  Eigen::Matrix3d F = geometry.F, E = geometry.E, H = geometry.H;
  if (geometry.image_id1 > geometry.image_id2) {
    inliers.col(0).swap(inliers.col(1));
    F.transposeInPlace();
    E.transposeInPlace();
    H = H.inverse().eval();
  }
  using RowMajor3d = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
  const RowMajor3d F_rows = F, E_rows = E, H_rows = H;
  const Eigen::Vector4d qvec(1, 0, 0, 0);
  const Eigen::Vector3d tvec = Eigen::Vector3d::Zero();
  Statement stmt(db_, path_,
                 "INSERT INTO two_view_geometries(pair_id, rows, cols, data, config, F, E, H, "
                 "qvec, tvec) VALUES(?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  stmt.BindInt64(1,
                 static_cast<int64_t>(ImagePairToPairId(geometry.image_id1, geometry.image_id2)));
  stmt.BindInt64(2, inliers.rows());
  stmt.BindInt64(3, 2);
  BindMatrix(&stmt, 4, inliers);
  stmt.BindInt64(5, static_cast<int>(geometry.config));
  if (inliers.rows() > 0) {
    BindMatrix(&stmt, 6, F_rows);
    BindMatrix(&stmt, 7, E_rows);
    BindMatrix(&stmt, 8, H_rows);
    BindMatrix(&stmt, 9, qvec);
    BindMatrix(&stmt, 10, tvec);
  } else {
    for (int i = 6; i <= 10; ++i) stmt.BindNull(i);
  }
  stmt.Step();
}

void DatabaseWriter::Commit() {
  CheckOpen();
  sqlite::Exec(db_, path_, "COMMIT");
  if (sqlite3_close(db_) != SQLITE_OK) throw Error(path_ + ": cannot close database");
  db_ = nullptr;
  const std::string temp_path = TempPath(path_);
  std::error_code ec;
  if (std::filesystem::exists(path_, ec)) {
    RemoveDatabaseFiles(temp_path);
    throw Error(path_ + ": appeared while writing; not overwritten");
  }
  std::filesystem::rename(temp_path, path_, ec);
  if (ec) {
    RemoveDatabaseFiles(temp_path);
    throw Error(path_ + ": cannot rename finished database into place: " + ec.message());
  }
}

}  // namespace deepaat
