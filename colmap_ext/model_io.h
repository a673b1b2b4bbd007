#pragma once
// COLMAP sparse model files: cameras/images/points3D in .bin or .txt
// (COLMAP 3.8's layout, which COLMAP 4 reads too), plus COLMAP 4's rigs.bin
// and frames.bin when SparseModel::rigs_and_frames is set (rigs_frames_io.h).
#include <string>

#include "colmap_ext/model.h"

namespace deepaat {

enum class ModelFormat { kBinary, kText };

// Reads DIR/{cameras,images,points3D}.bin (and rigs.bin + frames.bin when
// present: COLMAP 4), or the .txt files if no .bin exist. Throws
// deepaat::Error naming the file on missing or corrupt data.
SparseModel ReadModel(const std::string& dir);
ModelFormat ParseModelFormat(const std::string& name);  // "BIN" / "TXT"

// Writes the three files into DIR (which must exist), and rigs.bin +
// frames.bin for a binary model with rigs_and_frames set (a text model
// never has them: COLMAP 4 makes its default rigs and frames).
void WriteModel(const SparseModel& model, const std::string& dir, ModelFormat format);

// Writes into a temporary sibling folder, then renames it to DIR (which
// must not exist yet), so an interrupted run never leaves a partial model.
void WriteModelAtomically(const SparseModel& model, const std::string& dir, ModelFormat format);

}  // namespace deepaat
