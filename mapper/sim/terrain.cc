#include "mapper/sim/terrain.h"

#include <algorithm>
#include <cmath>

#include "mapper/sim/random.h"

namespace deepaat::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Feature blobs: median 7 cm (about 2.4 px at 100 m with f = 3400 px).
float SampleBlobScale(std::mt19937_64& rng) {
  return static_cast<float>(std::exp(std::log(0.07) + Normal(rng, 0.5)));
}

void SetColor(SurfacePoint* point, double r, double g, double b, std::mt19937_64& rng) {
  const double shade = Uniform(rng, 0.75, 1.15);
  point->rgb[0] = static_cast<uint8_t>(std::clamp(r * shade, 0.0, 255.0));
  point->rgb[1] = static_cast<uint8_t>(std::clamp(g * shade, 0.0, 255.0));
  point->rgb[2] = static_cast<uint8_t>(std::clamp(b * shade, 0.0, 255.0));
}

}  // namespace

Eigen::Vector2d Building::ToLocal(const Eigen::Vector2d& xy) const {
  const Eigen::Vector2d d = xy - center;
  const double c = std::cos(yaw), s = std::sin(yaw);
  return Eigen::Vector2d(c * d.x() + s * d.y(), -s * d.x() + c * d.y());
}

Eigen::Vector2d Building::ToWorld(const Eigen::Vector2d& local) const {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return center + Eigen::Vector2d(c * local.x() - s * local.y(), s * local.x() + c * local.y());
}

bool Building::ContainsXY(const Eigen::Vector2d& xy) const {
  const Eigen::Vector2d local = ToLocal(xy);
  return std::abs(local.x()) < half_size.x() && std::abs(local.y()) < half_size.y();
}

Terrain Terrain::Generate(const TerrainOptions& options, const Eigen::AlignedBox2d& extent,
                          std::mt19937_64& rng) {
  Terrain terrain;
  terrain.options_ = options;
  terrain.extent_ = extent;
  const double res = options.resolution_m;
  terrain.nx_ = static_cast<int>(std::ceil(extent.sizes().x() / res)) + 1;
  terrain.ny_ = static_cast<int>(std::ceil(extent.sizes().y() / res)) + 1;
  terrain.heights_.assign(static_cast<size_t>(terrain.nx_) * terrain.ny_, 0.0f);
  terrain.AddRelief(rng);
  if (options.hill_height_m > 0 && options.hill_width_m > 0) terrain.AddHills(rng);
  terrain.ComputeHeightRange();
  terrain.PlaceBuildings(rng);
  terrain.BuildCoarseGrid();
  return terrain;
}

Eigen::Vector2d Terrain::NodePosition(int x, int y) const {
  return extent_.min() + Eigen::Vector2d(x * options_.resolution_m, y * options_.resolution_m);
}

// Relief: two plane waves of 40-120 m wavelength.
void Terrain::AddRelief(std::mt19937_64& rng) {
  struct Wave {
    Eigen::Vector2d k;
    double phase, amplitude;
  };
  std::vector<Wave> waves;
  for (int w = 0; w < 2; ++w) {
    const double azimuth = Uniform(rng, 0.0, 2 * kPi);
    const double wavelength = Uniform(rng, 40.0, 120.0);
    waves.push_back({Eigen::Vector2d(std::cos(azimuth), std::sin(azimuth)) * 2 * kPi / wavelength,
                     Uniform(rng, 0.0, 2 * kPi), options_.roughness_m / std::sqrt(2.0)});
  }
  for (int y = 0; y < ny_; ++y) {
    for (int x = 0; x < nx_; ++x) {
      const Eigen::Vector2d p = NodePosition(x, y);
      double h = 0.0;
      for (const Wave& wave : waves) h += wave.amplitude * std::sin(wave.k.dot(p) + wave.phase);
      heights_[static_cast<size_t>(y) * nx_ + x] = static_cast<float>(h);
    }
  }
}

