#include "mapper/sfm/observation_filters.h"

#include <cmath>
#include <unordered_map>
#include <vector>

#include "mapper/sfm/triangulation.h"

namespace deepaat {
namespace {

template <typename Predicate>
size_t RemovePoints(Reconstruction* model, Predicate drop) {
  size_t kept = 0, removed = 0;
  for (size_t p = 0; p < model->points3D.size(); ++p) {
    Point3D& point = model->points3D[p];
    if (drop(point)) {
      for (const TrackElement& element : point.track) {
        model->FindImage(element.image_id)->points2D[element.point2D_idx].point3D_id =
            kInvalidPoint3DId;
      }
      ++removed;
      continue;
    }
    if (kept != p) model->points3D[kept] = std::move(point);
    ++kept;
  }
  model->points3D.resize(kept);
  model->RebuildIndex();
  return removed;
}

}  // namespace

size_t FilterObservationsByReprojError(double max_error_px, Reconstruction* model) {
  model->RebuildIndex();
  const ReprojectionErrors reprojection(*model);
  const double max_sq = max_error_px * max_error_px;
  size_t removed = 0;
  for (Point3D& point : model->points3D) {
    std::vector<TrackElement> kept;
    kept.reserve(point.track.size());
    double error_sum = 0.0;
    for (const TrackElement& element : point.track) {
      const double sq = reprojection.Squared(element, point.point3D_id, point.xyz);
      if (sq <= max_sq) {
        kept.push_back(element);
        error_sum += std::sqrt(sq);
      } else {
        model->FindImage(element.image_id)->points2D[element.point2D_idx].point3D_id =
            kInvalidPoint3DId;
        ++removed;
      }
    }
    point.track = std::move(kept);
    point.error = point.track.empty() ? -1.0 : error_sum / point.track.size();
  }
  // A point left with one observation goes too; that observation counts.
  for (const Point3D& point : model->points3D) removed += point.track.size() == 1;
  RemovePoints(model, [](const Point3D& point) { return point.track.size() < 2; });
  return removed;
}

size_t FilterPointsByTriangulationAngle(double min_angle_deg, Reconstruction* model) {
  model->RebuildIndex();
  std::unordered_map<uint32_t, Eigen::Vector3d> centers;
  for (const Image& image : model->images) centers[image.image_id] = image.ProjectionCenter();
  std::vector<Eigen::Vector3d> track_centers;
  return RemovePoints(model, [&](const Point3D& point) {
    track_centers.clear();
    for (const TrackElement& element : point.track) {
      track_centers.push_back(centers.at(element.image_id));
    }
    return MaxTriangulationAngleDeg(track_centers, point.xyz) < min_angle_deg;
  });
}

}  // namespace deepaat
