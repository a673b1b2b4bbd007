#include "network/torch_module.h"

#include <dlfcn.h>

#include <filesystem>
#include <vector>

#include "colmap_ext/util/error.h"

namespace deepaat {
namespace {

namespace fs = std::filesystem;

constexpr const char* kModuleFileName = "libdeepaat_torch.so";

#ifdef DEEPAAT_TORCH_MODULE_PATH
std::vector<fs::path> CandidatePaths() {
  std::vector<fs::path> paths;
  std::error_code error;
  const fs::path executable = fs::read_symlink("/proc/self/exe", error);
  if (!error) {
    paths.push_back(executable.parent_path().parent_path() / "lib" / "deepaat" / kModuleFileName);
  }
  paths.push_back(DEEPAAT_TORCH_MODULE_PATH);
  return paths;
}

const TorchModule* Load(std::string* error) {
  std::string looked_in;
  for (const fs::path& path : CandidatePaths()) {
    looked_in += (looked_in.empty() ? "" : ", ") + path.string();
    if (!fs::exists(path)) continue;
    // Never closed: libtorch cannot be unloaded safely.
    void* handle = dlopen(path.c_str(), RTLD_LAZY | RTLD_LOCAL);
    if (handle == nullptr) {
      *error = "cannot load the network module " + path.string() + ": " + dlerror();
      return nullptr;
    }
    using Entry = const TorchModule* (*)();
    const auto entry = reinterpret_cast<Entry>(dlsym(handle, kTorchModuleEntry));
    if (entry == nullptr) {
      *error = "network module " + path.string() + " has no entry point " + kTorchModuleEntry;
      return nullptr;
    }
    return entry();
  }
  *error =
      std::string("network module ") + kModuleFileName + " not found (looked in " + looked_in + ")";
  return nullptr;
}
#else
const TorchModule* Load(std::string* error) {
  *error =
      "this build has no libtorch (configured with -DDEEPAAT_WITH_TORCH=OFF): "
      "`deepaat train` and `deepaat convert_weights` need a build with it";
  return nullptr;
}
#endif

}  // namespace

const TorchModule& LoadTorchModule() {
  // A function-local static: initialised once, concurrent callers wait.
  static std::string error;
  static const TorchModule* const module = Load(&error);
  if (module == nullptr) throw Error(error);
  return *module;
}

}  // namespace deepaat
