#pragma once
// The weights file: a torch archive holding a format tag and version, the
// architecture (ModelOptions), the input normalisation constants and every
// parameter by name. Loading checks all of it, so a corrupt, foreign or
// mismatched file is a one-line deepaat::Error instead of a silent misfit.
#include <string>

#include "network/model.h"

namespace deepaat {

constexpr int64_t kWeightsFormatVersion = 2;  // 2: mean-free position offsets

struct WeightsMetadata {
  double descriptor_scale = 1.0 / 128.0;
  int64_t train_step = 0;  // optimisation steps done (for --resume)
};

// Written to a temporary file, then renamed over `path`.
void SaveWeights(DeepAATModel model, const WeightsMetadata& metadata, const std::string& path);

DeepAATModel LoadWeights(const std::string& path, WeightsMetadata* metadata = nullptr);

}  // namespace deepaat
