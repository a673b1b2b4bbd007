#include "mapper/scene/scene_loader.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <sstream>
#include <unordered_map>
#include <unordered_set>

#include "colmap_ext/util/error.h"
#include "colmap_ext/util/logging.h"
#include "colmap_ext/util/option_check.h"
#include "mapper/scene/tracks.h"

namespace deepaat {
namespace {

std::vector<DatabaseImage> SelectImages(const Database& database,
                                        const SceneLoaderOptions& options) {
  std::vector<DatabaseImage> images = database.ReadAllImages();
  if (options.image_names.empty()) return images;
  const std::unordered_set<std::string> wanted(options.image_names.begin(),
                                               options.image_names.end());
  std::vector<DatabaseImage> selected;
  for (DatabaseImage& image : images) {
    if (wanted.count(image.name)) selected.push_back(std::move(image));
  }
  if (selected.size() != wanted.size()) {
    std::unordered_set<std::string> found;
    for (const DatabaseImage& image : selected) found.insert(image.name);
    std::string missing;
    for (const std::string& name : options.image_names) {
      if (!found.count(name)) {
        missing = name;
        break;
      }
    }
    throw Error(database.path() + ": " + std::to_string(wanted.size() - found.size()) + " of the " +
                std::to_string(wanted.size()) + " listed images are not in the database (e.g. '" +
                missing + "')");
  }
  return selected;
}

// Descriptor rows of the tracked keypoints, grouped by image (each image's
// descriptors are read once).
void LoadTrackedDescriptors(const Database& database, Scene* scene) {
  const size_t num_images = scene->images.size();
  std::vector<size_t> count(num_images + 1, 0);
  for (const Track& track : scene->tracks) {
    for (const TrackObservation& obs : track.observations) ++count[obs.image_index + 1];
  }
  for (size_t i = 0; i < num_images; ++i) count[i + 1] += count[i];
  scene->descriptors.resize(static_cast<Eigen::Index>(count.back()), 128);
  scene->descriptor_rows.assign(scene->tracks.size(), {});
  // (track, observation) per image, in row order.
  std::vector<std::pair<uint32_t, uint32_t>> slots(count.back());
  std::vector<size_t> next(count.begin(), count.end() - 1);
  for (size_t t = 0; t < scene->tracks.size(); ++t) {
    const Track& track = scene->tracks[t];
    scene->descriptor_rows[t].resize(track.observations.size());
    for (size_t k = 0; k < track.observations.size(); ++k) {
      const size_t row = next[track.observations[k].image_index]++;
      scene->descriptor_rows[t][k] = static_cast<uint32_t>(row);
      slots[row] = {static_cast<uint32_t>(t), static_cast<uint32_t>(k)};
    }
  }
  for (size_t i = 0; i < num_images; ++i) {
    if (count[i + 1] == count[i]) continue;
    const SceneImage& image = scene->images[i];
    const FeatureDescriptors descriptors = database.ReadDescriptors(image.image_id);
    if (static_cast<size_t>(descriptors.rows()) != image.keypoints.size()) {
      throw Error(database.path() + ": image '" + image.name + "' has " +
                  std::to_string(image.keypoints.size()) + " keypoints but " +
                  std::to_string(descriptors.rows()) + " descriptors");
    }
    for (size_t row = count[i]; row < count[i + 1]; ++row) {
      const auto [t, k] = slots[row];
      scene->descriptors.row(static_cast<Eigen::Index>(row)) =
          descriptors.row(scene->tracks[t].observations[k].point2D_idx);
    }
  }
}

bool HasPrior(const DatabaseImage& image) {
  const auto& prior = image.position_prior;
  return prior && prior->position.allFinite() &&
         prior->coordinate_system != PriorCoordinateSystem::kUndefined;
}

bool IsPositiveDefinite(const Eigen::Matrix3d& covariance) {
  if (!covariance.isApprox(covariance.transpose(), 1e-9)) return false;
  Eigen::LLT<Eigen::Matrix3d> llt(covariance);
  return llt.info() == Eigen::Success;
}

void AddCovariance(const DatabaseImage& image, GpsEnu* gps) {
  const PositionPrior& prior = *image.position_prior;
  if (!prior.HasCovariance()) {
    ++gps->num_covariance_nan;
  } else if (!IsPositiveDefinite(prior.covariance)) {
    ++gps->num_covariance_not_pd;
  } else {
    gps->covariances[image.image_id] = prior.covariance;
  }
}

// One line: how many priors weigh by their covariance, and why the others
// fall back to the sigma (EXIF GPS has no covariance: all NaN is normal).
void LogCovariances(const GpsEnu& gps) {
  if (gps.covariances.empty() && gps.num_covariance_not_pd == 0) return;
  std::ostringstream line;
  line << "GPS priors: " << gps.covariances.size() << " weighted by their "
       << "position_covariance; " << gps.num_covariance_nan << " without one (NaN) and "
       << gps.num_covariance_not_pd << " not positive definite use --DeepAAT.gps_prior_sigma_m";
  if (gps.num_covariance_nan + gps.num_covariance_not_pd > 0) {
    LOG(WARNING) << line.str();
  } else {
    LOG(INFO) << line.str();
  }
}

// Multi-camera rigs (COLMAP >= 3.12): DeepAAT has no rig constraint; each
// camera of the rig is reconstructed as a camera of its own.
void LogRigs(const Database& database) {
  for (const DatabaseRig& rig : database.ReadAllRigs()) {
    if (rig.camera_ids.size() < 2) continue;
    std::string ids;
    for (const uint32_t id : rig.camera_ids) ids += (ids.empty() ? "" : ", ") + std::to_string(id);
    LOG(WARNING) << "Rig " << rig.rig_id << " has " << rig.camera_ids.size() << " cameras (" << ids
                 << "): each is mapped as its own camera, without the rig's relative poses";
  }
}

}  // namespace

GpsEnu ConvertGpsToEnu(const std::vector<DatabaseImage>& images, const std::string& db_path) {
  GpsEnu gps;
  size_t num_wgs84 = 0, num_cartesian = 0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const DatabaseImage& image : images) {
    if (!HasPrior(image)) {
      if (gps.num_missing++ == 0) gps.first_missing = image.name;
    } else if (image.position_prior->coordinate_system == PriorCoordinateSystem::kWGS84) {
      ++num_wgs84;
      mean += image.position_prior->position;
    } else {
      ++num_cartesian;
    }
  }
  if (num_wgs84 > 0 && num_cartesian > 0) {
    throw Error(db_path + ": GPS priors mix WGS84 (" + std::to_string(num_wgs84) +
                " images) and Cartesian (" + std::to_string(num_cartesian) +
                " images) coordinate systems");
  }
  if (num_wgs84 > 0) {
    mean /= static_cast<double>(num_wgs84);
    gps.frame = EnuFrame(mean.x(), mean.y(), mean.z());
  } else if (num_cartesian > 0) {
    gps.frame = EnuFrame::Cartesian();
  }
  for (const DatabaseImage& image : images) {
    if (!HasPrior(image)) continue;
    const PositionPrior& prior = *image.position_prior;
    gps.positions[image.image_id] = prior.coordinate_system == PriorCoordinateSystem::kWGS84
                                        ? gps.frame.Wgs84ToEnu(prior.position)
                                        : prior.position;
    AddCovariance(image, &gps);
  }
  return gps;
}

