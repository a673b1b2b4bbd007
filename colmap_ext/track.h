#pragma once
// A 3D point's track as COLMAP's model files store it, shared by the file
// model (model.h) and the mapper's reconstruction (mapper/scene).
#include <cstdint>
#include <limits>

namespace deepaat {

constexpr uint64_t kInvalidPoint3DId = std::numeric_limits<uint64_t>::max();

struct TrackElement {
  uint32_t image_id = 0;
  uint32_t point2D_idx = 0;
};

}  // namespace deepaat
