#pragma once
// The DeepAAT network's forward pass without libtorch (docs/network.md,
// "Inference"): the architecture a weights file of format 3 describes,
// evaluated on OpenBLAS sgemm and the kernels of native_ops.h. This is what
// `deepaat mapper` and `deepaat predict` run; libtorch's (torch_inference.h)
// stays for training and as the reference the equivalence tests compare with.
//
//   NativeNetwork network(NetworkOptions{}, DefaultWeightsPath());
//   ClusterPrediction prediction = network.Predict(input, /*num_threads=*/2);
#include <memory>
#include <string>
#include <vector>

#include "network/pose_network.h"
#include "network/weights_file.h"

namespace deepaat {

// The network's raw outputs, as libtorch's ModelOutput holds them.
struct NativeOutput {
  std::vector<float> logits;   // [nnz]
  std::vector<float> quats;    // [M x 4] unit (w, x, y, z), sign as predicted
  std::vector<float> six_d;    // [M x 6] instead, raw, for rotation_output 6d
  std::vector<float> offsets;  // [M x 3] normalised, mean-free
};

class NativeNetwork : public PoseNetwork {
 public:
  // Throws deepaat::Error naming the file (ReadWeightsFile's checks).
  NativeNetwork(const NetworkOptions& options, const std::string& weights_path);
  NativeNetwork(const NetworkOptions& options, const WeightsFile& weights);
  ~NativeNetwork() override;

  ClusterPrediction Predict(const ClusterInput& input, int num_threads) const override;
  std::string Describe() const override;
  // The forward pass alone. Concurrent calls are safe.
  NativeOutput Forward(const ClusterInput& input, int num_threads) const;

  struct Layers;
  struct Buffers;

 private:
  class BufferPool;
  NetworkOptions options_;
  ModelOptions architecture_;
  float descriptor_scale_ = 1.0f / 128;
  std::unique_ptr<const Layers> layers_;
  std::unique_ptr<BufferPool> pool_;
};

}  // namespace deepaat