namespace {

// The cameras, validated; returns each camera id's index.
std::unordered_map<uint32_t, size_t> ReadCameras(const Database& database, Scene* scene) {
  scene->cameras = database.ReadAllCameras();
  std::unordered_map<uint32_t, size_t> camera_index;
  for (size_t i = 0; i < scene->cameras.size(); ++i) {
    scene->cameras[i].Validate();
    camera_index[scene->cameras[i].camera_id] = i;
  }
  return camera_index;
}

// The selected images with their keypoints, in the order given.
void ReadImages(const Database& database, const std::vector<DatabaseImage>& db_images,
                const std::unordered_map<uint32_t, size_t>& camera_index, Scene* scene) {
  scene->images.resize(db_images.size());
  for (size_t i = 0; i < db_images.size(); ++i) {
    const DatabaseImage& db_image = db_images[i];
    SceneImage& image = scene->images[i];
    image.image_id = db_image.image_id;
    image.name = db_image.name;
    image.camera_id = db_image.camera_id;
    const auto camera = camera_index.find(db_image.camera_id);
    if (camera == camera_index.end()) {
      throw Error(database.path() + ": image '" + db_image.name + "' refers to camera_id " +
                  std::to_string(db_image.camera_id) + ", which is not in the cameras table");
    }
    image.camera_index = camera->second;
    image.frame_id = db_image.frame_id;
    image.rig_id = db_image.rig_id;
    const FeatureKeypoints keypoints = database.ReadKeypoints(db_image.image_id);
    image.keypoints.resize(static_cast<size_t>(keypoints.rows()));
    for (Eigen::Index k = 0; k < keypoints.rows(); ++k) {
      image.keypoints[static_cast<size_t>(k)] = Eigen::Vector2d(keypoints(k, 0), keypoints(k, 1));
    }
  }
}

// The images' GPS priors in the scene's ENU frame (and their covariances).
void AttachGps(const Database& database, const std::vector<DatabaseImage>& db_images,
               const SceneLoaderOptions& options, Scene* scene) {
  GpsEnu gps = ConvertGpsToEnu(db_images, database.path());
  if (gps.num_missing > 0 && options.require_gps) {
    throw Error(database.path() + ": " + std::to_string(gps.num_missing) + " of " +
                std::to_string(db_images.size()) + " images have no GPS prior (e.g. '" +
                gps.first_missing +
                "'); DeepAAT needs a position for every image: geotagged images (EXIF GPS, "
                "read by colmap feature_extractor into images.prior_tx/ty/tz) or pose_priors "
                "rows");
  }
  scene->enu_frame = gps.frame;
  for (SceneImage& image : scene->images) {
    const auto it = gps.positions.find(image.image_id);
    if (it == gps.positions.end()) continue;
    image.has_gps = true;
    image.gps_enu = it->second;
    const auto covariance = gps.covariances.find(image.image_id);
    image.has_gps_covariance = covariance != gps.covariances.end();
    if (image.has_gps_covariance) image.gps_covariance = covariance->second;
  }
  LogCovariances(gps);
}

// The verified pairs between selected images with enough inliers; returns
// their inlier matches in the same order.
std::vector<FeatureMatches> ReadPairs(const Database& database, const SceneLoaderOptions& options,
                                      const std::unordered_map<uint32_t, uint32_t>& image_index,
                                      Scene* scene) {
  std::vector<FeatureMatches> pair_matches;
  for (TwoViewGeometry& geometry : database.ReadTwoViewGeometries()) {
    if (geometry.inlier_matches.rows() < options.min_num_matches) continue;
    const auto it1 = image_index.find(geometry.image_id1);
    const auto it2 = image_index.find(geometry.image_id2);
    if (it1 == image_index.end() || it2 == image_index.end()) continue;
    ImagePair pair;
    pair.image_index1 = it1->second;
    pair.image_index2 = it2->second;
    pair.num_inliers = static_cast<uint32_t>(geometry.inlier_matches.rows());
    pair.config = geometry.config;
    pair.E = geometry.E;
    pair.H = geometry.H;
    scene->image_pairs.push_back(pair);
    pair_matches.push_back(std::move(geometry.inlier_matches));
  }
  return pair_matches;
}

}  // namespace

