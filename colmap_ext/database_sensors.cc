// The tables COLMAP added after 3.9: pose_priors (3.10; position_covariance
// 3.11; keyed by sensor data in 4.0), rigs / rig_sensors / frames /
// frame_data (3.12). Layouts as created in src/colmap/scene/database.cc at
// tags 3.10, 3.11.0, 3.12.0 and src/colmap/scene/database_sqlite.cc at
// 3.13.0, 4.0.0, 4.1.1; every id they hold is checked against its table.
#include <sqlite3.h>

#include <cmath>
#include <cstring>
#include <map>
#include <set>

#include "colmap_ext/database.h"
#include "colmap_ext/sqlite_util.h"
#include "colmap_ext/util/error.h"

namespace deepaat {
namespace {

using sqlite::Statement;

SensorType ParseSensorType(int64_t value, const std::string& path, const std::string& where) {
  if (value == static_cast<int>(SensorType::kCamera)) return SensorType::kCamera;
  if (value == static_cast<int>(SensorType::kImu)) return SensorType::kImu;
  throw Error(path + ": " + where + ": unknown sensor type " + std::to_string(value) +
              " (COLMAP's SensorType: 0 CAMERA, 1 IMU)");
}

std::set<uint32_t> CameraIds(sqlite3* db, const std::string& path) {
  Statement stmt(db, path, "SELECT camera_id FROM cameras");
  std::set<uint32_t> ids;
  while (stmt.Step()) ids.insert(static_cast<uint32_t>(stmt.ColumnInt64(0)));
  return ids;
}

// rigs + rig_sensors: every rig with its camera sensors (reference first).
std::map<uint32_t, DatabaseRig> ReadRigTables(sqlite3* db, const std::string& path) {
  const std::set<uint32_t> camera_ids = CameraIds(db, path);
  std::map<uint32_t, DatabaseRig> rigs;
  const auto add_sensor = [&](DatabaseRig* rig, int64_t sensor_id, int64_t sensor_type,
                              const std::string& where) {
    if (ParseSensorType(sensor_type, path, where) == SensorType::kImu) {
      ++rig->num_imus;
      return;
    }
    if (!camera_ids.count(static_cast<uint32_t>(sensor_id))) {
      throw Error(path + ": " + where + ": camera " + std::to_string(sensor_id) +
                  " is not in the cameras table");
    }
    rig->camera_ids.push_back(static_cast<uint32_t>(sensor_id));
  };
  Statement rig_stmt(db, path, "SELECT rig_id, ref_sensor_id, ref_sensor_type FROM rigs");
  while (rig_stmt.Step()) {
    DatabaseRig rig;
    rig.rig_id = static_cast<uint32_t>(rig_stmt.ColumnInt64(0));
    add_sensor(&rig, rig_stmt.ColumnInt64(1), rig_stmt.ColumnInt64(2),
               "table rigs, rig_id " + std::to_string(rig.rig_id));
    rigs[rig.rig_id] = rig;
  }
  Statement sensor_stmt(db, path,
                        "SELECT rig_id, sensor_id, sensor_type FROM rig_sensors ORDER BY rowid");
  while (sensor_stmt.Step()) {
    const int64_t rig_id = sensor_stmt.ColumnInt64(0);
    const std::string where = "table rig_sensors, rig_id " + std::to_string(rig_id);
    const auto rig = rigs.find(static_cast<uint32_t>(rig_id));
    if (rig == rigs.end()) throw Error(path + ": " + where + ": no such rig in table rigs");
    add_sensor(&rig->second, sensor_stmt.ColumnInt64(1), sensor_stmt.ColumnInt64(2), where);
  }
  return rigs;
}

std::map<uint32_t, uint32_t> ReadFrameRigs(sqlite3* db, const std::string& path,
                                           const std::map<uint32_t, DatabaseRig>& rigs) {
  std::map<uint32_t, uint32_t> frame_rigs;
  Statement stmt(db, path, "SELECT frame_id, rig_id FROM frames");
  while (stmt.Step()) {
    const uint32_t frame_id = static_cast<uint32_t>(stmt.ColumnInt64(0));
    const uint32_t rig_id = static_cast<uint32_t>(stmt.ColumnInt64(1));
    if (!rigs.count(rig_id)) {
      throw Error(path + ": table frames, frame_id " + std::to_string(frame_id) + ": rig " +
                  std::to_string(rig_id) + " is not in table rigs");
    }
    frame_rigs[frame_id] = rig_id;
  }
  return frame_rigs;
}

bool RigHasCamera(const DatabaseRig& rig, uint32_t camera_id) {
  for (const uint32_t id : rig.camera_ids) {
    if (id == camera_id) return true;
  }
  return false;
}

// position (3 doubles) and position_covariance (9 doubles, or NULL / empty
// for none) blobs; the coordinate system column. nullopt = no prior
// (UNDEFINED system or NaN position, as COLMAP writes for "none").
std::optional<PositionPrior> ReadPriorColumns(const Statement& stmt, int position_col,
                                              int covariance_col, int system_col,
                                              const std::string& path, const std::string& where) {
  PositionPrior prior;
  size_t num_bytes = 0;
  const void* data = stmt.ColumnBlob(position_col, &num_bytes);
  if (num_bytes != 3 * sizeof(double)) {
    throw Error(path + ": " + where + ": position blob has " + std::to_string(num_bytes) +
                " bytes, expected 24");
  }
  std::memcpy(prior.position.data(), data, num_bytes);
  if (covariance_col >= 0) {
    data = stmt.ColumnBlob(covariance_col, &num_bytes);
    if (num_bytes != 0 && num_bytes != 9 * sizeof(double)) {
      throw Error(path + ": " + where + ": position_covariance blob has " +
                  std::to_string(num_bytes) + " bytes, expected 72 (or none)");
    }
    if (num_bytes > 0) std::memcpy(prior.covariance.data(), data, num_bytes);
  }
  const int64_t system = stmt.ColumnInt64(system_col);
  if (system == static_cast<int>(PriorCoordinateSystem::kUndefined)) return std::nullopt;
  if (system != static_cast<int>(PriorCoordinateSystem::kWGS84) &&
      system != static_cast<int>(PriorCoordinateSystem::kCartesian)) {
    throw Error(path + ": " + where + ": unknown coordinate_system " + std::to_string(system) +
                " (COLMAP's: -1 UNDEFINED, 0 WGS84, 1 CARTESIAN)");
  }
  prior.coordinate_system = static_cast<PriorCoordinateSystem>(system);
  if (!prior.position.allFinite()) return std::nullopt;
  return prior;
}

}  // namespace

std::vector<DatabaseRig> Database::ReadAllRigs() const {
  std::vector<DatabaseRig> rigs;
  if (!HasRigTables()) return rigs;
  for (auto& [rig_id, rig] : ReadRigTables(db_, path_)) rigs.push_back(std::move(rig));
  return rigs;
}

std::map<uint32_t, Database::CameraFrame> Database::ReadCameraFrames() const {
  const std::map<uint32_t, DatabaseRig> rigs = ReadRigTables(db_, path_);
  const std::map<uint32_t, uint32_t> frame_rigs = ReadFrameRigs(db_, path_, rigs);
  std::map<uint32_t, CameraFrame> camera_frames;
  Statement stmt(db_, path_, "SELECT frame_id, data_id, sensor_id, sensor_type FROM frame_data");
  while (stmt.Step()) {
    CameraFrame frame;
    frame.frame_id = static_cast<uint32_t>(stmt.ColumnInt64(0));
    const int64_t data_id = stmt.ColumnInt64(1);
    const int64_t sensor_id = stmt.ColumnInt64(2);
    const std::string where = "table frame_data, frame_id " + std::to_string(frame.frame_id) +
                              ", data_id " + std::to_string(data_id);
    const auto rig = frame_rigs.find(frame.frame_id);
    if (rig == frame_rigs.end()) throw Error(path_ + ": " + where + ": no such frame in frames");
    frame.rig_id = rig->second;
    if (ParseSensorType(stmt.ColumnInt64(3), path_, where) != SensorType::kCamera) continue;
    frame.camera_id = static_cast<uint32_t>(sensor_id);
    if (!RigHasCamera(rigs.at(frame.rig_id), frame.camera_id)) {
      throw Error(path_ + ": " + where + ": camera " + std::to_string(sensor_id) +
                  " is not a sensor of the frame's rig " + std::to_string(frame.rig_id));
    }
    if (!camera_frames.emplace(static_cast<uint32_t>(data_id), frame).second) {
      throw Error(path_ + ": " + where + ": image (data) id in more than one frame");
    }
  }
  return camera_frames;
}

std::map<uint32_t, PositionPrior> Database::ReadPosePriors(
    const std::map<uint32_t, CameraFrame>& camera_frames) const {
  std::map<uint32_t, PositionPrior> priors;
  const auto add = [&](uint32_t image_id, const std::optional<PositionPrior>& prior,
                       const std::string& where) {
    if (priors.count(image_id)) {
      throw Error(path_ + ": " + where + ": a second prior for image (data) id " +
                  std::to_string(image_id));
    }
    if (prior) priors[image_id] = *prior;
  };
  if (layout_ != DatabaseLayout::kColmap40) {
    const bool has_covariance = layout_ != DatabaseLayout::kColmap310;
    Statement stmt(db_, path_,
                   std::string("SELECT image_id, position, coordinate_system") +
                       (has_covariance ? ", position_covariance" : "") + " FROM pose_priors");
    while (stmt.Step()) {
      const uint32_t image_id = static_cast<uint32_t>(stmt.ColumnInt64(0));
      const std::string where = "table pose_priors, image_id " + std::to_string(image_id);
      add(image_id, ReadPriorColumns(stmt, 1, has_covariance ? 3 : -1, 2, path_, where), where);
    }
    return priors;
  }
  // 4.x: a prior belongs to one sensor's data; a camera's data id is an image
  // id, found through frame_data.
  Statement stmt(db_, path_,
                 "SELECT pose_prior_id, corr_data_id, corr_sensor_id, corr_sensor_type, position, "
                 "position_covariance, coordinate_system FROM pose_priors");
  while (stmt.Step()) {
    const int64_t data_id = stmt.ColumnInt64(1), sensor_id = stmt.ColumnInt64(2);
    const std::string where =
        "table pose_priors, pose_prior_id " + std::to_string(stmt.ColumnInt64(0));
    if (ParseSensorType(stmt.ColumnInt64(3), path_, where) != SensorType::kCamera) {
      throw Error(path_ + ": " + where + ": a prior of IMU " + std::to_string(sensor_id) +
                  "; DeepAAT reads camera (image) position priors only");
    }
    const auto frame = camera_frames.find(static_cast<uint32_t>(data_id));
    if (frame == camera_frames.end() || frame->second.camera_id != sensor_id) {
      throw Error(path_ + ": " + where + ": corr_data_id " + std::to_string(data_id) +
                  " of camera " + std::to_string(sensor_id) + " has no frame_data row");
    }
    add(static_cast<uint32_t>(data_id), ReadPriorColumns(stmt, 4, 5, 6, path_, where), where);
  }
  return priors;
}

}  // namespace deepaat
