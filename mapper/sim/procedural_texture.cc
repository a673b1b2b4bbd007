#include "mapper/sim/procedural_texture.h"

#include <algorithm>
#include <cmath>

#include "mapper/sim/random.h"

namespace deepaat::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Parcel grid cell (metres) and the spacing of roads on it (in parcels).
constexpr double kParcelU = 48.0, kParcelV = 32.0;
constexpr int kRoadEveryU = 4, kRoadEveryV = 5;
constexpr double kRoadHalfWidth = 3.5, kHedgeWidth = 0.7;

// Sub-keys of the seed, one per texture layer.
enum Layer : uint64_t {
  kGrid = 1,
  kWater,
  kAsphalt,
  kParcel,
  kCropNoise,
  kSoilNoise,
  kMeadow,
  kBush,
  kTree,
  kRoofNoise,
  kBuilding
};

double Hash01(uint64_t key, int64_t i, int64_t j) {
  return static_cast<double>(HashKey(key, static_cast<uint64_t>(i), static_cast<uint64_t>(j)) >>
                             11) *
         (1.0 / 9007199254740992.0);
}

// Smooth value noise in [0, 1] with unit lattice spacing.
double ValueNoise(uint64_t key, double x, double y) {
  const double fx = std::floor(x), fy = std::floor(y);
  const int64_t ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy);
  double tx = x - fx, ty = y - fy;
  tx = tx * tx * (3 - 2 * tx);
  ty = ty * ty * (3 - 2 * ty);
  const double a = Hash01(key, ix, iy), b = Hash01(key, ix + 1, iy);
  const double c = Hash01(key, ix, iy + 1), d = Hash01(key, ix + 1, iy + 1);
  return (a + (b - a) * tx) + ((c + (d - c) * tx) - (a + (b - a) * tx)) * ty;
}

// Fractal sum of `octaves` value noises, the first with wavelength `scale`.
double Fbm(uint64_t key, double x, double y, double scale, int octaves) {
  double sum = 0.0, amplitude = 0.5, norm = 0.0;
  for (int o = 0; o < octaves; ++o) {
    sum += amplitude * ValueNoise(key + o, x / scale, y / scale);
    norm += amplitude;
    amplitude *= 0.5;
    scale *= 0.5;
  }
  return sum / norm;
}

Eigen::Vector3f Rgb(double r, double g, double b) {
  return Eigen::Vector3f(static_cast<float>(r), static_cast<float>(g), static_cast<float>(b));
}

// Distance from v to the nearest multiple of period.
double DistanceToLattice(double v, double period) {
  const double r = v - period * std::floor(v / period);
  return std::min(r, period - r);
}

// A round crown or bush: brightest at its centre, 0 outside.
double Dome(double dx, double dy, double radius) {
  const double q = (dx * dx + dy * dy) / (radius * radius);
  return q < 1.0 ? std::sqrt(1.0 - q) : -1.0;
}

// One round blob (bush, crown) per cell of a square lattice: present with
// probability `presence`, its centre within [margin, 1 - margin] of the cell,
// radius in [r_min, r_max]. `dome` < 0 outside it; `key` draws its colour.
struct CellBlob {
  double dome = -1.0;
  uint64_t key = 0;
};
CellBlob BlobAt(uint64_t layer, double x, double y, double cell, double presence, double margin,
                double r_min, double r_max) {
  const int64_t a = static_cast<int64_t>(std::floor(x / cell));
  const int64_t b = static_cast<int64_t>(std::floor(y / cell));
  const uint64_t key = HashKey(layer, static_cast<uint64_t>(a), static_cast<uint64_t>(b));
  if (Hash01(key, 0, 0) >= presence) return {};
  const double cx = (a + margin + (1 - 2 * margin) * Hash01(key, 1, 0)) * cell;
  const double cy = (b + margin + (1 - 2 * margin) * Hash01(key, 2, 0)) * cell;
  return {Dome(x - cx, y - cy, r_min + (r_max - r_min) * Hash01(key, 3, 0)), key};
}

}  // namespace

ProceduralTexture::ProceduralTexture(uint64_t seed, const Terrain& terrain)
    : seed_(HashKey(seed, 0x7e47u)), terrain_(&terrain) {
  const double angle = Hash01(HashKey(seed_, kGrid), 0, 0) * kPi;
  grid_cos_ = std::cos(angle);
  grid_sin_ = std::sin(angle);
}

