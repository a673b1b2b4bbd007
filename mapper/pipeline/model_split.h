#pragma once
// The mapper's last step: one model per connected component of the match
// graph, the largest first (COLMAP's OUT/0, OUT/1, ...).
#include <cstdint>
#include <vector>

#include "mapper/scene/reconstruction.h"

namespace deepaat {

// One model per group of image ids (the connected components), ordered by
// registered images, largest first; groups with fewer than min_num_images
// registered images, or without points, are dropped. Points follow their images (a track
// never crosses components).
std::vector<Reconstruction> SplitModel(const Reconstruction& model,
                                       const std::vector<std::vector<uint32_t>>& image_id_groups,
                                       size_t min_num_images);

}  // namespace deepaat
