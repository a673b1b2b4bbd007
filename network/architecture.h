#pragma once
// The network's architecture: what a weights file stores, and what both
// forward passes are built from (the libtorch model, torch_model.h, and the
// torch-free one, native_network.h). A new architecture option is added
// here (field, JSON key, parameter table) and in the two forward passes.
#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "network/rotation_representation.h"

namespace deepaat {

struct ModelOptions {
  int64_t width = 128;       // encoder channels (paper 256)
  int64_t depth = 3;         // residual PEL blocks
  int64_t pe_levels = 4;     // L of the positional encoding
  int64_t embed_width = 32;  // Linear(eps(gps) + des -> embed_width)
  bool use_gps = true;       // ablation switches (kept in the weights file)
  bool use_descriptors = true;
  // View-geometry features (deviation, docs/network.md): K^-1 coordinates
  // times the GPS direction from the camera towards its track's mean GPS.
  bool use_view_geometry = true;
  // The pose decoder's rotation (rotation_representation.h). JSON key
  // "rotation_output", written only when not the quaternion, so files from
  // before the option (which lack it) read as what they are.
  RotationOutput rotation_output = RotationOutput::kQuaternion;
  // The rotation head also sees each camera's mean K^-1 coordinates and
  // mean GPS vector towards its tracks (5 channels; with the view-geometry
  // means they make the camera's image-to-ground correlation whole, the
  // tilt included). Needs use_view_geometry. JSON key "camera_moments",
  // written only when true (absent = false).
  bool camera_moments = false;

  std::string Describe() const;
  bool operator==(const ModelOptions& other) const;

  // Channels of the positional encoding per input column (1 + 2L).
  int64_t EncodedChannels() const { return 1 + 2 * pe_levels; }
  int64_t GeometryChannels() const { return use_view_geometry ? 6 : 0; }
  int64_t MomentChannels() const { return camera_moments ? 5 : 0; }
  // Per camera into the rotation head: pooled features, view-geometry
  // means, moments.
  int64_t RotationInputs() const { return width + GeometryChannels() + MomentChannels(); }
  // Channels entering the first residual block.
  int64_t InputChannels() const { return embed_width + 2 * EncodedChannels() + GeometryChannels(); }
};

// The architecture as the weights file's JSON object (every field).
nlohmann::json ToJson(const ModelOptions& options);
// Throws deepaat::Error naming `source` for a missing or unknown key, a
// value of the wrong type, or implausible sizes.
ModelOptions ModelOptionsFromJson(const nlohmann::json& json, const std::string& source);

// One learned tensor of the architecture: name as libtorch's
// named_parameters() spells it ("blocks.0.pel1.a.weight"), and shape
// (a Linear(in, out) has weight [out, in] and bias [out]).
struct ParameterShape {
  std::string name;
  std::vector<int64_t> shape;
};

// Every tensor of the architecture, in the libtorch model's registration
// order. The weights file must hold exactly these.
std::vector<ParameterShape> ParameterShapes(const ModelOptions& options);

std::string ShapeToString(const std::vector<int64_t>& shape);

}  // namespace deepaat