Eigen::Vector3f ProceduralTexture::Ground(double x, double y) const {
  const double u = grid_cos_ * x + grid_sin_ * y;
  const double v = -grid_sin_ * x + grid_cos_ * y;
  // Roads on every few parcel boundaries: asphalt, dashed centre line, edge lines.
  const double du = DistanceToLattice(u, kRoadEveryU * kParcelU);
  const double dv = DistanceToLattice(v, kRoadEveryV * kParcelV);
  if (std::min(du, dv) < kRoadHalfWidth) {
    const double across = du < dv ? du : dv, along = du < dv ? v : u;
    if (across < 0.12 && DistanceToLattice(along, 9.0) < 2.25) return Rgb(0.85, 0.85, 0.8);
    if (across > 3.0 && across < 3.15) return Rgb(0.75, 0.75, 0.72);
    const double grain = 0.9 + 0.2 * Fbm(HashKey(seed_, kAsphalt), x, y, 3.0, 3);
    return Rgb(0.33, 0.33, 0.34) * static_cast<float>(grain);
  }
  // Ponds where a broad noise is high: nearly uniform (low texture), a muddy shore.
  const double water = ValueNoise(HashKey(seed_, kWater), x / 90.0, y / 90.0);
  if (water > 0.82) {
    const double ripple = 0.97 + 0.06 * ValueNoise(HashKey(seed_, kWater) + 1, x / 6.0, y / 6.0);
    return Rgb(0.10, 0.20, 0.27) * static_cast<float>(ripple);
  }
  if (water > 0.80) return Rgb(0.52, 0.47, 0.36);

  const int64_t i = static_cast<int64_t>(std::floor(u / kParcelU));
  const int64_t j = static_cast<int64_t>(std::floor(v / kParcelV));
  const double lu = u - i * kParcelU, lv = v - j * kParcelV;
  if (std::min(std::min(lu, kParcelU - lu), std::min(lv, kParcelV - lv)) < kHedgeWidth) {
    const double shade = 0.7 + 0.6 * ValueNoise(HashKey(seed_, kBush), x / 1.5, y / 1.5);
    return Rgb(0.22, 0.27, 0.13) * static_cast<float>(shade);
  }
  const uint64_t key =
      HashKey(HashKey(seed_, kParcel), static_cast<uint64_t>(i), static_cast<uint64_t>(j));
  const double pick = Hash01(key, 0, 0);
  const Parcel kind = pick < 0.40   ? Parcel::kCrop
                      : pick < 0.55 ? Parcel::kMeadow
                      : pick < 0.67 ? Parcel::kSoil
                      : pick < 0.77 ? Parcel::kOrchard
                      : pick < 0.92 ? Parcel::kForest
                                    : Parcel::kSolar;
  return ParcelColor(kind, key, lu, lv, x, y);
}

Eigen::Vector3f ProceduralTexture::ParcelColor(Parcel kind, uint64_t key, double lu, double lv,
                                               double x, double y) const {
  // Scattered bushes and stones on open land: unique blobs for SIFT.
  if (kind == Parcel::kCrop || kind == Parcel::kSoil) {
    const CellBlob bush = BlobAt(HashKey(seed_, kBush), x, y, 6.0, 0.35, 0.15, 0.4, 0.9);
    if (bush.dome >= 0) {
      return Hash01(bush.key, 4, 0) < 0.7
                 ? Rgb(0.12, 0.22, 0.08) * static_cast<float>(0.6 + 0.6 * bush.dome)
                 : Rgb(0.7, 0.68, 0.62) * static_cast<float>(0.7 + 0.4 * bush.dome);
    }
  }
  switch (kind) {
    case Parcel::kCrop: {
      static const double kPalette[5][3] = {{0.42, 0.55, 0.20},
                                            {0.70, 0.62, 0.30},
                                            {0.55, 0.45, 0.28},
                                            {0.30, 0.45, 0.18},
                                            {0.62, 0.58, 0.38}};
      const double* base = kPalette[static_cast<int>(Hash01(key, 1, 0) * 5) % 5];
      const double angle =
          (Hash01(key, 2, 0) < 0.5 ? 0.0 : 0.5 * kPi) + 0.1 * (Hash01(key, 3, 0) - 0.5);
      const double period = 1.2 + 1.2 * Hash01(key, 4, 0);
      const double w = lu * std::cos(angle) + lv * std::sin(angle);
      const double stripe = 0.5 + 0.5 * std::sin(2 * kPi * w / period);
      const double patch = 0.8 + 0.4 * Fbm(HashKey(seed_, kCropNoise), x, y, 10.0, 3);
      const float f = static_cast<float>((0.8 + 0.25 * stripe) * patch);
      return Rgb(base[0], base[1], base[2]) * f;
    }
    case Parcel::kMeadow: {  // deliberately low-texture
      const double shade = 0.96 + 0.08 * ValueNoise(HashKey(seed_, kMeadow), x / 25.0, y / 25.0);
      return Rgb(0.36, 0.50, 0.22) * static_cast<float>(shade);
    }
    case Parcel::kSoil: {
      const double grain = 0.65 + 0.6 * Fbm(HashKey(seed_, kSoilNoise), x, y, 3.0, 3);
      return Rgb(0.50, 0.38, 0.26) * static_cast<float>(grain);
    }
    case Parcel::kOrchard: {  // a regular lattice of crowns: repeated texture
      const double spacing = 6.0;
      const double dx = lu - spacing * (std::floor(lu / spacing) + 0.5);
      const double dy = lv - spacing * (std::floor(lv / spacing) + 0.5);
      const double dome = Dome(dx, dy, 1.8);
      if (dome >= 0) return Rgb(0.14, 0.30, 0.10) * static_cast<float>(0.6 + 0.5 * dome);
      return Rgb(0.42, 0.50, 0.26);
    }
    case Parcel::kForest: {
      const CellBlob tree = BlobAt(HashKey(seed_, kTree), x, y, 4.5, 0.85, 0.36, 1.0, 1.6);
      if (tree.dome >= 0) {
        const double hue = Hash01(tree.key, 4, 0);
        return Rgb(0.10 + 0.12 * hue, 0.22 + 0.12 * hue, 0.08) *
               static_cast<float>(0.55 + 0.6 * tree.dome);
      }
      return Rgb(0.16, 0.20, 0.11);
    }
    case Parcel::kSolar: {  // rows of panels with frames: repeated texture
      const double row = lv - 5.0 * std::floor(lv / 5.0);
      const double col = lu - 2.0 * std::floor(lu / 2.0);
      if (row < 3.0 && col > 0.15) {
        return row < 0.1 || row > 2.9 ? Rgb(0.6, 0.6, 0.62) : Rgb(0.08, 0.10, 0.22);
      }
      return Rgb(0.55, 0.55, 0.50);
    }
  }
  return Rgb(0.5, 0.5, 0.5);
}

