// `deepaat train` and `deepaat convert_weights` forwarded to the run-time
// torch module (network/torch_module.h), which holds the commands
// (network/train_command.cc, network/convert_weights_command.cc).
#include "mapper/cli/commands.h"
#include "network/torch_module.h"

namespace deepaat {

int RunTrain(int argc, char** argv) { return LoadTorchModule().run_train(argc, argv); }

int RunConvertWeights(int argc, char** argv) {
  return LoadTorchModule().run_convert_weights(argc, argv);
}

}  // namespace deepaat
