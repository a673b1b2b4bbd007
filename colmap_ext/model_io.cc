#include "colmap_ext/model_io.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <filesystem>

#include "colmap_ext/binary_io.h"
#include "colmap_ext/model_io_binary.h"
#include "colmap_ext/model_io_text.h"
#include "colmap_ext/rigs_frames_io.h"
#include "colmap_ext/util/error.h"

namespace deepaat {
namespace {

namespace fs = std::filesystem;
using binary::WriteWholeFile;

bool AllExist(const fs::path& dir, const std::string& extension) {
  for (const char* name : {"cameras", "images", "points3D"}) {
    if (!fs::exists(dir / (name + extension))) return false;
  }
  return true;
}

}  // namespace

SparseModel ReadModel(const std::string& dir) {
  const fs::path root(dir);
  if (!fs::is_directory(root)) throw Error(dir + ": model folder not found");
  SparseModel model;
  if (AllExist(root, ".bin")) {
    model.cameras = ReadCamerasBinary((root / "cameras.bin").string());
    model.images = ReadImagesBinary((root / "images.bin").string());
    model.points3D = ReadPoints3DBinary((root / "points3D.bin").string());
    const bool has_rigs = fs::exists(root / "rigs.bin");
    const bool has_frames = fs::exists(root / "frames.bin");
    if (has_rigs != has_frames) {
      throw Error(dir + ": " +
                  (has_rigs ? "rigs.bin without frames.bin" : "frames.bin without rigs.bin") +
                  " (COLMAP 4 writes both)");
    }
    if (has_rigs) {
      ReadRigsAndFramesBinary((root / "rigs.bin").string(), (root / "frames.bin").string(), &model);
    }
  } else if (AllExist(root, ".txt")) {
    model.cameras = ReadCamerasText((root / "cameras.txt").string());
    model.images = ReadImagesText((root / "images.txt").string());
    model.points3D = ReadPoints3DText((root / "points3D.txt").string());
  } else {
    throw Error(dir + ": no COLMAP model (cameras, images, points3D .bin or .txt) in folder");
  }
  model.RebuildIndex();
  return model;
}

ModelFormat ParseModelFormat(const std::string& name) {
  std::string upper = name;
  std::transform(upper.begin(), upper.end(), upper.begin(),
                 [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  if (upper == "BIN") return ModelFormat::kBinary;
  if (upper == "TXT") return ModelFormat::kText;
  throw Error("unknown model format '" + name + "' (expected BIN or TXT)");
}

void WriteModel(const SparseModel& model, const std::string& dir, ModelFormat format) {
  const fs::path root(dir);
  if (!fs::is_directory(root)) throw Error(dir + ": output folder does not exist");
  if (format == ModelFormat::kBinary) {
    WriteWholeFile((root / "cameras.bin").string(), CamerasBinary(model.cameras));
    WriteWholeFile((root / "images.bin").string(), ImagesBinary(model.images));
    WriteWholeFile((root / "points3D.bin").string(), Points3DBinary(model.points3D));
    if (model.rigs_and_frames) {
      WriteWholeFile((root / "rigs.bin").string(), RigsBinary(model));
      WriteWholeFile((root / "frames.bin").string(), FramesBinary(model));
    }
  } else {
    WriteWholeFile((root / "cameras.txt").string(), CamerasText(model.cameras));
    WriteWholeFile((root / "images.txt").string(), ImagesText(model));
    WriteWholeFile((root / "points3D.txt").string(), Points3DText(model));
  }
}

void WriteModelAtomically(const SparseModel& model, const std::string& dir, ModelFormat format) {
  const fs::path target = fs::path(dir).lexically_normal();
  std::error_code ec;
  if (fs::exists(target, ec)) throw Error(dir + ": already exists; not overwriting a model");
  const fs::path parent = target.has_parent_path() ? target.parent_path() : fs::path(".");
  fs::create_directories(parent, ec);
  const fs::path temp =
      parent / ("." + target.filename().string() + ".partial-" + std::to_string(getpid()));
  fs::remove_all(temp, ec);
  if (!fs::create_directory(temp, ec)) {
    throw Error(temp.string() + ": cannot create temporary model folder: " + ec.message());
  }
  try {
    WriteModel(model, temp.string(), format);
    fs::rename(temp, target);
  } catch (const fs::filesystem_error& error) {
    fs::remove_all(temp, ec);
    throw Error(dir + ": cannot move the finished model into place: " + error.what());
  } catch (...) {
    fs::remove_all(temp, ec);
    throw;
  }
}

}  // namespace deepaat
