#pragma once
// The simulated world: a height field (hills + relief) with flat-roofed
// buildings, feature points sampled on its surfaces, and the visibility test
// (does the segment point -> camera pass through terrain or a building?).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <random>
#include <vector>

#include "mapper/sim/simulation_options.h"

namespace deepaat::sim {

struct Building {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  Eigen::Vector2d half_size = Eigen::Vector2d::Ones();  // along its own axes
  double yaw = 0.0;                                     // radians, axis x from east
  double base_z = 0.0;
  double top_z = 0.0;

  // Building-local horizontal coordinates of a world (east, north) point.
  Eigen::Vector2d ToLocal(const Eigen::Vector2d& xy) const;
  Eigen::Vector2d ToWorld(const Eigen::Vector2d& local) const;
  bool ContainsXY(const Eigen::Vector2d& xy) const;
};

enum class SurfaceKind : uint8_t { kGround = 0, kRoof = 1, kWall = 2 };

struct SurfacePoint {
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();
  float scale_m = 0.05f;     // physical size of the blob SIFT detects
  float orientation = 0.0f;  // dominant gradient azimuth in the world, radians
  SurfaceKind kind = SurfaceKind::kGround;
  uint8_t rgb[3] = {0, 0, 0};
};

class Terrain {
 public:
  // Generates hills, relief and buildings covering `extent` (east, north).
  static Terrain Generate(const TerrainOptions& options, const Eigen::AlignedBox2d& extent,
                          std::mt19937_64& rng);

  // Ground height (no buildings), bilinear in the height grid.
  double GroundHeight(double east, double north) const;
  double MeanGroundHeight() const { return mean_height_; }
  double MinHeight() const { return min_height_; }
  // Highest ground or roof in the block.
  double MaxHeight() const { return max_height_; }
  const Eigen::AlignedBox2d& extent() const { return extent_; }
  const std::vector<Building>& buildings() const { return buildings_; }

  // True if the open segment from `from` (a surface point, nudged off its
  // surface) to `to` (a camera centre) passes below the ground or through a
  // building.
  bool IsOccluded(const Eigen::Vector3d& from, const Eigen::Vector3d& to) const;

  // Points on ground, roofs and walls, `density_per_m2` per m2 of surface.
  std::vector<SurfacePoint> SamplePoints(double density_per_m2, std::mt19937_64& rng) const;

  // Index of the building whose footprint contains (east, north), or -1.
  int BuildingAt(const Eigen::Vector2d& xy) const;

 private:
  struct CoarseCell {
    float max_height = 0.0f;           // ground and roofs in this cell and its neighbours
    float regional_max_height = 0.0f;  // the same within kRegionCells cells
    uint32_t first_building = 0;
    uint32_t num_buildings = 0;
  };
  const CoarseCell* CoarseCellAt(double east, double north) const;
  // The steps of Generate, in the order they draw from its generator.
  void AddRelief(std::mt19937_64& rng);
  void AddHills(std::mt19937_64& rng);
  void ComputeHeightRange();
  void PlaceBuildings(std::mt19937_64& rng);
  void BuildCoarseGrid();
  Eigen::Vector2d NodePosition(int x, int y) const;  // of height grid node (x, y)
  bool IsTooCloseToBuildings(const Building& building) const;
  double LowestGroundUnder(const Building& building) const;
  // The steps of SamplePoints, appending to `points`.
  void SampleGroundPoints(double density_per_m2, std::mt19937_64& rng,
                          std::vector<SurfacePoint>* points) const;
  void SampleRoofPoints(const Building& b, double density_per_m2, std::mt19937_64& rng,
                        std::vector<SurfacePoint>* points) const;
  void SampleWallPoints(const Building& b, int side, double density_per_m2, std::mt19937_64& rng,
                        std::vector<SurfacePoint>* points) const;

  TerrainOptions options_;
  Eigen::AlignedBox2d extent_;
  int nx_ = 0, ny_ = 0;  // height grid nodes
  std::vector<float> heights_;
  double mean_height_ = 0.0, min_height_ = 0.0, max_height_ = 0.0;
  std::vector<Building> buildings_;
  // Coarse grid for occlusion: max heights and building lists (CSR).
  static constexpr double kCoarseCellM = 16.0;
  // A segment shorter (horizontally) than kRegionCells cells that rises above
  // the regional maximum at its start is free from there on.
  static constexpr int kRegionCells = 8;
  int coarse_nx_ = 0, coarse_ny_ = 0;
  std::vector<CoarseCell> coarse_cells_;
  std::vector<uint32_t> coarse_building_ids_;
};

// Uniform grid over points (east, north) for footprint queries.
class PointGrid {
 public:
  PointGrid(const std::vector<SurfacePoint>& points, const Eigen::AlignedBox2d& extent,
            double cell_size_m);
  // Calls visit(point_index) for every point whose cell overlaps `box`.
  template <typename Visitor>
  void ForEachIn(const Eigen::AlignedBox2d& box, Visitor&& visit) const {
    const int x0 = CellX(box.min().x()), x1 = CellX(box.max().x());
    const int y0 = CellY(box.min().y()), y1 = CellY(box.max().y());
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        const size_t cell = static_cast<size_t>(y) * nx_ + x;
        for (uint32_t k = cell_start_[cell]; k < cell_start_[cell + 1]; ++k) visit(indices_[k]);
      }
    }
  }

 private:
  int CellX(double east) const;
  int CellY(double north) const;
  Eigen::Vector2d origin_;
  double cell_size_;
  int nx_ = 0, ny_ = 0;
  std::vector<uint32_t> cell_start_;
  std::vector<uint32_t> indices_;
};

}  // namespace deepaat::sim
