#pragma once
// A random but structured cluster for model tests: every point is seen by a
// few distinct cameras; labels and targets are learnable functions of it.
#include <torch/torch.h>

#include <random>
#include <set>

#include "network/torch_model.h"
#include "network/training_data.h"

namespace deepaat::test {

inline TrainingSample SyntheticSample(int num_cameras, int num_points, int views, uint64_t seed) {
  std::mt19937_64 rng(seed);
  TrainingSample sample;
  ClusterInput& input = sample.input;
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  for (int m = 0; m < num_cameras; ++m) {
    input.image_indices.push_back(m);
    input.gps_enu.push_back(Eigen::Vector3d(100 * uniform(rng), 100 * uniform(rng), 100));
  }
  input.gps_normalization = ComputeGpsNormalization(input.gps_enu);
  std::vector<float> labels;
  for (int n = 0; n < num_points; ++n) {
    input.track_indices.push_back(n);
    std::set<int> cameras;
    while (static_cast<int>(cameras.size()) < views) {
      cameras.insert(std::uniform_int_distribution<int>(0, num_cameras - 1)(rng));
    }
    for (const int m : cameras) {
      input.observations.push_back(
          {static_cast<uint32_t>(m), static_cast<uint32_t>(n), static_cast<uint32_t>(n), 0});
    }
  }
  std::sort(input.observations.begin(), input.observations.end(),
            [](const ClusterObservation& a, const ClusterObservation& b) {
              return a.camera != b.camera ? a.camera < b.camera : a.point < b.point;
            });
  std::vector<uint8_t> descriptors;
  for (size_t i = 0; i < input.observations.size(); ++i) {
    const float x = static_cast<float>(0.5 * uniform(rng)),
                y = static_cast<float>(0.5 * uniform(rng));
    input.measurements.push_back(x);
    input.measurements.push_back(y);
    for (int c = 0; c < 128; ++c) descriptors.push_back(static_cast<uint8_t>(rng() % 256));
    labels.push_back(x + y > -0.2f ? 1.0f : 0.0f);
  }
  input.SetDescriptors(std::move(descriptors));
  sample.labels = torch::tensor(labels);
  sample.target_quats = torch::nn::functional::normalize(
      torch::randn({num_cameras, 4}), torch::nn::functional::NormalizeFuncOptions().dim(1));
  sample.target_offsets = 0.05 * torch::randn({num_cameras, 3});
  for (int m = 0; m < num_cameras; ++m) sample.target_centers.push_back(input.gps_enu[m]);
  return sample;
}

}  // namespace deepaat::test
