#pragma once
// The network's libtorch half as a run-time module (libdeepaat_torch.so:
// training, `deepaat train`, `deepaat convert_weights`). libtorch is large
// and its static initialisers slow every process start (docs/network.md):
// `deepaat` does not link it, and only these two commands load it (the
// mapper's forward pass is native_network.h). A build without libtorch
// (-DDEEPAAT_WITH_TORCH=OFF) has no module; LoadTorchModule says so.

namespace deepaat {

// What the module provides; its entry point kTorchModuleEntry returns a
// static instance.
struct TorchModule {
  // `deepaat train` (network/train_command.cc).
  int (*run_train)(int argc, char** argv);
  // `deepaat convert_weights` (network/convert_weights_command.cc).
  int (*run_convert_weights)(int argc, char** argv);
};

constexpr const char* kTorchModuleEntry = "deepaat_torch_module";

// Loads the module once per process; later and concurrent calls wait for
// the first. Looked for in PREFIX/lib/deepaat/ of the running executable,
// then where the build put it. deepaat::Error with the path and the
// loader's message if it cannot be loaded.
const TorchModule& LoadTorchModule();

}  // namespace deepaat
