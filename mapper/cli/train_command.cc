// `deepaat train`: in the torch module (network/train_command.cc).
#include "mapper/cli/commands.h"
#include "network/torch_module.h"

namespace deepaat {

int RunTrain(int argc, char** argv) { return LoadTorchModule().run_train(argc, argv); }

}  // namespace deepaat
