#pragma once
// COLMAP 3.8 sparse model files: cameras/images/points3D in .bin or .txt.
#include <string>

#include "colmap_ext/model.h"

namespace deepaat {

enum class ModelFormat { kBinary, kText };

// Reads DIR/{cameras,images,points3D}.bin, or the .txt files if no .bin
// exist. Throws deepaat::Error naming the file on missing or corrupt data.
SparseModel ReadModel(const std::string& dir);
ModelFormat ParseModelFormat(const std::string& name);  // "BIN" / "TXT"

// Writes the three files into DIR (which must exist).
void WriteModel(const SparseModel& model, const std::string& dir, ModelFormat format);

// Writes into a temporary sibling folder, then renames it to DIR (which
// must not exist yet), so an interrupted run never leaves a partial model.
void WriteModelAtomically(const SparseModel& model, const std::string& dir,
                          ModelFormat format);

}  // namespace deepaat
