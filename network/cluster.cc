#include "network/cluster.h"

#include <algorithm>
#include <cstring>
#include <numeric>
#include <random>
#include <string>

#include "colmap_ext/util/error.h"
#include "colmap_ext/util/math.h"
#include "colmap_ext/util/threading.h"

namespace deepaat {

namespace {

// The positions that are not gross GPS outliers: at most
// kMaxDistanceOverMedian times the median distance from the coordinate-wise
// median. A uniformly covered cluster's farthest camera is at most 2x the
// median distance (a single strip; 1.4-1.9x for discs and squares), so clean
// clusters keep every position.
constexpr double kMaxDistanceOverMedian = 2.5;

std::vector<Eigen::Vector3d> WithoutGrossOutliers(const std::vector<Eigen::Vector3d>& gps_enu) {
  if (gps_enu.size() < 5) return gps_enu;
  Eigen::Vector3d median;
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<double> coordinates;
    for (const Eigen::Vector3d& x : gps_enu) coordinates.push_back(x[axis]);
    median[axis] = Median(coordinates);
  }
  std::vector<double> distances;
  for (const Eigen::Vector3d& x : gps_enu) distances.push_back((x - median).norm());
  const double limit = kMaxDistanceOverMedian * Median(distances);
  std::vector<Eigen::Vector3d> kept;
  for (size_t i = 0; i < gps_enu.size(); ++i) {
    if (distances[i] <= limit) kept.push_back(gps_enu[i]);
  }
  return kept;
}

}  // namespace

GpsNormalization ComputeGpsNormalization(const std::vector<Eigen::Vector3d>& gps_enu) {
  GpsNormalization normalization;
  if (gps_enu.empty()) return normalization;
  // One wrong fix (an unsettled start, a multipath spike) would move the
  // mean and, worse, set the max distance, squeezing every other camera of
  // the cluster; it is left out of both (its own input is then > 1).
  const std::vector<Eigen::Vector3d> kept = WithoutGrossOutliers(gps_enu);
  for (const Eigen::Vector3d& x : kept) normalization.centre += x;
  normalization.centre /= static_cast<double>(kept.size());
  double max_distance = 0.0;
  for (const Eigen::Vector3d& x : kept) {
    max_distance = std::max(max_distance, (x - normalization.centre).norm());
  }
  normalization.scale = max_distance > 1e-9 ? max_distance : 1.0;
  return normalization;
}

namespace {

// The observations ordered by camera, each camera's in point order: a
// stable counting sort of point-major observations (the order a sort by
// (camera, point) gives, in linear time).
std::vector<ClusterObservation> CameraMajor(const std::vector<ClusterObservation>& by_point,
                                            size_t num_cameras) {
  std::vector<size_t> next(num_cameras + 1, 0);
  for (const ClusterObservation& obs : by_point) ++next[obs.camera + 1];
  for (size_t m = 0; m < num_cameras; ++m) next[m + 1] += next[m];
  std::vector<ClusterObservation> sorted(by_point.size());
  for (const ClusterObservation& obs : by_point) sorted[next[obs.camera]++] = obs;
  return sorted;
}

// The observations' K^-1 coordinates (undistorted) and descriptor rows
// (their keypoint indices checked as the observations were collected).
void SetMeasurements(const Scene& scene, int num_threads, ClusterInput* input) {
  const size_t nnz = input->observations.size();
  input->measurements.resize(2 * nnz);
  input->descriptor_table = scene.descriptors.data();
  input->descriptor_rows.resize(nnz);
  ParallelFor(nnz, num_threads, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      const ClusterObservation& obs = input->observations[i];
      const TrackObservation& track_obs =
          scene.tracks[obs.track_index].observations[obs.observation_index];
      const SceneImage& image = scene.images[track_obs.image_index];
      const Eigen::Vector2d normalized =
          scene.CameraOf(image).ImageToCam(image.keypoints[track_obs.point2D_idx]);
      input->measurements[2 * i] = static_cast<float>(normalized.x());
      input->measurements[2 * i + 1] = static_cast<float>(normalized.y());
      input->descriptor_rows[i] = scene.descriptor_rows[obs.track_index][obs.observation_index];
    }
  });
}

}  // namespace

