#pragma once
// Read-only access to a COLMAP database in any layout from 3.8 to 4.1
// (DatabaseLayout; detected from the tables' columns, docs/formats.md). The file is opened with
// SQLITE_OPEN_READONLY (and as immutable unless a non-empty -wal file shows an active writer):
// nothing here writes to the user's database or creates files beside it.
// Blob sizes are checked against their rows x cols; a mismatch is a
// deepaat::Error naming the file, table and image / image pair.
#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "colmap_ext/camera_models.h"

struct sqlite3;

namespace deepaat {

// Keypoints as stored: N rows of 2, 4 or 6 floats; columns 0, 1 are x, y.
using FeatureKeypoints = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using FeatureDescriptors = Eigen::Matrix<uint8_t, Eigen::Dynamic, 128, Eigen::RowMajor>;
// Each row: (point2D_idx in image1, point2D_idx in image2).
using FeatureMatches = Eigen::Matrix<uint32_t, Eigen::Dynamic, 2, Eigen::RowMajor>;

constexpr uint64_t kMaxNumImages = 2147483647;
uint64_t ImagePairToPairId(uint32_t image_id1, uint32_t image_id2);
void PairIdToImagePair(uint64_t pair_id, uint32_t* image_id1, uint32_t* image_id2);

// COLMAP's TwoViewGeometry::ConfigurationType.
enum class TwoViewConfig : int {
  kUndefined = 0,
  kDegenerate = 1,
  kCalibrated = 2,
  kUncalibrated = 3,
  kPlanar = 4,
  kPanoramic = 5,
  kPlanarOrPanoramic = 6,
  kWatermark = 7,
  kMultiple = 8,
};

// The schema generations, each named by the COLMAP releases that write it
// (CREATE TABLE statements in src/colmap/scene/database.cc at tags 3.8-3.12.0,
// src/colmap/scene/database_sqlite.cc at 3.13.0, 4.0.0, 4.1.1).
enum class DatabaseLayout {
  kColmap38,   // 3.8-3.9: GPS in images.prior_tx/ty/tz
  kColmap310,  // 3.10: pose_priors(image_id, position, coordinate_system)
  kColmap311,  // 3.11: pose_priors + position_covariance
  kColmap312,  // 3.12-3.13: + rigs, rig_sensors, frames, frame_data
  kColmap40,   // 4.0-4.1: pose_priors keyed by (corr_data_id, corr_sensor_id,
               // corr_sensor_type), gravity; descriptors.type
};
std::string DatabaseLayoutName(DatabaseLayout layout);  // e.g. "COLMAP 3.12-3.13"

// COLMAP's PosePrior::CoordinateSystem (src/colmap/geometry/pose_prior.h).
// COLMAP 3.8 stores EXIF latitude, longitude, altitude in
// images.prior_tx/ty/tz (WGS84); >= 3.10 stores a pose_priors row.
enum class PriorCoordinateSystem : int { kUndefined = -1, kWGS84 = 0, kCartesian = 1 };

// COLMAP's SensorType (src/colmap/util/types.h, >= 3.12).
enum class SensorType : int { kInvalid = -1, kCamera = 0, kImu = 1 };

struct PositionPrior {
  // WGS84: (latitude deg, longitude deg, altitude m); Cartesian: (x, y, z).
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  PriorCoordinateSystem coordinate_system = PriorCoordinateSystem::kWGS84;
  // position_covariance (>= 3.11), in metres^2 in the local Cartesian frame
  // (east, north, up for WGS84 priors, as COLMAP's pose-prior BA uses it);
  // NaN where none was stored (EXIF has none).
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Constant(std::numeric_limits<double>::quiet_NaN());
  bool HasCovariance() const { return covariance.allFinite(); }
};

struct DatabaseImage {
  uint32_t image_id = 0;
  std::string name;
  uint32_t camera_id = 0;
  std::optional<PositionPrior> position_prior;
  // >= 3.12: the frame (frame_data row) holding the image and its rig; 0 in
  // older layouts, where COLMAP 4 makes one rig per camera and one frame per
  // image (rig id = camera id, frame id = image id).
  uint32_t frame_id = 0;
  uint32_t rig_id = 0;
};

// A rig (>= 3.12) and the camera sensors in it, reference sensor first.
struct DatabaseRig {
  uint32_t rig_id = 0;
  std::vector<uint32_t> camera_ids;
  size_t num_imus = 0;
};

struct TwoViewGeometry {
  uint32_t image_id1 = 0;  // image_id1 < image_id2, as the pair id encodes
  uint32_t image_id2 = 0;
  TwoViewConfig config = TwoViewConfig::kUndefined;
  FeatureMatches inlier_matches;
  Eigen::Matrix3d F = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d E = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
};

struct ImagePairMatches {
  uint32_t image_id1 = 0;
  uint32_t image_id2 = 0;
  FeatureMatches matches;
};

class Database {
 public:
  // Throws deepaat::Error (naming the file) if it is missing, not SQLite,
  // or lacks the COLMAP tables.
  explicit Database(const std::string& path);
  ~Database();
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  const std::string& path() const { return path_; }

  std::vector<Camera> ReadAllCameras() const;
  // Sorted by image_id, with priors and (>= 3.12) frames; checks that the
  // rig and frame tables and pose_priors refer to existing rows.
  std::vector<DatabaseImage> ReadAllImages() const;
  std::vector<DatabaseRig> ReadAllRigs() const;  // empty before 3.12
  // Empty matrix (0 rows) if the image has no keypoints / descriptors row.
  FeatureKeypoints ReadKeypoints(uint32_t image_id) const;
  FeatureDescriptors ReadDescriptors(uint32_t image_id) const;
  std::vector<ImagePairMatches> ReadAllMatches() const;
  std::vector<TwoViewGeometry> ReadTwoViewGeometries() const;
  size_t NumImages() const;
  size_t NumMatchedPairs() const;  // rows of two_view_geometries with rows > 0
  bool HasPosePriorsTable() const { return has_pose_priors_table_; }
  DatabaseLayout layout() const { return layout_; }

  // A camera's frame_data row (>= 3.12): the frame and rig holding an image.
  struct CameraFrame {
    uint32_t frame_id = 0;
    uint32_t rig_id = 0;
    uint32_t camera_id = 0;
  };

 private:
  bool HasRigTables() const { return layout_ >= DatabaseLayout::kColmap312; }
  void DetectLayout(const std::set<std::string>& tables);
  void CheckDescriptorTypes() const;
  // database_sensors.cc: the tables of 3.10 and later. Image (data) id ->
  // prior / frame; every reference to another table is checked.
  std::map<uint32_t, PositionPrior> ReadPosePriors(
      const std::map<uint32_t, CameraFrame>& camera_frames) const;
  std::map<uint32_t, CameraFrame> ReadCameraFrames() const;

  std::string path_;
  sqlite3* db_ = nullptr;
  DatabaseLayout layout_ = DatabaseLayout::kColmap38;
  bool has_pose_priors_table_ = false;
  bool has_image_prior_columns_ = false;  // COLMAP 3.8 images.prior_tx/ty/tz
  bool has_descriptor_type_ = false;      // COLMAP 4 descriptors.type
};

}  // namespace deepaat