Scene LoadScene(const Database& database, const SceneLoaderOptions& options) {
  Scene scene;
  const std::unordered_map<uint32_t, size_t> camera_index = ReadCameras(database, &scene);
  const std::vector<DatabaseImage> db_images = SelectImages(database, options);
  ReadImages(database, db_images, camera_index, &scene);
  AttachGps(database, db_images, options, &scene);
  LogRigs(database);
  std::unordered_map<uint32_t, uint32_t> image_index;
  std::vector<size_t> num_keypoints;
  for (size_t i = 0; i < scene.images.size(); ++i) {
    image_index[scene.images[i].image_id] = static_cast<uint32_t>(i);
    num_keypoints.push_back(scene.images[i].keypoints.size());
  }
  std::vector<FeatureMatches> pair_matches = ReadPairs(database, options, image_index, &scene);

  TrackBuilderOptions track_options;
  track_options.min_num_matches = options.min_num_matches;
  TrackBuilderStats stats;
  scene.tracks = BuildTracks(num_keypoints, scene.image_pairs, pair_matches, track_options, &stats);
  std::vector<FeatureMatches>().swap(pair_matches);
  LOG(INFO) << "Scene: " << scene.images.size() << " images, " << scene.cameras.size()
            << " cameras, " << scene.image_pairs.size() << " verified pairs, "
            << scene.tracks.size() << " tracks (" << scene.NumObservations() << " observations; "
            << stats.num_conflicting_tracks << " conflicting components split)";

  if (options.load_descriptors) LoadTrackedDescriptors(database, &scene);
  return scene;
}

void SceneLoaderOptions::Check() const {
  CheckOption(min_num_matches >= 0, min_num_matches, "min_num_matches", ">= 0");
}

}  // namespace deepaat
