#pragma once
// The rotation representations of rotation_representation.h on batches of
// cameras, with autograd, for the libtorch model and its loss.
#include <torch/torch.h>

namespace deepaat {

// [M, 6] (two columns a1, a2) -> [M, 3, 3] by Gram-Schmidt, columns b1, b2,
// b1 x b2 (as RotationFromSixD).
torch::Tensor SixDToMatrices(const torch::Tensor& six_d);

// [M, 4] unit (w, x, y, z) -> [M, 3, 3].
torch::Tensor QuaternionsToMatrices(const torch::Tensor& quats);

// Per camera, the angle (degrees) between rotation matrices [M, 3, 3].
torch::Tensor RotationAnglesDeg(const torch::Tensor& a, const torch::Tensor& b);

}  // namespace deepaat
