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

  // Throws InvalidOptionError (colmap_ext/util/option_check.h) naming the
  // first field with a bad value.
  void Check() const;
};

Scene LoadScene(const Database& database, const SceneLoaderOptions& options);

// GPS priors in local ENU: WGS84 priors around their mean (lat, lon, alt)
// as origin; Cartesian priors (pose_priors, COLMAP >= 3.10) stay in their
// own frame (EnuFrame::Cartesian()). Mixing both is an Error. Covariances
// are kept when positive definite.
struct GpsEnu {
  EnuFrame frame;
  std::unordered_map<uint32_t, Eigen::Vector3d> positions;    // image_id -> ENU
  std::unordered_map<uint32_t, Eigen::Matrix3d> covariances;  // image_id -> m^2
  size_t num_missing = 0;                                     // images without a prior
  std::string first_missing;                                  // name of one of them
  size_t num_covariance_nan = 0;                              // priors without a covariance (NaN)
  size_t num_covariance_not_pd = 0;                           // finite but not positive definite
};
GpsEnu ConvertGpsToEnu(const std::vector<DatabaseImage>& images, const std::string& db_path);

}  // namespace deepaat
