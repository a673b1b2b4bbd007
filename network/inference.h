#pragma once
// The trained DeepAAT network as the mapper uses it: load a weights file
// once, then per cluster get inlier scores for every observation and a pose
// for every image. Torch stays behind this header.
//
//   Network network(NetworkOptions{}, "network/weights/deepaat_default.pt");
//   ClusterInput input = BuildClusterInput(scene, image_indices);
//   ClusterPrediction prediction = network.Predict(input);
//   // prediction.inlier_scores[i] belongs to input.observations[i], i.e. to
//   // scene.tracks[obs.track_index].observations[obs.observation_index].
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "network/cluster.h"

namespace deepaat {

struct NetworkOptions {
  int num_threads = 2;           // SetCpuThreads (cpu_threads.h)
  float inlier_threshold = 0.5f;  // tau: inlier iff score > tau
};

struct ClusterPrediction {
  std::vector<float> inlier_scores;        // [nnz] sigmoid, order of ClusterInput::observations
  std::vector<Eigen::Matrix3d> rotations;  // [M] world->camera (X_c = R X_w + t)
  std::vector<Eigen::Vector4d> qvecs;      // [M] same rotation, (w, x, y, z), w >= 0
  std::vector<Eigen::Vector3d> centers;    // [M] camera centres in the scene's ENU frame
  float inlier_threshold = 0.5f;

  bool IsInlier(size_t observation) const {
    return inlier_scores[observation] > inlier_threshold;
  }
  // t = -R c, for COLMAP's image pose.
  Eigen::Vector3d Translation(size_t camera) const { return -rotations[camera] * centers[camera]; }
};

class Network {
 public:
  // Throws deepaat::Error naming the file if it is missing, corrupt, of
  // another format version, or its tensors do not match its architecture.
  Network(const NetworkOptions& options, const std::string& weights_path);
  ~Network();
  Network(Network&&) noexcept;
  Network& operator=(Network&&) noexcept;

  // Thread-safe for concurrent calls is NOT promised; call from one thread.
  ClusterPrediction Predict(const ClusterInput& input) const;

  const NetworkOptions& options() const { return options_; }
  // "width=128 depth=3 pe_levels=4 ..." for logs.
  std::string Describe() const;

 private:
  struct Impl;
  NetworkOptions options_;
  std::unique_ptr<Impl> impl_;
};

// The weights shipped with the source tree (absolute path baked in at build
// time: DEEPAAT_SOURCE_DIR/network/weights/deepaat_default.pt).
std::string DefaultWeightsPath();

}  // namespace deepaat
