#pragma once
// The network's libtorch half as a run-time module (libdeepaat_torch.so:
// network/inference.h, training, `deepaat train`). libtorch's static
// initialisers cost ~0.4 s at every process start, more than reading,
// track building and clustering of a 50-image block: `deepaat` does not
// link it, only the commands that run the network load it, and the mapper
// loads it on a worker thread while it reads the database.
#include <memory>
#include <string>

#include "network/pose_network.h"

namespace deepaat {

// What the module provides; its entry point kTorchModuleEntry returns a
// static instance.
struct TorchModule {
  // The network with the weights at weights_path (deepaat::Error naming the
  // file if it is missing, corrupt or does not match its architecture).
  std::unique_ptr<PoseNetwork> (*load_network)(const NetworkOptions& options,
                                               const std::string& weights_path);
  // `deepaat train` (network/train_command.cc).
  int (*run_train)(int argc, char** argv);
};

constexpr const char* kTorchModuleEntry = "deepaat_torch_module";

// Loads the module once per process; later and concurrent calls wait for
// the first. Looked for in PREFIX/lib/deepaat/ of the running executable,
// then where the build put it. deepaat::Error with the path and the
// loader's message if it cannot be loaded.
const TorchModule& LoadTorchModule();

}  // namespace deepaat
