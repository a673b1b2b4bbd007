#include "mapper/io/model_writer.h"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <filesystem>
#include <unordered_map>

#include "colmap_ext/util/error.h"
#include "mapper/io/sparse_model_conversion.h"
#include "mapper/sfm/similarity_alignment.h"

namespace deepaat {
namespace fs = std::filesystem;

OutputFrame OutputFrameFromName(const std::string& name) {
  if (name == "ENU" || name == "enu") return OutputFrame::kEnu;
  if (name == "ECEF" || name == "ecef") return OutputFrame::kEcef;
  throw Error("unknown output frame '" + name + "' (expected ENU or ECEF)");
}

void CheckOutputPath(const std::string& output_path) {
  std::error_code ec;
  if (!fs::is_directory(output_path, ec)) {
    throw Error("output path " + output_path + " is not an existing folder (create it first)");
  }
  if (fs::exists(fs::path(output_path) / "0", ec)) {
    throw Error("output path " + output_path + " already holds a model folder 0 (remove it or " +
                "choose another --output_path)");
  }
}

void CheckModelWriterOptions(const ModelWriterOptions& options, const EnuFrame& frame) {
  if (options.frame == OutputFrame::kEcef && frame.is_cartesian()) {
    throw Error(
        "--DeepAAT.output_frame ECEF: the GPS priors are CARTESIAN (the database's own "
        "frame, no geodetic origin); write the model in that frame (ENU) instead");
  }
  if (options.write_rigs_and_frames && options.format != ModelFormat::kBinary) {
    throw Error(
        "rigs.bin and frames.bin are binary files: use --output_type BIN with "
        "--DeepAAT.write_rigs_frames 1");
  }
}

void SetFramesFromScene(const Scene& scene, Reconstruction* model) {
  std::unordered_map<uint32_t, const SceneImage*> scene_images;
  for (const SceneImage& image : scene.images) scene_images[image.image_id] = &image;
  for (Image& image : model->images) {
    const auto it = scene_images.find(image.image_id);
    if (it == scene_images.end()) continue;
    image.frame_id = it->second->frame_id;
    image.rig_id = it->second->rig_id;
  }
}

namespace {

constexpr const char* kStagingPrefix = ".deepaat_partial_";

// Staging folders of runs killed while writing (SIGKILL skips the cleanup):
// those whose process is gone.
void RemoveStaleStagingFolders(const fs::path& output_path) {
  std::error_code ec;
  for (const fs::directory_entry& entry : fs::directory_iterator(output_path, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(kStagingPrefix, 0) != 0) continue;
    const std::string pid_text = name.substr(std::string(kStagingPrefix).size());
    if (pid_text.empty() || pid_text.find_first_not_of("0123456789") != std::string::npos) continue;
    const pid_t pid = static_cast<pid_t>(std::stoll(pid_text));
    if (pid != ::getpid() && ::kill(pid, 0) != 0 && errno == ESRCH) fs::remove_all(entry, ec);
  }
}

}  // namespace

std::vector<std::string> WriteModels(const std::vector<Reconstruction>& models,
                                     const EnuFrame& frame, const std::string& output_path,
                                     const ModelWriterOptions& options) {
  RemoveStaleStagingFolders(output_path);
  const fs::path staging = fs::path(output_path) / (kStagingPrefix + std::to_string(::getpid()));
  std::error_code ec;
  fs::remove_all(staging, ec);
  fs::create_directories(staging, ec);
  if (ec) throw Error("cannot create " + staging.string() + ": " + ec.message());
  std::vector<std::string> written;
  try {
    std::vector<fs::path> targets;
    for (size_t k = 0; k < models.size(); ++k) {
      targets.push_back(fs::path(output_path) / std::to_string(k));
      if (fs::exists(targets.back())) {
        throw Error("output folder " + targets.back().string() + " already exists");
      }
    }
    // Every model first, then the renames: an interruption leaves either
    // no model or (within the microseconds of the renames) the first ones.
    for (size_t k = 0; k < models.size(); ++k) {
      const fs::path folder = staging / std::to_string(k);
      fs::create_directories(folder);
      Reconstruction model = models[k];
      model.rigs_and_frames = options.write_rigs_and_frames;
      if (options.frame == OutputFrame::kEcef) {
        Sim3 enu_to_ecef;
        enu_to_ecef.R = frame.EnuToEcefRotation();
        enu_to_ecef.t = frame.EnuToEcef(Eigen::Vector3d::Zero());
        TransformModel(enu_to_ecef, &model);
        WriteModel(ToSparseModel(model), folder.string(), options.format);
      } else {
        WriteModel(ToSparseModel(model), folder.string(), options.format);
        frame.Write((folder / "origin.txt").string());
      }
    }
    for (size_t k = 0; k < models.size(); ++k) {
      fs::rename(staging / std::to_string(k), targets[k]);  // atomic on one file system
      written.push_back(targets[k].string());
    }
  } catch (const fs::filesystem_error& error) {
    fs::remove_all(staging, ec);
    throw Error(std::string("writing the model failed: ") + error.what());
  } catch (...) {
    fs::remove_all(staging, ec);
    throw;
  }
  fs::remove_all(staging, ec);
  return written;
}

}  // namespace deepaat
