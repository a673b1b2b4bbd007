#include "network/rotation_tensors.h"

#include <cmath>

namespace deepaat {

torch::Tensor SixDToMatrices(const torch::Tensor& six_d) {
  namespace F = torch::nn::functional;
  const auto along_rows = F::NormalizeFuncOptions().dim(1).eps(1e-12);
  const torch::Tensor b1 = F::normalize(six_d.slice(1, 0, 3), along_rows);
  const torch::Tensor a2 = six_d.slice(1, 3, 6);
  const torch::Tensor b2 = F::normalize(a2 - (b1 * a2).sum(1, /*keepdim=*/true) * b1, along_rows);
  const torch::Tensor b3 = torch::cross(b1, b2, 1);
  return torch::stack({b1, b2, b3}, /*dim=*/2);
}

torch::Tensor QuaternionsToMatrices(const torch::Tensor& quats) {
  const torch::Tensor w = quats.select(1, 0), x = quats.select(1, 1), y = quats.select(1, 2),
                      z = quats.select(1, 3);
  const std::vector<torch::Tensor> entries = {
      1 - 2 * (y * y + z * z), 2 * (x * y - w * z),     2 * (x * z + w * y),
      2 * (x * y + w * z),     1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
      2 * (x * z - w * y),     2 * (y * z + w * x),     1 - 2 * (x * x + y * y)};
  return torch::stack(entries, 1).reshape({-1, 3, 3});
}

torch::Tensor RotationAnglesDeg(const torch::Tensor& a, const torch::Tensor& b) {
  // trace(a^T b) = sum of the entrywise product.
  const torch::Tensor cosine = (((a * b).sum({1, 2}) - 1) / 2).clamp(-1.0, 1.0);
  return torch::acos(cosine) * (180.0 / M_PI);
}

}  // namespace deepaat
