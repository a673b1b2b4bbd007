#pragma once
// The DeepAAT network as the mapper sees it, without torch: options, the
// per-cluster prediction, and the interface both forward passes provide:
// the torch-free one the mapper runs (native_network.h) and libtorch's
// (torch_inference.h), the reference of the equivalence tests.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "network/cluster.h"
#include "network/rotation_representation.h"

namespace deepaat {

struct NetworkOptions {
  float inlier_threshold = 0.5f;  // tau: inlier iff score > tau
};

struct ClusterPrediction {
  std::vector<float> inlier_scores;        // [nnz] sigmoid, order of ClusterInput::observations
  std::vector<Eigen::Matrix3d> rotations;  // [M] world->camera (X_c = R X_w + t)
  std::vector<Eigen::Vector4d> qvecs;      // [M] same rotation, (w, x, y, z), w >= 0
  std::vector<Eigen::Vector3d> centers;    // [M] camera centres in the scene's ENU frame
  float inlier_threshold = 0.5f;

  bool IsInlier(size_t observation) const { return inlier_scores[observation] > inlier_threshold; }
  // t = -R c, for COLMAP's image pose.
  Eigen::Vector3d Translation(size_t camera) const { return -rotations[camera] * centers[camera]; }
};

class PoseNetwork {
 public:
  virtual ~PoseNetwork() = default;
  // One forward pass on num_threads threads.
  // Concurrent calls from different threads are safe.
  virtual ClusterPrediction Predict(const ClusterInput& input, int num_threads) const = 0;
  // "width=128 depth=3 pe_levels=4 ..." for logs.
  virtual std::string Describe() const = 0;
};

// The prediction from a forward pass's raw outputs (shared by both
// forward passes): scores as given, rotations [M x RotationOutputSize]
// through RotationFromNetworkOutput (qvecs with w >= 0), centres = GPS +
// normalised offsets [M x 3] taken back to ENU.
ClusterPrediction MakeClusterPrediction(const ClusterInput& input, const NetworkOptions& options,
                                        std::vector<float> inlier_scores,
                                        RotationOutput rotation_output,
                                        const std::vector<float>& rotations,
                                        const std::vector<float>& offsets);

// The weights shipped with the source tree (absolute path baked in at build
// time: DEEPAAT_SOURCE_DIR/network/weights/deepaat_default.weights).
std::string DefaultWeightsPath();

}  // namespace deepaat