ClusterInput BuildClusterInput(const Scene& scene, const std::vector<uint32_t>& image_indices,
                               const ClusterOptions& options) {
  if (scene.descriptor_rows.size() != scene.tracks.size()) {
    throw Error("network input: the scene was loaded without descriptors");
  }
  ClusterInput input;
  input.image_indices = image_indices;
  std::vector<int> camera_of_image(scene.images.size(), -1);
  for (size_t m = 0; m < image_indices.size(); ++m) {
    const uint32_t index = image_indices[m];
    if (index >= scene.images.size()) {
      throw Error("network input: image index " + std::to_string(index) + " out of range");
    }
    if (camera_of_image[index] >= 0) {
      throw Error("network input: image index " + std::to_string(index) + " listed twice");
    }
    const SceneImage& image = scene.images[index];
    if (!image.has_gps) throw Error("network input: image " + image.name + " has no GPS prior");
    camera_of_image[index] = static_cast<int>(m);
    input.gps_enu.push_back(image.gps_enu);
  }
  input.gps_normalization = ComputeGpsNormalization(input.gps_enu);

  std::vector<uint32_t> eligible;
  for (size_t t = 0; t < scene.tracks.size(); ++t) {
    int count = 0;
    for (const TrackObservation& obs : scene.tracks[t].observations) {
      count += camera_of_image[obs.image_index] >= 0;
    }
    if (count >= options.min_track_length) eligible.push_back(static_cast<uint32_t>(t));
  }
  if (options.max_tracks > 0 && eligible.size() > options.max_tracks) {
    std::mt19937_64 rng(options.subsample_seed);
    std::shuffle(eligible.begin(), eligible.end(), rng);
    eligible.resize(options.max_tracks);
    std::sort(eligible.begin(), eligible.end());
  }
  std::vector<ClusterObservation> by_point;  // point-major, as the tracks are visited
  for (const uint32_t t : eligible) {
    const std::vector<TrackObservation>& observations = scene.tracks[t].observations;
    const uint32_t point = static_cast<uint32_t>(input.track_indices.size());
    input.track_indices.push_back(static_cast<uint32_t>(t));
    for (size_t k = 0; k < observations.size(); ++k) {
      const int camera = camera_of_image[observations[k].image_index];
      if (camera < 0) continue;
      const SceneImage& image = scene.images[observations[k].image_index];
      if (observations[k].point2D_idx >= image.keypoints.size()) {
        throw Error("network input: keypoint " + std::to_string(observations[k].point2D_idx) +
                    " out of range in image " + image.name);
      }
      by_point.push_back({static_cast<uint32_t>(camera), point, static_cast<uint32_t>(t),
                          static_cast<uint32_t>(k)});
    }
  }
  input.observations = CameraMajor(by_point, image_indices.size());
  SetMeasurements(scene, options.num_threads, &input);
  return input;
}

std::vector<uint8_t> ClusterInput::CopyDescriptors() const {
  std::vector<uint8_t> rows(128 * NumObservations());
  for (size_t i = 0; i < NumObservations(); ++i) std::memcpy(&rows[128 * i], Descriptor(i), 128);
  return rows;
}

void ClusterInput::SetDescriptors(std::vector<uint8_t> rows) {
  if (rows.size() != 128 * NumObservations()) {
    throw Error("network input: " + std::to_string(rows.size()) + " descriptor values for " +
                std::to_string(NumObservations()) + " observations");
  }
  auto storage = std::make_shared<const std::vector<uint8_t>>(std::move(rows));
  descriptor_table = storage->data();
  descriptor_storage = std::move(storage);
  descriptor_rows.resize(NumObservations());
  std::iota(descriptor_rows.begin(), descriptor_rows.end(), 0u);
}

}  // namespace deepaat
