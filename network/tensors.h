#pragma once
// ClusterInput (plain data) -> the model's torch tensors.
#include "network/cluster.h"
#include "network/torch_model.h"

namespace deepaat {

// W_des = SIFT uint8 * descriptor_scale; the scale is stored in the weights
// file (kDefaultDescriptorScale = 1/128, as the method spec says).
constexpr double kDefaultDescriptorScale = 1.0 / 128.0;

ModelInput ToModelInput(const ClusterInput& input, double descriptor_scale);

}  // namespace deepaat
