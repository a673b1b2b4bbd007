#include "network/pose_network.h"

#include <filesystem>
#include <fstream>

#include "colmap_ext/error.h"

namespace deepaat {

void CheckWeightsArchive(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throw Error(path + ": weights file not found");
  char magic[4] = {};
  std::ifstream(path, std::ios::binary).read(magic, sizeof(magic));
  if (std::string(magic, sizeof(magic)) != std::string("PK\x03\x04", 4)) {
    throw Error(path + ": corrupt or not a torch archive (cannot read weights)");
  }
}

std::string DefaultWeightsPath() {
  return std::string(DEEPAAT_NETWORK_WEIGHTS_DIR) + "/deepaat_default.pt";
}

}  // namespace deepaat
