#pragma once
// COLMAP 3.8's text model files (cameras.txt, images.txt, points3D.txt),
// one reader and one writer per file; model_io.h picks the format.
#include <string>
#include <vector>

#include "colmap_ext/model.h"

namespace deepaat {

// Read and check one file; deepaat::Error naming the file and line on
// missing or malformed data.
std::vector<Camera> ReadCamerasText(const std::string& path);
std::vector<ModelImage> ReadImagesText(const std::string& path);
std::vector<ModelPoint3D> ReadPoints3DText(const std::string& path);

// The files' text, byte-identical to COLMAP 3.8's Reconstruction::Write*Text.
std::string CamerasText(const std::vector<Camera>& cameras);
std::string ImagesText(const SparseModel& model);
std::string Points3DText(const SparseModel& model);

}  // namespace deepaat
