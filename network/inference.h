#pragma once
// The trained DeepAAT network (libtorch): load a weights file once, then
// per cluster get inlier scores for every observation and a pose for every
// image. Torch stays behind this header; the mapper reaches it through the
// torch module (torch_module.h), training and the tests directly.
//
//   Network network(NetworkOptions{}, "network/weights/deepaat_default.pt");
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

class Network : public PoseNetwork {
 public:
  // Throws deepaat::Error naming the file if it is missing, corrupt, of
  // another format version, or its tensors do not match its architecture.
  Network(const NetworkOptions& options, const std::string& weights_path);
  ~Network() override;
  Network(Network&&) noexcept;
  Network& operator=(Network&&) noexcept;

  ClusterPrediction Predict(const ClusterInput& input, int num_threads) const override;
  std::string Describe() const override;

  const NetworkOptions& options() const { return options_; }

 private:
  struct Impl;
  NetworkOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace deepaat