// Hills: Gaussian bumps, one per (2 * width)^2 on average, evaluated within 3 sigma.
void Terrain::AddHills(std::mt19937_64& rng) {
  const double width = options_.hill_width_m, res = options_.resolution_m;
  const Eigen::AlignedBox2d hill_area(extent_.min().array() - 2 * width,
                                      extent_.max().array() + 2 * width);
  const double cell = 2 * width;
  const int num_hills = std::max(1, StochasticRound(rng, hill_area.volume() / (cell * cell)));
  for (int k = 0; k < num_hills; ++k) {
    const Eigen::Vector2d c(Uniform(rng, hill_area.min().x(), hill_area.max().x()),
                            Uniform(rng, hill_area.min().y(), hill_area.max().y()));
    const double sigma = width * Uniform(rng, 0.6, 1.4);
    const double amplitude = Normal(rng, options_.hill_height_m);
    const int x0 = std::max(0, static_cast<int>((c.x() - 3 * sigma - extent_.min().x()) / res));
    const int x1 =
        std::min(nx_ - 1, static_cast<int>((c.x() + 3 * sigma - extent_.min().x()) / res));
    const int y0 = std::max(0, static_cast<int>((c.y() - 3 * sigma - extent_.min().y()) / res));
    const int y1 =
        std::min(ny_ - 1, static_cast<int>((c.y() + 3 * sigma - extent_.min().y()) / res));
    const double inv = -0.5 / (sigma * sigma);
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        heights_[static_cast<size_t>(y) * nx_ + x] +=
            static_cast<float>(amplitude * std::exp(inv * (NodePosition(x, y) - c).squaredNorm()));
      }
    }
  }
}

void Terrain::ComputeHeightRange() {
  double sum = 0.0;
  min_height_ = 1e30;
  max_height_ = -1e30;
  for (float h : heights_) {
    sum += h;
    min_height_ = std::min(min_height_, static_cast<double>(h));
    max_height_ = std::max(max_height_, static_cast<double>(h));
  }
  mean_height_ = sum / heights_.size();
}

// Buildings: non-overlapping boxes standing on the lowest ground under them.
void Terrain::PlaceBuildings(std::mt19937_64& rng) {
  const TerrainOptions& options = options_;
  const Eigen::AlignedBox2d& extent = extent_;
  const int num_buildings =
      StochasticRound(rng, options.building_density_per_ha * extent.volume() / 1e4);
  for (int attempt = 0;
       attempt < 4 * num_buildings && static_cast<int>(buildings_.size()) < num_buildings;
       ++attempt) {
    Building b;
    b.half_size = 0.5 * Eigen::Vector2d(
                            Uniform(rng, options.building_min_size_m, options.building_max_size_m),
                            Uniform(rng, options.building_min_size_m, options.building_max_size_m));
    const double margin = b.half_size.norm();
    b.center = Eigen::Vector2d(Uniform(rng, extent.min().x() + margin, extent.max().x() - margin),
                               Uniform(rng, extent.min().y() + margin, extent.max().y() - margin));
    b.yaw = Uniform(rng, 0.0, kPi);
    const double height =
        Uniform(rng, options.building_min_height_m, options.building_max_height_m);
    if (IsTooCloseToBuildings(b)) continue;
    b.base_z = LowestGroundUnder(b);
    b.top_z = b.base_z + height;
    max_height_ = std::max(max_height_, b.top_z);
    buildings_.push_back(b);
  }
}

// 3 m apart at least, measured between the buildings' circumcircles.
bool Terrain::IsTooCloseToBuildings(const Building& building) const {
  const double margin = building.half_size.norm();
  for (const Building& other : buildings_) {
    if ((other.center - building.center).norm() < margin + other.half_size.norm() + 3.0) {
      return true;
    }
  }
  return false;
}

// Lowest of the ground under the centre and the four corners.
double Terrain::LowestGroundUnder(const Building& building) const {
  double base = GroundHeight(building.center.x(), building.center.y());
  for (int sx = -1; sx <= 1; sx += 2) {
    for (int sy = -1; sy <= 1; sy += 2) {
      const Eigen::Vector2d corner = building.ToWorld(
          Eigen::Vector2d(sx * building.half_size.x(), sy * building.half_size.y()));
      base = std::min(base, GroundHeight(corner.x(), corner.y()));
    }
  }
  return base;
}

