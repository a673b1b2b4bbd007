// The torch module's entry point (torch_module.h).
#include "network/inference.h"
#include "network/torch_module.h"
#include "network/train_command.h"

namespace deepaat {
namespace {

std::unique_ptr<PoseNetwork> LoadNetwork(const NetworkOptions& options,
                                         const std::string& weights_path) {
  return std::make_unique<Network>(options, weights_path);
}

}  // namespace
}  // namespace deepaat

extern "C" __attribute__((visibility("default"))) const deepaat::TorchModule*
deepaat_torch_module() {
  static const deepaat::TorchModule module{deepaat::LoadNetwork, deepaat::RunTrainCommand};
  return &module;
}
