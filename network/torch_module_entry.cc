// The torch module's entry point (torch_module.h).
#include "network/torch_module.h"
#include "network/train_command.h"

extern "C" __attribute__((visibility("default"))) const deepaat::TorchModule*
deepaat_torch_module() {
  static const deepaat::TorchModule module{deepaat::RunTrainCommand,
                                           deepaat::RunConvertWeightsCommand};
  return &module;
}
