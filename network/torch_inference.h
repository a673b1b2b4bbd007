#pragma once
// The DeepAAT network's forward pass on the libtorch model (torch_model.h):
// the reference implementation. The mapper does not run it: `deepaat
// mapper` and `deepaat predict` run the torch-free pass (native_network.h).
// The tests use this one as the reference the native pass must match
// (tests/network/native_network_test.cc) and to check weights files;
// deepaat_bench_network (network/tools) times the two passes side by side.
//
//   TorchNetwork network(NetworkOptions{}, DefaultWeightsPath());
//   ClusterInput input = BuildClusterInput(scene, image_indices);
//   ClusterPrediction prediction = network.Predict(input, /*num_threads=*/2);
//   // prediction.inlier_scores[i] belongs to input.observations[i], i.e. to
//   // scene.tracks[obs.track_index].observations[obs.observation_index].
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "network/pose_network.h"

namespace deepaat {

class TorchNetwork : public PoseNetwork {
 public:
  // Throws deepaat::Error naming the file if it is missing, corrupt, of
  // another format version, or its tensors do not match its architecture.
  TorchNetwork(const NetworkOptions& options, const std::string& weights_path);
  ~TorchNetwork() override;
  TorchNetwork(TorchNetwork&&) noexcept;
  TorchNetwork& operator=(TorchNetwork&&) noexcept;

  ClusterPrediction Predict(const ClusterInput& input, int num_threads) const override;
  std::string Describe() const override;

  const NetworkOptions& options() const { return options_; }

 private:
  struct Impl;
  NetworkOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace deepaat
