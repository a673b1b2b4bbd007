#include "mapper/sfm/bundle_adjustment_subset.h"

#include <algorithm>
#include <limits>
#include <numeric>

namespace deepaat {
namespace {

// The grid cells (image position x grid^2 + cell) of a track's
// observations; marks in `use` those whose cell is still below its quota,
// at most `cap`, and returns how many it marked.
size_t UseObservationsInOpenCells(const Reconstruction& model,
                                  const std::unordered_map<uint32_t, size_t>& image_position,
                                  const std::vector<TrackElement>& track, int grid, int per_cell,
                                  size_t cap, const std::vector<int>& cell_count,
                                  std::vector<int>* cells, std::vector<uint8_t>* use) {
  size_t num_used = 0;
  cells->resize(track.size());
  for (size_t k = 0; k < track.size(); ++k) {
    const size_t i = image_position.at(track[k].image_id);
    const Image& image = model.images[i];
    const Camera* camera = model.FindCamera(image.camera_id);
    const Eigen::Vector2d& xy = image.points2D[track[k].point2D_idx].xy;
    const int cx = std::clamp(static_cast<int>(xy.x() * grid / std::max<double>(1, camera->width)),
                              0, grid - 1);
    const int cy = std::clamp(static_cast<int>(xy.y() * grid / std::max<double>(1, camera->height)),
                              0, grid - 1);
    (*cells)[k] = static_cast<int>(i) * grid * grid + cy * grid + cx;
    if (cell_count[(*cells)[k]] < per_cell && num_used < cap) {
      (*use)[k] = 1;
      ++num_used;
    }
  }
  return num_used;
}

// Fills `use` up to the cap with observations spread along the track.
void UseObservationsAlongTrack(size_t cap, std::vector<uint8_t>* use, size_t* num_used) {
  const size_t n = use->size();
  const size_t target = std::min(n, std::max<size_t>(cap, 2));
  for (size_t j = 0; j < target && *num_used < target; ++j) {
    const size_t k = target == n ? j : j * (n - 1) / (target - 1);
    if (!(*use)[k]) {
      (*use)[k] = 1;
      ++*num_used;
    }
  }
}

// Points longest track first, then smallest error.
std::vector<size_t> PointsByTrackLength(const Reconstruction& model) {
  std::vector<size_t> order(model.points3D.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    const size_t la = model.points3D[a].track.size(), lb = model.points3D[b].track.size();
    if (la != lb) return la > lb;
    return model.points3D[a].error < model.points3D[b].error;
  });
  return order;
}

}  // namespace

std::vector<ProblemObservation> SelectProblemObservations(
    const BundleAdjustmentOptions& options, const Reconstruction& model,
    const std::unordered_map<uint32_t, size_t>& image_position,
    std::vector<uint8_t>* refine_alone) {
  const bool all_points = options.max_points_per_image <= 0;
  const size_t cap = options.max_observations_per_point > 1
                         ? static_cast<size_t>(options.max_observations_per_point)
                         : std::numeric_limits<size_t>::max();
  const int grid = std::max(1, options.subset_grid_size);
  const int per_cell =
      std::max(1, (options.max_points_per_image + grid * grid - 1) / (grid * grid));
  std::vector<int> cell_count(all_points ? 0 : model.images.size() * grid * grid, 0);
  refine_alone->assign(model.points3D.size(), 0);
  std::vector<ProblemObservation> observations;
  std::vector<int> cells;
  std::vector<uint8_t> use;
  for (size_t p : PointsByTrackLength(model)) {
    const std::vector<TrackElement>& track = model.points3D[p].track;
    const size_t n = track.size();
    if (n < 2) continue;
    use.assign(n, 0);
    size_t num_used = 0;
    if (!all_points) {
      num_used = UseObservationsInOpenCells(model, image_position, track, grid, per_cell, cap,
                                            cell_count, &cells, &use);
      if (num_used == 0) {
        (*refine_alone)[p] = 1;
        continue;
      }
    }
    UseObservationsAlongTrack(cap, &use, &num_used);
    for (size_t k = 0; k < n; ++k) {
      if (!use[k]) continue;
      if (!all_points) ++cell_count[cells[k]];
      observations.push_back({static_cast<uint32_t>(p),
                              static_cast<uint32_t>(image_position.at(track[k].image_id)),
                              track[k].point2D_idx});
    }
    (*refine_alone)[p] = num_used < n;
  }
  return observations;
}

}  // namespace deepaat