void Terrain::BuildCoarseGrid() {
  coarse_nx_ = static_cast<int>(std::ceil(extent_.sizes().x() / kCoarseCellM)) + 1;
  coarse_ny_ = static_cast<int>(std::ceil(extent_.sizes().y() / kCoarseCellM)) + 1;
  const size_t num_cells = static_cast<size_t>(coarse_nx_) * coarse_ny_;
  std::vector<float> cell_max(num_cells, -1e30f);
  const double res = options_.resolution_m;
  for (int y = 0; y < ny_; ++y) {
    for (int x = 0; x < nx_; ++x) {
      const int cx = std::min(coarse_nx_ - 1, static_cast<int>(x * res / kCoarseCellM));
      const int cy = std::min(coarse_ny_ - 1, static_cast<int>(y * res / kCoarseCellM));
      float& m = cell_max[static_cast<size_t>(cy) * coarse_nx_ + cx];
      m = std::max(m, heights_[static_cast<size_t>(y) * nx_ + x]);
    }
  }
  std::vector<std::vector<uint32_t>> cell_buildings(num_cells);
  for (size_t b = 0; b < buildings_.size(); ++b) {
    const Building& building = buildings_[b];
    const double r = building.half_size.norm();
    const int x0 =
        std::max(0, static_cast<int>((building.center.x() - r - extent_.min().x()) / kCoarseCellM));
    const int x1 =
        std::min(coarse_nx_ - 1,
                 static_cast<int>((building.center.x() + r - extent_.min().x()) / kCoarseCellM));
    const int y0 =
        std::max(0, static_cast<int>((building.center.y() - r - extent_.min().y()) / kCoarseCellM));
    const int y1 =
        std::min(coarse_ny_ - 1,
                 static_cast<int>((building.center.y() + r - extent_.min().y()) / kCoarseCellM));
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        const size_t cell = static_cast<size_t>(y) * coarse_nx_ + x;
        cell_buildings[cell].push_back(static_cast<uint32_t>(b));
        cell_max[cell] = std::max(cell_max[cell], static_cast<float>(building.top_z));
      }
    }
  }
  coarse_cells_.assign(num_cells, CoarseCell());
  coarse_building_ids_.clear();
  for (int y = 0; y < coarse_ny_; ++y) {
    for (int x = 0; x < coarse_nx_; ++x) {
      CoarseCell& cell = coarse_cells_[static_cast<size_t>(y) * coarse_nx_ + x];
      // Dilate by one cell: bilinear interpolation reaches across cell borders.
      float m = -1e30f;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= coarse_nx_ || yy >= coarse_ny_) continue;
          m = std::max(m, cell_max[static_cast<size_t>(yy) * coarse_nx_ + xx]);
        }
      }
      cell.max_height = m;
      float regional = -1e30f;
      for (int yy = std::max(0, y - kRegionCells); yy <= std::min(coarse_ny_ - 1, y + kRegionCells);
           ++yy) {
        for (int xx = std::max(0, x - kRegionCells);
             xx <= std::min(coarse_nx_ - 1, x + kRegionCells); ++xx) {
          regional = std::max(regional, cell_max[static_cast<size_t>(yy) * coarse_nx_ + xx]);
        }
      }
      cell.regional_max_height = regional;
      const auto& ids = cell_buildings[static_cast<size_t>(y) * coarse_nx_ + x];
      cell.first_building = static_cast<uint32_t>(coarse_building_ids_.size());
      cell.num_buildings = static_cast<uint32_t>(ids.size());
      coarse_building_ids_.insert(coarse_building_ids_.end(), ids.begin(), ids.end());
    }
  }
}

double Terrain::GroundHeight(double east, double north) const {
  const double fx = std::clamp((east - extent_.min().x()) / options_.resolution_m, 0.0,
                               static_cast<double>(nx_ - 1));
  const double fy = std::clamp((north - extent_.min().y()) / options_.resolution_m, 0.0,
                               static_cast<double>(ny_ - 1));
  // The grid has at least 2 x 2 nodes (Generate adds one beyond the extent).
  const int x0 = std::min(static_cast<int>(fx), nx_ - 2);
  const int y0 = std::min(static_cast<int>(fy), ny_ - 2);
  const int x1 = x0 + 1, y1 = y0 + 1;
  const double ax = fx - x0, ay = fy - y0;
  const auto h = [&](int x, int y) { return heights_[static_cast<size_t>(y) * nx_ + x]; };
  return (1 - ay) * ((1 - ax) * h(x0, y0) + ax * h(x1, y0)) +
         ay * ((1 - ax) * h(x0, y1) + ax * h(x1, y1));
}

