#pragma once
// The libtorch model <-> the weights file (format 3, weights_file.h): what
// `deepaat train` writes and the libtorch reference loads. Reading goes
// through ReadWeightsFile, so a corrupt, foreign or mismatched file is a
// one-line deepaat::Error naming it, as for the mapper.
#include <string>

#include "network/model.h"
#include "network/weights_file.h"

namespace deepaat {

struct WeightsMetadata {
  double descriptor_scale = 1.0 / 128.0;
  int64_t train_step = 0;  // optimisation steps done (for --resume)
};

// The model's parameters and metadata as a weights file's contents.
WeightsFile ToWeightsFile(DeepAATModel model, const WeightsMetadata& metadata);

// Written to a temporary file, then renamed over `path`.
void SaveWeights(DeepAATModel model, const WeightsMetadata& metadata, const std::string& path);

DeepAATModel LoadWeights(const std::string& path, WeightsMetadata* metadata = nullptr);

// A weights file of format version 2 (a torch::serialize archive, the
// format before 3), for `deepaat convert_weights`. The same checks as
// version 2's reader made: deepaat::Error naming the file.
DeepAATModel LoadVersion2Weights(const std::string& path, WeightsMetadata* metadata = nullptr);

}  // namespace deepaat
