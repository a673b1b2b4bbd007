#pragma once
// Test fixtures: rewrites a COLMAP 3.8 database (as `colmap feature_extractor`
// 3.8 writes it, GPS in images.prior_tx/ty/tz) into the layout of a later
// COLMAP. The tables follow the CREATE TABLE statements of
// src/colmap/scene/database.cc at tags 3.10, 3.11.0, 3.12.0 and
// src/colmap/scene/database_sqlite.cc at 4.1.1 (the enums: PosePrior::
// CoordinateSystem in src/colmap/geometry/pose_prior.h, SensorType in
// src/colmap/util/types.h, FeatureExtractorType in src/colmap/feature/types.h,
// all at 4.1.1). Rows other than the GPS, rig and frame ones are kept as
// they are, so every layout holds the same cameras, images, keypoints,
// descriptors and matches.
#include <sqlite3.h>

#include <Eigen/Core>
#include <filesystem>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "colmap_ext/database.h"
#include "tests/colmap_ext/colmap_ext_test_util.h"

namespace deepaat::test {

struct LayoutOptions {
  // The priors' coordinate_system and, for CARTESIAN, the function that
  // turns each (lat, lon, alt) into the position written.
  int coordinate_system = 0;  // WGS84
  std::function<Eigen::Vector3d(const Eigen::Vector3d&)> position_transform;
  // position_covariance of every prior (>= 3.11); NaN as COLMAP writes for EXIF.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Constant(std::numeric_limits<double>::quiet_NaN());
  int descriptor_type = 0;  // 4.x descriptors.type: SIFT
  // >= 3.12: the second image gets a camera of its own and that camera
  // joins the first image's rig as a second sensor, both images in one frame.
  bool two_camera_rig = false;
};

namespace layout_internal {

inline std::string Blob(const double* values, int count) {
  static const char* const kHex = "0123456789ABCDEF";
  const auto* bytes = reinterpret_cast<const unsigned char*>(values);
  std::string hex = "X'";
  for (size_t i = 0; i < count * sizeof(double); ++i) {
    hex += kHex[bytes[i] >> 4];
    hex += kHex[bytes[i] & 15];
  }
  return hex + "'";
}

struct PriorRow {
  int64_t image_id = 0;
  int64_t camera_id = 0;
  std::optional<Eigen::Vector3d> position;
};

inline std::vector<PriorRow> ReadPriorColumns(const std::string& path) {
  sqlite3* db = nullptr;
  sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr);
  sqlite3_stmt* stmt = nullptr;
  sqlite3_prepare_v2(db,
                     "SELECT image_id, camera_id, prior_tx, prior_ty, prior_tz FROM images "
                     "ORDER BY image_id",
                     -1, &stmt, nullptr);
  std::vector<PriorRow> rows;
  while (sqlite3_step(stmt) == SQLITE_ROW) {
    PriorRow row;
    row.image_id = sqlite3_column_int64(stmt, 0);
    row.camera_id = sqlite3_column_int64(stmt, 1);
    if (sqlite3_column_type(stmt, 2) != SQLITE_NULL) {
      row.position = Eigen::Vector3d(sqlite3_column_double(stmt, 2), sqlite3_column_double(stmt, 3),
                                     sqlite3_column_double(stmt, 4));
    }
    rows.push_back(row);
  }
  sqlite3_finalize(stmt);
  sqlite3_close(db);
  return rows;
}

// images without the 3.8 prior columns (3.10 onwards).
inline std::string NewImagesTable() {
  return "CREATE TABLE images_new (image_id INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL, name "
         "TEXT NOT NULL UNIQUE, camera_id INTEGER NOT NULL, CONSTRAINT image_id_check "
         "CHECK(image_id >= 0 and image_id < 2147483647), FOREIGN KEY(camera_id) REFERENCES "
         "cameras(camera_id));"
         "INSERT INTO images_new SELECT image_id, name, camera_id FROM images;"
         "DROP TABLE images; ALTER TABLE images_new RENAME TO images;"
         "CREATE UNIQUE INDEX index_name ON images(name);";
}

inline std::string RigTables() {
  return "CREATE TABLE rigs (rig_id INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL, ref_sensor_id "
         "INTEGER NOT NULL, ref_sensor_type INTEGER NOT NULL);"
         "CREATE UNIQUE INDEX rig_ref_sensor_assignment ON rigs(ref_sensor_id, ref_sensor_type);"
         "CREATE TABLE rig_sensors (rig_id INTEGER NOT NULL, sensor_id INTEGER NOT NULL, "
         "sensor_type INTEGER NOT NULL, sensor_from_rig BLOB, FOREIGN KEY(rig_id) REFERENCES "
         "rigs(rig_id) ON DELETE CASCADE);"
         "CREATE UNIQUE INDEX rig_sensor_assignment ON rig_sensors(sensor_id, sensor_type);"
         "CREATE TABLE frames (frame_id INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL, rig_id "
         "INTEGER NOT NULL, FOREIGN KEY(rig_id) REFERENCES rigs(rig_id) ON DELETE CASCADE);"
         "CREATE TABLE frame_data (frame_id INTEGER NOT NULL, data_id INTEGER NOT NULL, "
         "sensor_id INTEGER NOT NULL, sensor_type INTEGER NOT NULL, FOREIGN KEY(frame_id) "
         "REFERENCES frames(frame_id) ON DELETE CASCADE);"
         "CREATE UNIQUE INDEX frame_sensor_assignment ON frame_data(data_id, sensor_type);";
}

inline std::string PosePriorsTable(DatabaseLayout layout) {
  switch (layout) {
    case DatabaseLayout::kColmap310:
      return "CREATE TABLE pose_priors (image_id INTEGER PRIMARY KEY NOT NULL, position BLOB, "
             "coordinate_system INTEGER NOT NULL, FOREIGN KEY(image_id) REFERENCES "
             "images(image_id) ON DELETE CASCADE);";
    case DatabaseLayout::kColmap311:
    case DatabaseLayout::kColmap312:
      return "CREATE TABLE pose_priors (image_id INTEGER PRIMARY KEY NOT NULL, position BLOB, "
             "coordinate_system INTEGER NOT NULL, position_covariance BLOB, FOREIGN "
             "KEY(image_id) REFERENCES images(image_id) ON DELETE CASCADE);";
    case DatabaseLayout::kColmap40:
      return "CREATE TABLE pose_priors (pose_prior_id INTEGER PRIMARY KEY NOT NULL, corr_data_id "
             "INTEGER NOT NULL, corr_sensor_id INTEGER NOT NULL, corr_sensor_type INTEGER NOT "
             "NULL, position BLOB, position_covariance BLOB, gravity BLOB, coordinate_system "
             "INTEGER NOT NULL);"
             "CREATE UNIQUE INDEX pose_prior_data_assignment ON pose_priors(corr_data_id, "
             "corr_sensor_id, corr_sensor_type);";
    case DatabaseLayout::kColmap38:
      break;
  }
  return "";
}

// COLMAP 4 keeps the extractor type as the second column.
inline std::string DescriptorsWithType(int type) {
  return "CREATE TABLE descriptors_new (image_id INTEGER PRIMARY KEY NOT NULL, type INTEGER NOT "
         "NULL, rows INTEGER NOT NULL, cols INTEGER NOT NULL, data BLOB, FOREIGN KEY(image_id) "
         "REFERENCES images(image_id) ON DELETE CASCADE);"
         "INSERT INTO descriptors_new SELECT image_id, " +
         std::to_string(type) +
         ", rows, cols, data FROM descriptors;"
         "DROP TABLE descriptors; ALTER TABLE descriptors_new RENAME TO descriptors;";
}

// PRAGMA user_version as COLMAP's MakeDatabaseVersionNumber sets it.
inline int UserVersion(DatabaseLayout layout) {
  switch (layout) {
    case DatabaseLayout::kColmap310:
      return 3100000;
    case DatabaseLayout::kColmap311:
      return 3110000;
    case DatabaseLayout::kColmap312:
      return 3120000;
    case DatabaseLayout::kColmap40:
      return 4010100;
    case DatabaseLayout::kColmap38:
      break;
  }
  return 0;
}

}  // namespace layout_internal