const Terrain::CoarseCell* Terrain::CoarseCellAt(double east, double north) const {
  const int x = static_cast<int>(std::floor((east - extent_.min().x()) / kCoarseCellM));
  const int y = static_cast<int>(std::floor((north - extent_.min().y()) / kCoarseCellM));
  if (x < 0 || y < 0 || x >= coarse_nx_ || y >= coarse_ny_) return nullptr;
  return &coarse_cells_[static_cast<size_t>(y) * coarse_nx_ + x];
}

int Terrain::BuildingAt(const Eigen::Vector2d& xy) const {
  const CoarseCell* cell = CoarseCellAt(xy.x(), xy.y());
  if (cell == nullptr) return -1;
  for (uint32_t k = 0; k < cell->num_buildings; ++k) {
    const uint32_t b = coarse_building_ids_[cell->first_building + k];
    if (buildings_[b].ContainsXY(xy)) return static_cast<int>(b);
  }
  return -1;
}

bool Terrain::IsOccluded(const Eigen::Vector3d& from, const Eigen::Vector3d& to) const {
  const Eigen::Vector3d d = to - from;
  const double length = d.norm();
  const double step = options_.resolution_m;
  double free_above = max_height_;
  const CoarseCell* start = CoarseCellAt(from.x(), from.y());
  if (start != nullptr && d.head<2>().norm() < (kRegionCells - 1) * kCoarseCellM) {
    free_above = start->regional_max_height;
  }
  for (double s = 0.5 * step; s < length; s += step) {
    const Eigen::Vector3d p = from + d * (s / length);
    if (p.z() > free_above && d.z() >= 0) return false;
    const CoarseCell* cell = CoarseCellAt(p.x(), p.y());
    if (cell == nullptr) return false;  // left the modelled area: nothing blocks
    if (p.z() > cell->max_height) continue;
    if (p.z() < GroundHeight(p.x(), p.y())) return true;
    for (uint32_t k = 0; k < cell->num_buildings; ++k) {
      const Building& b = buildings_[coarse_building_ids_[cell->first_building + k]];
      if (p.z() < b.top_z && p.z() > b.base_z && b.ContainsXY(p.head<2>())) return true;
    }
  }
  return false;
}

std::vector<SurfacePoint> Terrain::SamplePoints(double density_per_m2, std::mt19937_64& rng) const {
  std::vector<SurfacePoint> points;
  points.reserve(static_cast<size_t>(density_per_m2 * extent_.volume() * 1.1));
  SampleGroundPoints(density_per_m2, rng, &points);
  // Buildings: roof points (grey or red tiles) and wall points (light plaster).
  for (const Building& b : buildings_) {
    SampleRoofPoints(b, density_per_m2, rng, &points);
    for (int side = 0; side < 4; ++side) SampleWallPoints(b, side, density_per_m2, rng, &points);
  }
  return points;
}

// Ground: fields and grass, greens and browns.
void Terrain::SampleGroundPoints(double density_per_m2, std::mt19937_64& rng,
                                 std::vector<SurfacePoint>* points) const {
  const int num_ground = StochasticRound(rng, density_per_m2 * extent_.volume());
  for (int k = 0; k < num_ground; ++k) {
    const Eigen::Vector2d xy(Uniform(rng, extent_.min().x(), extent_.max().x()),
                             Uniform(rng, extent_.min().y(), extent_.max().y()));
    const float scale = SampleBlobScale(rng);
    const float orientation = static_cast<float>(Uniform(rng, 0.0, 2 * kPi));
    if (BuildingAt(xy) >= 0) continue;
    SurfacePoint point;
    point.xyz = Eigen::Vector3d(xy.x(), xy.y(), GroundHeight(xy.x(), xy.y()));
    const double e = 0.5 * options_.resolution_m;
    const Eigen::Vector3d normal(
        GroundHeight(xy.x() - e, xy.y()) - GroundHeight(xy.x() + e, xy.y()),
        GroundHeight(xy.x(), xy.y() - e) - GroundHeight(xy.x(), xy.y() + e), 2 * e);
    point.normal = normal.normalized().cast<float>();
    point.scale_m = scale;
    point.orientation = orientation;
    point.kind = SurfaceKind::kGround;
    if (Bernoulli(rng, 0.6)) {
      SetColor(&point, 95, 130, 60, rng);
    } else {
      SetColor(&point, 150, 125, 90, rng);
    }
    points->push_back(point);
  }
}

