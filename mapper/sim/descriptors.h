#pragma once
// SIFT-like 128-d uint8 descriptors: a prototype per 3D point (or clutter
// texture) plus view-dependent noise, normalised as SIFT does (L2, clip at
// 0.2, L2 again) and stored as COLMAP does (x 512, clipped to 255).
// Regenerated on demand from keys, so nothing is stored per keypoint.
#include <cstdint>

#include "colmap_ext/database.h"
#include "mapper/sim/survey.h"

namespace deepaat::sim {

uint64_t PointPrototypeKey(uint64_t seed, uint32_t point_index);
uint64_t ClutterPrototypeKey(uint64_t seed, size_t image_index, uint32_t clutter_index);

// One descriptor from a prototype and a noise draw of relative size `noise`.
void MakeDescriptor(uint64_t prototype_key, uint64_t noise_key, double noise, uint8_t* out);

// All descriptors of image `image_index`, row k for keypoint k.
FeatureDescriptors SurveyDescriptors(const SimulatedSurvey& survey, size_t image_index);

}  // namespace deepaat::sim