Eigen::Vector3f ProceduralTexture::Roof(int index, const Eigen::Vector3d& xyz) const {
  const Building& building = terrain_->buildings()[index];
  const uint64_t key = HashKey(HashKey(seed_, kBuilding), static_cast<uint64_t>(index));
  static const double kPalette[5][3] = {{0.55, 0.25, 0.18},
                                        {0.45, 0.45, 0.47},
                                        {0.25, 0.25, 0.28},
                                        {0.45, 0.32, 0.22},
                                        {0.75, 0.73, 0.70}};
  const double* base = kPalette[static_cast<int>(Hash01(key, 0, 0) * 5) % 5];
  const Eigen::Vector2d local = building.ToLocal(xyz.head<2>());
  const int long_axis = building.half_size.x() >= building.half_size.y() ? 0 : 1;
  const double along = local[long_axis], across = local[1 - long_axis];
  const double edge = std::min(building.half_size[long_axis] - std::abs(along),
                               building.half_size[1 - long_axis] - std::abs(across));
  double f = 0.9 + 0.2 * Fbm(HashKey(seed_, kRoofNoise), xyz.x(), xyz.y(), 4.0, 2);
  if (edge < 0.4) return Rgb(base[0], base[1], base[2]) * static_cast<float>(1.25 * f);
  if (std::abs(across) < 0.25) return Rgb(base[0], base[1], base[2]) * static_cast<float>(0.6 * f);
  // Two rooftop units (vents, AC boxes).
  for (int unit = 0; unit < 2; ++unit) {
    const double ux = (Hash01(key, 1, unit) - 0.5) * 1.6 * (building.half_size.x() - 1.0);
    const double uy = (Hash01(key, 2, unit) - 0.5) * 1.6 * (building.half_size.y() - 1.0);
    if (std::abs(local.x() - ux) < 0.9 && std::abs(local.y() - uy) < 0.6)
      return Rgb(0.62, 0.62, 0.6);
  }
  f *= 0.88 + 0.12 * (0.5 + 0.5 * std::sin(2 * kPi * along / 0.8));
  return Rgb(base[0], base[1], base[2]) * static_cast<float>(f);
}

Eigen::Vector3f ProceduralTexture::Wall(int index, const Eigen::Vector3d& xyz) const {
  const Building& building = terrain_->buildings()[index];
  const Eigen::Vector2d local = building.ToLocal(xyz.head<2>());
  const double along = local.x() + local.y();  // on either wall one of them is constant
  const double floor_z = std::fmod(xyz.z() - building.base_z, 3.0);
  const double bay = along - 2.5 * std::floor(along / 2.5);
  if (floor_z > 1.0 && floor_z < 2.2 && bay > 0.6 && bay < 1.8) return Rgb(0.15, 0.18, 0.22);
  return Rgb(0.78, 0.74, 0.66);
}

}  // namespace deepaat::sim
