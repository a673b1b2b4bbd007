#pragma once
// The network's input for one cluster of images, built from a Scene: the
// tracks restricted to the cluster (>= min_track_length observations inside
// it), each observation's undistorted K^-1 coordinates and SIFT descriptor,
// and the cluster's GPS normalised from GPS only. Plain data (no torch), so
// the mapper can build and inspect it without the torch headers.
#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "mapper/scene/scene.h"

namespace deepaat {

struct ClusterOptions {
  int min_track_length = 2;  // observations inside the cluster
  // > 0: keep a random subset of this many eligible tracks (training uses it
  // to fit a step into the CPU budget), drawn with subsample_seed.
  size_t max_tracks = 0;
  uint64_t subsample_seed = 0;
  int num_threads = 1;  // undistorting the observations' keypoints
};

// One observation (m, n) of the cluster, and where it came from in the scene.
struct ClusterObservation {
  uint32_t camera = 0;             // cluster-local camera m (into image_indices)
  uint32_t point = 0;              // cluster-local point n (into track_indices)
  uint32_t track_index = 0;        // into Scene::tracks
  uint32_t observation_index = 0;  // into Scene::tracks[track_index].observations
};

// Similarity taking GPS ENU to the network's normalised frame:
// x_norm = (x_enu - centre) / scale.
struct GpsNormalization {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double scale = 1.0;
  Eigen::Vector3d Normalize(const Eigen::Vector3d& enu) const { return (enu - centre) / scale; }
  Eigen::Vector3d Denormalize(const Eigen::Vector3d& x) const { return x * scale + centre; }
};

struct ClusterInput {
  std::vector<uint32_t> image_indices;  // camera m -> Scene::images index
  std::vector<uint32_t> track_indices;  // point n -> Scene::tracks index
  // Camera-major: grouped by camera (BuildClusterInput also sorts by point
  // within a camera; nothing relies on that).
  std::vector<ClusterObservation> observations;
  std::vector<float> measurements;  // [nnz x 2] row-major: K^-1 undistorted (x/z, y/z)
  // SIFT descriptors as stored (uint8), not copied (on a large block they
  // were a fifth of the network's working memory): observation i's is row
  // descriptor_rows[i] of a [rows x 128] row-major table the input does not
  // own: the Scene's (BuildClusterInput; the scene outlives the input), or
  // one kept in descriptor_storage (SetDescriptors).
  const uint8_t* descriptor_table = nullptr;
  std::vector<uint32_t> descriptor_rows;  // [nnz]
  std::shared_ptr<const std::vector<uint8_t>> descriptor_storage;
  std::vector<Eigen::Vector3d> gps_enu;  // [M]: GPS of camera m in the scene's ENU
  GpsNormalization gps_normalization;    // from gps_enu only: mean, max distance

  size_t NumCameras() const { return image_indices.size(); }
  size_t NumPoints() const { return track_indices.size(); }
  size_t NumObservations() const { return observations.size(); }

  const uint8_t* Descriptor(size_t i) const {
    return descriptor_table + 128 * static_cast<size_t>(descriptor_rows[i]);
  }
  // The [nnz x 128] descriptors in observation order (a copy).
  std::vector<uint8_t> CopyDescriptors() const;
  // An input's own table: observation i gets row i of `rows` ([nnz x 128]).
  void SetDescriptors(std::vector<uint8_t> rows);
};

// GPS-only normalisation: centre = mean, scale = max distance to the centre
// (1 if all positions coincide), both over the positions that are not gross
// outliers (farther than 2.5x the median distance from the coordinate-wise
// median; from 5 positions on), so one wrong fix does not drag them. On a
// cluster without such a fix: the plain mean and max distance.
GpsNormalization ComputeGpsNormalization(const std::vector<Eigen::Vector3d>& gps_enu);

// Throws deepaat::Error if an image has no GPS, an index is out of range, or
// the scene has no descriptors loaded.
ClusterInput BuildClusterInput(const Scene& scene, const std::vector<uint32_t>& image_indices,
                               const ClusterOptions& options = ClusterOptions());

}  // namespace deepaat
