#pragma once
// The inlier labels file (labels.txt) that `deepaat simulate` and `deepaat
// label` write and evaluation and training read (docs/formats.md).
#include <cstdint>
#include <string>
#include <vector>

namespace deepaat {

// One line of the simulator's labels.txt: `image_id keypoint_index inlier(0|1)`.
struct ObservationLabel {
  uint32_t image_id = 0;
  uint32_t point2D_idx = 0;
  bool inlier = false;
};
// Reads a labels file (blank lines and '#' comments skipped); throws
// deepaat::Error naming the file and line on malformed input.
std::vector<ObservationLabel> ReadObservationLabels(const std::string& path);

}  // namespace deepaat
