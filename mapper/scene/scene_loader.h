#pragma once
// Database -> Scene: cameras, images, keypoints, GPS (WGS84 -> ENU), verified
// pairs, tracks and (optionally) the descriptors of tracked keypoints.
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "colmap_ext/database.h"
#include "mapper/scene/scene.h"

namespace deepaat {

struct SceneLoaderOptions {
  // COLMAP's Mapper.min_num_matches: pairs with fewer inliers are ignored.
  int min_num_matches = 15;
  // If non-empty, only these image names are loaded (COLMAP image_list_path).
  std::vector<std::string> image_names;
  bool load_descriptors = true;
  // Every image must have a GPS prior; otherwise deepaat::Error says so.
  bool require_gps = true;
};

Scene LoadScene(const Database& database, const SceneLoaderOptions& options);

// GPS priors in local ENU: WGS84 priors around their mean (lat, lon, alt)
// as origin; Cartesian priors (pose_priors, COLMAP >= 3.10) are taken as
// local metric coordinates (origin (0, 0, 0)). Mixing both is an Error.
struct GpsEnu {
  EnuFrame frame;
  std::unordered_map<uint32_t, Eigen::Vector3d> positions;  // image_id -> ENU
  size_t num_missing = 0;                                     // images without a prior
  std::string first_missing;                                  // name of one of them
};
GpsEnu ConvertGpsToEnu(const std::vector<DatabaseImage>& images, const std::string& db_path);

}  // namespace deepaat