// Copies `source` (a 3.8 database) to `target` in `layout`.
inline void ConvertDatabaseLayout(const std::string& source, const std::string& target,
                                  DatabaseLayout layout, const LayoutOptions& options = {}) {
  using namespace layout_internal;
  std::filesystem::copy_file(source, target);
  if (layout == DatabaseLayout::kColmap38) return;
  std::vector<PriorRow> rows = ReadPriorColumns(source);
  const bool rigs = layout >= DatabaseLayout::kColmap312;
  std::string sql =
      "PRAGMA foreign_keys = OFF; BEGIN;" + NewImagesTable() + PosePriorsTable(layout);
  if (rigs && options.two_camera_rig && rows.size() >= 2) {
    // A copy of the second image's camera for it alone.
    sql +=
        "INSERT INTO cameras(model, width, height, params, prior_focal_length) SELECT model, "
        "width, height, params, prior_focal_length FROM cameras WHERE camera_id = " +
        std::to_string(rows[1].camera_id) + ";";
    sql += "UPDATE images SET camera_id = (SELECT MAX(camera_id) FROM cameras) WHERE image_id = " +
           std::to_string(rows[1].image_id) + ";";
  }
  if (rigs) sql += RigTables();
  if (layout == DatabaseLayout::kColmap40) sql += DescriptorsWithType(options.descriptor_type);
  ExecSql(target, sql + "COMMIT;");
  sql = "BEGIN;";
  if (rigs) {
    // One rig per camera (rig id = camera id) and one frame per image
    // (frame id = image id), as COLMAP 4's feature_extractor makes them.
    sql += "INSERT INTO rigs SELECT camera_id, camera_id, 0 FROM cameras;";
    sql += "INSERT INTO frames SELECT image_id, camera_id FROM images;";
    sql += "INSERT INTO frame_data SELECT image_id, image_id, camera_id, 0 FROM images;";
    if (options.two_camera_rig && rows.size() >= 2) {
      const std::string first = std::to_string(rows[0].image_id);
      const std::string second = std::to_string(rows[1].image_id);
      const double sensor_from_rig[7] = {1, 0, 0, 0, 0.1, 0, 0};
      sql += "DELETE FROM rigs WHERE rig_id = (SELECT camera_id FROM images WHERE image_id = " +
             second + ");";
      sql +=
          "INSERT INTO rig_sensors SELECT (SELECT camera_id FROM images WHERE image_id = " + first +
          "), camera_id, 0, " + Blob(sensor_from_rig, 7) +
          " FROM images WHERE image_id = " + second + ";";
      sql += "DELETE FROM frames WHERE frame_id = " + second + ";";
      sql += "UPDATE frame_data SET frame_id = " + first + " WHERE data_id = " + second + ";";
    }
  }
  int64_t pose_prior_id = 0;
  for (const PriorRow& row : rows) {
    if (!row.position) continue;
    const Eigen::Vector3d position =
        options.position_transform ? options.position_transform(*row.position) : *row.position;
    const std::string system = std::to_string(options.coordinate_system);
    const std::string covariance = Blob(options.covariance.data(), 9);
    const std::string id = std::to_string(row.image_id);
    switch (layout) {
      case DatabaseLayout::kColmap310:
        sql += "INSERT INTO pose_priors VALUES (" + id + ", " + Blob(position.data(), 3) + ", " +
               system + ");";
        break;
      case DatabaseLayout::kColmap311:
      case DatabaseLayout::kColmap312:
        sql += "INSERT INTO pose_priors VALUES (" + id + ", " + Blob(position.data(), 3) + ", " +
               system + ", " + covariance + ");";
        break;
      case DatabaseLayout::kColmap40: {
        const double gravity[3] = {0, 0, 1};
        sql += "INSERT INTO pose_priors VALUES (" + std::to_string(++pose_prior_id) + ", " + id +
               ", (SELECT camera_id FROM images WHERE image_id = " + id + "), 0, " +
               Blob(position.data(), 3) + ", " + covariance + ", " + Blob(gravity, 3) + ", " +
               system + ");";
        break;
      }
      case DatabaseLayout::kColmap38:
        break;
    }
  }
  sql += "PRAGMA user_version = " + std::to_string(UserVersion(layout)) + "; COMMIT;";
  ExecSql(target, sql);
}

}  // namespace deepaat::test
