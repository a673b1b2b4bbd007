#pragma once
// Read-only access to a COLMAP database (3.8 schema, and the >= 3.10
// pose_priors table for GPS). The file is opened with SQLITE_OPEN_READONLY
// (and as immutable unless a non-empty -wal file shows an active writer):
// nothing here writes to the user's database or creates files beside it.
// Blob sizes are checked against their rows x cols; a mismatch is a
// deepaat::Error naming the file, table and image / image pair.
#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "colmap_ext/camera_models.h"

struct sqlite3;

namespace deepaat {

// Keypoints as stored: N rows of 2, 4 or 6 floats; columns 0, 1 are x, y.
using FeatureKeypoints =
    Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using FeatureDescriptors =
    Eigen::Matrix<uint8_t, Eigen::Dynamic, 128, Eigen::RowMajor>;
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

// Where a GPS prior came from. COLMAP 3.8 stores EXIF latitude, longitude,
// altitude in images.prior_tx/ty/tz; >= 3.10 stores a pose_priors row.
enum class PriorCoordinateSystem : int { kUnknown = -1, kWGS84 = 0, kCartesian = 1 };

struct PositionPrior {
  // WGS84: (latitude deg, longitude deg, altitude m); Cartesian: (x, y, z).
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  PriorCoordinateSystem coordinate_system = PriorCoordinateSystem::kWGS84;
};

struct DatabaseImage {
  uint32_t image_id = 0;
  std::string name;
  uint32_t camera_id = 0;
  std::optional<PositionPrior> position_prior;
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
  std::vector<DatabaseImage> ReadAllImages() const;  // sorted by image_id
  // Empty matrix (0 rows) if the image has no keypoints / descriptors row.
  FeatureKeypoints ReadKeypoints(uint32_t image_id) const;
  FeatureDescriptors ReadDescriptors(uint32_t image_id) const;
  std::vector<ImagePairMatches> ReadAllMatches() const;
  std::vector<TwoViewGeometry> ReadTwoViewGeometries() const;
  size_t NumImages() const;
  size_t NumMatchedPairs() const;  // rows of two_view_geometries with rows > 0
  bool HasPosePriorsTable() const { return has_pose_priors_table_; }

 private:
  std::string path_;
  sqlite3* db_ = nullptr;
  bool has_pose_priors_table_ = false;
  bool has_image_prior_columns_ = false;  // COLMAP 3.8 images.prior_tx/ty/tz
};

}  // namespace deepaat
