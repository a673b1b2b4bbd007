// `deepaat database_info --database_path DB`: reads a COLMAP database
// completely (read-only) and prints what the mapper will work with.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <map>
#include <string>

#include "colmap_ext/database.h"
#include "colmap_ext/util/timer.h"
#include "mapper/cli/commands.h"

namespace deepaat {
namespace {

struct DatabaseSummary {
  std::vector<Camera> cameras;
  std::vector<DatabaseImage> images;
  size_t num_images_with_prior = 0;
  std::map<PriorCoordinateSystem, size_t> priors_by_system;
  size_t num_keypoints = 0;
  size_t num_descriptors = 0;
  size_t num_matched_pairs = 0;  // matches rows with at least one match
  size_t num_matches = 0;
  size_t num_verified_pairs = 0;  // two_view_geometries rows with inliers
  size_t num_inlier_matches = 0;
  bool pose_priors_table = false;
  DatabaseLayout layout = DatabaseLayout::kColmap38;
  size_t num_rigs = 0;
  size_t num_multi_camera_rigs = 0;
  size_t num_priors_with_covariance = 0;
};

DatabaseSummary ReadEverything(const std::string& path) {
  const Database database(path);
  DatabaseSummary summary;
  summary.pose_priors_table = database.HasPosePriorsTable();
  summary.layout = database.layout();
  for (const DatabaseRig& rig : database.ReadAllRigs()) {
    ++summary.num_rigs;
    summary.num_multi_camera_rigs += rig.camera_ids.size() > 1;
  }
  summary.cameras = database.ReadAllCameras();
  summary.images = database.ReadAllImages();
  for (const DatabaseImage& image : summary.images) {
    if (image.position_prior) {
      ++summary.num_images_with_prior;
      ++summary.priors_by_system[image.position_prior->coordinate_system];
      summary.num_priors_with_covariance += image.position_prior->HasCovariance();
    }
    summary.num_keypoints += database.ReadKeypoints(image.image_id).rows();
    summary.num_descriptors += database.ReadDescriptors(image.image_id).rows();
  }
  for (const ImagePairMatches& pair : database.ReadAllMatches()) {
    if (pair.matches.rows() == 0) continue;
    ++summary.num_matched_pairs;
    summary.num_matches += pair.matches.rows();
  }
  for (const TwoViewGeometry& geometry : database.ReadTwoViewGeometries()) {
    if (geometry.inlier_matches.rows() == 0) continue;
    ++summary.num_verified_pairs;
    summary.num_inlier_matches += geometry.inlier_matches.rows();
  }
  return summary;
}

const char* PriorSystemName(PriorCoordinateSystem system) {
  switch (system) {
    case PriorCoordinateSystem::kWGS84:
      return "WGS84 lat/lon/alt";
    case PriorCoordinateSystem::kCartesian:
      return "cartesian";
    case PriorCoordinateSystem::kUndefined:
      break;
  }
  return "unknown frame";
}

double PerItem(size_t total, size_t count) { return count == 0 ? 0.0 : double(total) / count; }

}  // namespace

int RunDatabaseInfo(int argc, char** argv) {
  CLI::App app("Reads a COLMAP database completely (read-only) and summarises it", "database_info");
  std::string database_path;
  app.add_option("--database_path", database_path, "COLMAP database (COLMAP 3.8 to 4.1)")
      ->required();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    return app.exit(error);
  }

  // Wall and process CPU time: on a busy machine the wall time mostly
  // measures waiting for a core.
  const Timer timer;
  const std::clock_t cpu_start = std::clock();
  const DatabaseSummary summary = ReadEverything(database_path);
  const double seconds = timer.ElapsedSeconds();
  const double cpu_seconds = double(std::clock() - cpu_start) / CLOCKS_PER_SEC;

  std::cout << "database: " << database_path << "\n";
  std::cout << "layout: " << DatabaseLayoutName(summary.layout) << "\n";
  if (summary.layout >= DatabaseLayout::kColmap312) {
    std::cout << "rigs: " << summary.num_rigs << " (" << summary.num_multi_camera_rigs
              << " with several cameras)\n";
  }
  std::cout << "cameras: " << summary.cameras.size() << "\n";
  for (const Camera& camera : summary.cameras) {
    std::cout << "  camera " << camera.camera_id << ": " << CameraModelName(camera.model) << " "
              << camera.width << "x" << camera.height << ", f " << camera.MeanFocalLength() << " px"
              << (camera.has_prior_focal_length ? " (prior)" : "") << "\n";
  }
  std::cout << "images: " << summary.images.size() << "\n";
  std::cout << "images with GPS prior: " << summary.num_images_with_prior;
  for (const auto& [system, count] : summary.priors_by_system) {
    std::cout << (system == summary.priors_by_system.begin()->first ? " (" : ", ") << count << " "
              << PriorSystemName(system);
  }
  if (!summary.priors_by_system.empty()) std::cout << ")";
  std::cout << " from " << (summary.pose_priors_table ? "pose_priors" : "images.prior_tx/ty/tz");
  if (summary.num_priors_with_covariance > 0) {
    std::cout << ", " << summary.num_priors_with_covariance << " with a position covariance";
  }
  std::cout << "\n";
  char line[256];
  std::snprintf(line, sizeof(line), "keypoints: %zu total, %.1f per image\n", summary.num_keypoints,
                PerItem(summary.num_keypoints, summary.images.size()));
  std::cout << line;
  std::cout << "descriptors: " << summary.num_descriptors << "\n";
  std::snprintf(line, sizeof(line), "matched pairs: %zu (%.1f matches per pair)\n",
                summary.num_matched_pairs, PerItem(summary.num_matches, summary.num_matched_pairs));
  std::cout << line;
  std::snprintf(line, sizeof(line), "verified pairs: %zu (%.1f inliers per pair)\n",
                summary.num_verified_pairs,
                PerItem(summary.num_inlier_matches, summary.num_verified_pairs));
  std::cout << line;
  std::snprintf(line, sizeof(line), "read time: %.3f s (cpu %.3f s)\n", seconds, cpu_seconds);
  std::cout << line;
  return 0;
}

}  // namespace deepaat