void Terrain::SampleRoofPoints(const Building& b, double density_per_m2, std::mt19937_64& rng,
                               std::vector<SurfacePoint>* points) const {
  const bool red_roof = Bernoulli(rng, 0.5);
  const int num_roof = StochasticRound(rng, density_per_m2 * 4 * b.half_size.prod());
  for (int k = 0; k < num_roof; ++k) {
    SurfacePoint point;
    const Eigen::Vector2d local(Uniform(rng, -b.half_size.x(), b.half_size.x()),
                                Uniform(rng, -b.half_size.y(), b.half_size.y()));
    point.xyz << b.ToWorld(local), b.top_z;
    point.scale_m = SampleBlobScale(rng);
    point.orientation = static_cast<float>(Uniform(rng, 0.0, 2 * kPi));
    point.kind = SurfaceKind::kRoof;
    if (red_roof) {
      SetColor(&point, 165, 70, 50, rng);
    } else {
      SetColor(&point, 120, 120, 125, rng);
    }
    points->push_back(point);
  }
}

// Wall `side` lies at local x = +-hx (side 0, 1) or y = +-hy (side 2, 3).
void Terrain::SampleWallPoints(const Building& b, int side, double density_per_m2,
                               std::mt19937_64& rng, std::vector<SurfacePoint>* points) const {
  const int axis = side / 2;
  const double sign = side % 2 == 0 ? 1.0 : -1.0;
  const double half_length = b.half_size[1 - axis];
  const double area = 2 * half_length * (b.top_z - b.base_z);
  Eigen::Vector2d local_normal = Eigen::Vector2d::Zero();
  local_normal[axis] = sign;
  const Eigen::Vector2d normal_xy = b.ToWorld(local_normal) - b.center;
  const int num_wall = StochasticRound(rng, density_per_m2 * area);
  for (int k = 0; k < num_wall; ++k) {
    Eigen::Vector2d local;
    local[axis] = sign * b.half_size[axis];
    local[1 - axis] = Uniform(rng, -half_length, half_length);
    const double z = Uniform(rng, b.base_z, b.top_z);
    const float scale = SampleBlobScale(rng);
    const float orientation = static_cast<float>(Uniform(rng, 0.0, 2 * kPi));
    const Eigen::Vector2d xy = b.ToWorld(local);
    if (z < GroundHeight(xy.x(), xy.y())) continue;  // below the sloping ground
    SurfacePoint point;
    point.xyz << xy, z;
    point.normal = Eigen::Vector3f(normal_xy.x(), normal_xy.y(), 0.0f);
    point.scale_m = scale;
    point.orientation = orientation;
    point.kind = SurfaceKind::kWall;
    SetColor(&point, 200, 190, 170, rng);
    points->push_back(point);
  }
}

PointGrid::PointGrid(const std::vector<SurfacePoint>& points, const Eigen::AlignedBox2d& extent,
                     double cell_size_m)
    : origin_(extent.min()), cell_size_(cell_size_m) {
  nx_ = static_cast<int>(std::ceil(extent.sizes().x() / cell_size_)) + 1;
  ny_ = static_cast<int>(std::ceil(extent.sizes().y() / cell_size_)) + 1;
  const size_t num_cells = static_cast<size_t>(nx_) * ny_;
  cell_start_.assign(num_cells + 1, 0);
  std::vector<uint32_t> cell_of(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    cell_of[i] = static_cast<uint32_t>(CellY(points[i].xyz.y())) * nx_ +
                 static_cast<uint32_t>(CellX(points[i].xyz.x()));
    ++cell_start_[cell_of[i] + 1];
  }
  for (size_t c = 0; c < num_cells; ++c) cell_start_[c + 1] += cell_start_[c];
  indices_.resize(points.size());
  std::vector<uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (size_t i = 0; i < points.size(); ++i)
    indices_[fill[cell_of[i]]++] = static_cast<uint32_t>(i);
}

int PointGrid::CellX(double east) const {
  return std::clamp(static_cast<int>(std::floor((east - origin_.x()) / cell_size_)), 0, nx_ - 1);
}

int PointGrid::CellY(double north) const {
  return std::clamp(static_cast<int>(std::floor((north - origin_.y()) / cell_size_)), 0, ny_ - 1);
}

}  // namespace deepaat::sim
