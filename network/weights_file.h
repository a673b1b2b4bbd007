#pragma once
// The DeepAAT weights file, format version 3 (docs/formats.md), without
// torch: every reader (the mapper's forward pass, libtorch's LoadWeights)
// goes through ReadWeightsFile, which verifies the SHA-256, the
// architecture and every tensor's name and shape before returning.
//
//   bytes 0-7    magic "DEEPAATW"
//   bytes 8-11   format version, uint32 little-endian (3)
//   bytes 12-19  header length H, uint64 little-endian
//   H bytes      header, UTF-8 JSON: {"architecture": {...}, "descriptor_scale",
//                "train_step", "tensors": [{"name", "shape", "offset"}...],
//                "payload_bytes"}  (offset: bytes into the payload)
//   P bytes      payload: the tensors' float32 little-endian values, row-major
//   32 bytes     SHA-256 of every byte before it (magic to payload)
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "network/architecture.h"

namespace deepaat {

constexpr uint32_t kWeightsFormatVersion = 3;  // 3: own format + SHA-256 (2: torch archive)

struct WeightsTensor {
  std::vector<int64_t> shape;
  std::vector<float> values;  // row-major, product(shape) values
};

struct WeightsFile {
  ModelOptions architecture;
  double descriptor_scale = 1.0 / 128.0;  // SIFT byte -> network input
  int64_t train_step = 0;                 // optimisation steps done (for --resume)
  // Exactly the tensors of ParameterShapes(architecture), by name.
  std::map<std::string, WeightsTensor> tensors;

  // The tensor `name` (deepaat::Error if absent).
  const WeightsTensor& Tensor(const std::string& name) const;
};

// deepaat::Error naming `path` if it is missing, not a DeepAAT weights file,
// of another version, truncated, fails its checksum, or its tensors are not
// exactly those of its architecture (missing, unexpected, shape, NaN/Inf).
WeightsFile ReadWeightsFile(const std::string& path);

// Checks the tensors against the architecture as the reader does, writes
// `path`.tmp and renames it over `path`.
void WriteWeightsFile(const WeightsFile& weights, const std::string& path);

// The tensor table check shared by reader and writer.
void CheckWeightsTensors(const WeightsFile& weights, const std::string& path);

}  // namespace deepaat
