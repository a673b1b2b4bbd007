#pragma once
// Writing the mapper's models as COLMAP does: OUT/0 the largest, then
// OUT/1, ... (split by mapper/pipeline/model_split.h). Models
// are in local ENU metres with the geodetic origin in OUT/k/origin.txt
// (EnuFrame side file; CARTESIAN for the priors' own frame), or in ECEF on
// request. Every model folder is
// written under a hidden staging folder in OUT and renamed into place, so
// an interrupted run leaves no partial OUT/k.
#include <string>
#include <vector>

#include "colmap_ext/model_io.h"
#include "mapper/scene/enu_frame.h"
#include "mapper/scene/reconstruction.h"
#include "mapper/scene/scene.h"

namespace deepaat {

enum class OutputFrame { kEnu, kEcef };
OutputFrame OutputFrameFromName(const std::string& name);  // "ENU" / "ECEF"

struct ModelWriterOptions {
  ModelFormat format = ModelFormat::kBinary;
  OutputFrame frame = OutputFrame::kEnu;
  // Also rigs.bin and frames.bin as COLMAP 4.1.1 writes them (binary only);
  // COLMAP 4 reads the models without them too.
  bool write_rigs_and_frames = false;
};

// ECEF output needs a geodetic origin, which CARTESIAN priors lack; rigs
// and frames are binary files. deepaat::Error before any work otherwise.
void CheckModelWriterOptions(const ModelWriterOptions& options, const EnuFrame& frame);

// The database's frame and rig of each image (for rigs.bin / frames.bin).
void SetFramesFromScene(const Scene& scene, Reconstruction* model);

// Throws deepaat::Error unless OUT is an existing folder without a model
// folder OUT/0 (checked before any work, so nothing is computed in vain).
void CheckOutputPath(const std::string& output_path);

// Writes models[k] to OUT/k (converted to ECEF if asked), plus origin.txt:
// all of them in the staging folder OUT/.deepaat_partial_PID, then renamed
// into place. Staging folders left by killed runs (their PID gone) are
// removed first. Returns the folders written.
std::vector<std::string> WriteModels(const std::vector<Reconstruction>& models,
                                     const EnuFrame& frame, const std::string& output_path,
                                     const ModelWriterOptions& options);

}  // namespace deepaat
