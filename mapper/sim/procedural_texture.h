#pragma once
// World-space colour of the simulated scene for the renderer: a land-use
// layout on the ground (crop fields, meadows, bare soil, orchards, forest,
// solar arrays, roads, ponds, hedges) and patterned roofs and walls. A pure
// function of (seed, world position): every view of a surface point sees the
// same colour, so SIFT finds repeatable features, and rendering does not
// depend on image order or threads.
#include <Eigen/Core>
#include <cstdint>

#include "mapper/sim/terrain.h"

namespace deepaat::sim {

class ProceduralTexture {
 public:
  ProceduralTexture(uint64_t seed, const Terrain& terrain);

  // Albedo in [0, 1] (RGB) of the ground at (east, north).
  Eigen::Vector3f Ground(double east, double north) const;
  // Albedo of building `index` at world point `xyz` on its roof or on a wall.
  Eigen::Vector3f Roof(int index, const Eigen::Vector3d& xyz) const;
  Eigen::Vector3f Wall(int index, const Eigen::Vector3d& xyz) const;

 private:
  enum class Parcel : uint8_t { kCrop, kMeadow, kSoil, kOrchard, kForest, kSolar };
  Eigen::Vector3f ParcelColor(Parcel kind, uint64_t key, double u, double v, double x,
                              double y) const;

  uint64_t seed_;
  const Terrain* terrain_;
  double grid_cos_ = 1.0, grid_sin_ = 0.0;  // orientation of the parcel grid
};

}  // namespace deepaat::sim
