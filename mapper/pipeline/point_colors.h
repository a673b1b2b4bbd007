#pragma once
// Point colours as COLMAP: each point's RGB is the mean over its
// observations of the image colour at the keypoint (bilinear), read with
// OpenCV from image_path/<image name>.
#include <string>

#include "colmap_ext/model.h"

namespace deepaat {

struct PointColorStats {
  size_t num_images_read = 0;
  size_t num_images_missing = 0;
};

// Images that cannot be read are skipped (their observations do not
// contribute); points seen by none keep their colour. One warning line
// names the first missing image and the count.
PointColorStats ExtractPointColors(const std::string& image_path, SparseModel* model);

}  // namespace deepaat
