#pragma once
// The mapper's Reconstruction and COLMAP's file model, both ways: where
// models are read (evaluation references, the bundle adjuster's input) and
// written. Every value is carried as it is (the quaternion too, unnormalised),
// so file -> Reconstruction -> file writes the same bytes.
#include <string>

#include "colmap_ext/model.h"
#include "colmap_ext/model_io.h"
#include "mapper/scene/reconstruction.h"

namespace deepaat {

Reconstruction FromSparseModel(const SparseModel& model);
SparseModel ToSparseModel(const Reconstruction& reconstruction);

// ReadModel (colmap_ext/model_io.h) converted.
Reconstruction ReadReconstruction(const std::string& dir);

}  // namespace deepaat
