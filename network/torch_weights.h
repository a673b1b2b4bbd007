#pragma once
// The libtorch model <-> the weights file (format 3, weights_file.h): what
// `deepaat train` writes and the libtorch reference loads. Reading goes
// through ReadWeightsFile, so a corrupt, foreign or mismatched file is a
// one-line deepaat::Error naming it, as for the mapper.
#include <string>
#include <vector>

#include "network/torch_model.h"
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

// What InitializeFromWeights took from a file.
struct WeightsTransfer {
  std::vector<std::string> taken;
  // Weight matrices the model has more input columns of: the file's values
  // in the first columns, zeros in the new ones. When an option appends
  // input channels (camera_moments) and every other tensor is taken, the
  // start computes what the file does.
  std::vector<std::string> widened;
  std::vector<std::string> left;  // "name (why)", kept at their initialisation
  std::string Describe() const;   // one line
};

// `deepaat train --init_weights`: copies into `model` every tensor of the
// weights file at `path` whose name and shape match the model's (its
// architecture may differ, e.g. a 6-D rotation head on quaternion weights),
// widens those that only gain input columns (WeightsTransfer::widened); the
// others keep their initialisation. A bad file is a deepaat::Error
// naming it (ReadWeightsFile's checks).
WeightsTransfer InitializeFromWeights(const std::string& path, DeepAATModel model);

// A weights file of format version 2 (a torch::serialize archive, the
// format before 3), for `deepaat convert_weights`. The same checks as
// version 2's reader made: deepaat::Error naming the file.
DeepAATModel LoadVersion2Weights(const std::string& path, WeightsMetadata* metadata = nullptr);

}  // namespace deepaat
