#pragma once
// COLMAP 3.8's binary model files (cameras.bin, images.bin, points3D.bin),
// one reader and one serialiser per file; model_io.h picks the format.
#include <string>
#include <vector>

#include "colmap_ext/model.h"

namespace deepaat {

// Read and check one file; deepaat::Error naming the file and byte offset
// on missing or corrupt data.
std::vector<Camera> ReadCamerasBinary(const std::string& path);
std::vector<ModelImage> ReadImagesBinary(const std::string& path);
std::vector<ModelPoint3D> ReadPoints3DBinary(const std::string& path);

// The files' bytes.
std::string CamerasBinary(const std::vector<Camera>& cameras);
std::string ImagesBinary(const std::vector<ModelImage>& images);
std::string Points3DBinary(const std::vector<ModelPoint3D>& points);

}  // namespace deepaat
