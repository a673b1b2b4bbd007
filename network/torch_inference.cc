#include "network/torch_inference.h"

#include "network/tensors.h"
#include "network/torch_model.h"
#include "network/torch_threads.h"
#include "network/torch_weights.h"

namespace deepaat {

struct TorchNetwork::Impl {
  DeepAATModel model{nullptr};
  WeightsMetadata metadata;
};

TorchNetwork::TorchNetwork(const NetworkOptions& options, const std::string& weights_path)
    : options_(options), impl_(std::make_unique<Impl>()) {
  impl_->model = LoadWeights(weights_path, &impl_->metadata);
  impl_->model->eval();
}

TorchNetwork::~TorchNetwork() = default;
TorchNetwork::TorchNetwork(TorchNetwork&&) noexcept = default;
TorchNetwork& TorchNetwork::operator=(TorchNetwork&&) noexcept = default;

std::string TorchNetwork::Describe() const { return impl_->model->options().Describe(); }

ClusterPrediction TorchNetwork::Predict(const ClusterInput& input, int num_threads) const {
  SetTorchThreads(num_threads);
  c10::InferenceMode inference_mode;
  const ModelInput model_input = ToModelInput(input, impl_->metadata.descriptor_scale);
  const ModelOutput output = impl_->model->forward(model_input);

  const torch::Tensor scores = torch::sigmoid(output.logits).contiguous();
  const RotationOutput kind = impl_->model->options().rotation_output;
  const torch::Tensor rotations =
      (kind == RotationOutput::kSixD ? output.six_d : output.quats).contiguous();
  const torch::Tensor offsets = output.offsets.contiguous();
  return MakeClusterPrediction(
      input, options_,
      std::vector<float>(scores.data_ptr<float>(), scores.data_ptr<float>() + scores.numel()), kind,
      std::vector<float>(rotations.data_ptr<float>(),
                         rotations.data_ptr<float>() + rotations.numel()),
      std::vector<float>(offsets.data_ptr<float>(), offsets.data_ptr<float>() + offsets.numel()));
}

}  // namespace deepaat
