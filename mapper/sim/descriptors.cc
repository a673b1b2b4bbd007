#include "mapper/sim/descriptors.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "mapper/sim/random.h"

namespace deepaat::sim {

uint64_t PointPrototypeKey(uint64_t seed, uint32_t point_index) {
  return HashKey(seed, static_cast<uint64_t>(RngStream::kDescriptorPrototype), point_index);
}

uint64_t ClutterPrototypeKey(uint64_t seed, size_t image_index, uint32_t clutter_index) {
  return HashKey(seed, static_cast<uint64_t>(RngStream::kClutterPrototype),
                 (static_cast<uint64_t>(image_index) << 32) | clutter_index);
}

void MakeDescriptor(uint64_t prototype_key, uint64_t noise_key, double noise, uint8_t* out) {
  // Gradient histograms are sparse and heavy-tailed: cube of a uniform
  // (8 bits per bin are plenty before the uint8 quantisation).
  static const std::array<float, 256> kCube = [] {
    std::array<float, 256> table;
    for (int i = 0; i < 256; ++i) table[i] = std::pow(i / 255.0f, 3.0f);
    return table;
  }();
  float v[128];
  CounterRng prototype(prototype_key);
  for (int k = 0; k < 128; k += 8) {
    const uint64_t bits = prototype.Next();
    for (int b = 0; b < 8; ++b) v[k + b] = kCube[(bits >> (8 * b)) & 0xff];
  }
  // Mean of u^3 is 1/4; noise is relative to that bin level. Triangular
  // noise (sum of two uniforms - 1) has std 1 after the factor sqrt(6).
  const float sigma = static_cast<float>(noise * 0.25 * 2.449489742783178 / 255.0);
  CounterRng draw(noise_key);
  for (int k = 0; k < 128; k += 4) {
    const uint64_t bits = draw.Next();
    for (int b = 0; b < 4; ++b) {
      const int sum = static_cast<int>((bits >> (16 * b)) & 0xff) +
                      static_cast<int>((bits >> (16 * b + 8)) & 0xff) - 255;
      v[k + b] = std::max(0.0f, v[k + b] + sigma * static_cast<float>(sum));
    }
  }
  const auto normalise = [&v]() {
    float sum = 0.0f;
    for (float x : v) sum += x * x;
    const float inv = sum > 0 ? 1.0f / std::sqrt(sum) : 0.0f;
    for (float& x : v) x *= inv;
  };
  normalise();
  for (float& x : v) x = std::min(x, 0.2f);
  normalise();
  for (int k = 0; k < 128; ++k) {
    out[k] = static_cast<uint8_t>(std::min(255.0f, 512.0f * v[k] + 0.5f));
  }
}

FeatureDescriptors SurveyDescriptors(const SimulatedSurvey& survey, size_t image_index) {
  const std::vector<SimKeypoint>& keypoints = survey.images[image_index].keypoints;
  FeatureDescriptors descriptors(keypoints.size(), 128);
  const FeatureOptions& options = survey.options.features;
  for (size_t k = 0; k < keypoints.size(); ++k) {
    const double noise = keypoints[k].kind == KeypointKind::kWrongMatch
                             ? options.outlier_descriptor_noise
                             : options.descriptor_noise;
    const uint64_t noise_key =
        HashKey(survey.options.seed, static_cast<uint64_t>(RngStream::kDescriptorNoise),
                (static_cast<uint64_t>(image_index) << 32) | k);
    MakeDescriptor(keypoints[k].prototype_key, noise_key, noise, descriptors.row(k).data());
  }
  return descriptors;
}

}  // namespace deepaat::sim
