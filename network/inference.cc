#include "network/inference.h"

#include <Eigen/Geometry>

#include "network/cpu_threads.h"
#include "network/model.h"
#include "network/tensors.h"
#include "network/weights.h"

namespace deepaat {

struct Network::Impl {
  DeepAATModel model{nullptr};
  WeightsMetadata metadata;
};

Network::Network(const NetworkOptions& options, const std::string& weights_path)
    : options_(options), impl_(std::make_unique<Impl>()) {
  impl_->model = LoadWeights(weights_path, &impl_->metadata);
  impl_->model->eval();
}

Network::~Network() = default;
Network::Network(Network&&) noexcept = default;
Network& Network::operator=(Network&&) noexcept = default;

std::string Network::Describe() const { return impl_->model->options().Describe(); }

ClusterPrediction Network::Predict(const ClusterInput& input, int num_threads) const {
  SetCpuThreads(num_threads);
  c10::InferenceMode inference_mode;
  const ModelInput model_input = ToModelInput(input, impl_->metadata.descriptor_scale);
  const ModelOutput output = impl_->model->forward(model_input);

  ClusterPrediction prediction;
  prediction.inlier_threshold = options_.inlier_threshold;
  const torch::Tensor scores = torch::sigmoid(output.logits).contiguous();
  prediction.inlier_scores.assign(scores.data_ptr<float>(),
                                  scores.data_ptr<float>() + scores.numel());
  const torch::Tensor quats = output.quats.to(torch::kFloat64).contiguous();
  const torch::Tensor offsets = output.offsets.to(torch::kFloat64).contiguous();
  const double* q = quats.data_ptr<double>();
  const double* d = offsets.data_ptr<double>();
  for (size_t m = 0; m < input.NumCameras(); ++m) {
    Eigen::Vector4d qvec(q[4 * m], q[4 * m + 1], q[4 * m + 2], q[4 * m + 3]);
    qvec.normalize();
    if (qvec[0] < 0) qvec = -qvec;
    prediction.qvecs.push_back(qvec);
    prediction.rotations.push_back(
        Eigen::Quaterniond(qvec[0], qvec[1], qvec[2], qvec[3]).toRotationMatrix());
    const Eigen::Vector3d offset(d[3 * m], d[3 * m + 1], d[3 * m + 2]);
    const GpsNormalization& normalization = input.gps_normalization;
    prediction.centers.push_back(
        normalization.Denormalize(normalization.Normalize(input.gps_enu[m]) + offset));
  }
  return prediction;
}

}  // namespace deepaat
