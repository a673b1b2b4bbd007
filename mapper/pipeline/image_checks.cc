#include "mapper/pipeline/image_checks.h"

#include <cstdio>
#include <sstream>
#include <unordered_map>
#include <unordered_set>

namespace deepaat {
namespace {

// Per image: number of observations and their summed pixel error.
struct ImageResiduals {
  size_t num_observations = 0;
  double sum_error_px = 0.0;
};

std::unordered_map<uint32_t, ImageResiduals> ComputeImageResiduals(const SparseModel& model) {
  std::unordered_map<uint32_t, ImageResiduals> residuals;
  for (const ModelPoint3D& point : model.points3D) {
    for (const TrackElement& element : point.track) {
      const ModelImage* image = model.FindImage(element.image_id);
      if (image == nullptr) continue;
      const Camera* camera = model.FindCamera(image->camera_id);
      const Eigen::Vector3d xc = image->Rotation() * point.xyz + image->tvec;
      ImageResiduals& r = residuals[element.image_id];
      ++r.num_observations;
      if (xc.z() <= 0) {
        r.sum_error_px += 1e6;  // behind the camera: fails any threshold
        continue;
      }
      const Eigen::Vector2d projected = camera->CamToImage(xc.hnormalized());
      r.sum_error_px += (projected - image->points2D[element.point2D_idx].xy).norm();
    }
  }
  return residuals;
}

}  // namespace

void RemoveImages(const std::vector<uint32_t>& image_ids, SparseModel* model) {
  if (image_ids.empty()) return;
  const std::unordered_set<uint32_t> removed(image_ids.begin(), image_ids.end());
  std::vector<ModelImage> kept_images;
  for (ModelImage& image : model->images) {
    if (!removed.count(image.image_id)) kept_images.push_back(std::move(image));
  }
  model->images = std::move(kept_images);
  model->RebuildIndex();
  std::vector<ModelPoint3D> kept_points;
  for (ModelPoint3D& point : model->points3D) {
    std::vector<TrackElement> track;
    for (const TrackElement& element : point.track) {
      if (!removed.count(element.image_id)) track.push_back(element);
    }
    if (track.size() >= 2) {
      point.track = std::move(track);
      kept_points.push_back(std::move(point));
    } else {
      for (const TrackElement& element : track) {
        model->FindImage(element.image_id)->points2D[element.point2D_idx].point3D_id =
            kInvalidPoint3DId;
      }
    }
  }
  model->points3D = std::move(kept_points);
  model->RebuildIndex();
}

std::vector<ImageCheckResult> CheckImages(const ImageCheckOptions& options, const GpsPriors* gps,
                                          const std::vector<std::vector<uint32_t>>& cluster_image_ids,
                                          SparseModel* model) {
  const auto residuals = ComputeImageResiduals(*model);
  std::vector<ImageCheckResult> failed;
  std::vector<uint32_t> failed_ids;
  for (const ModelImage& image : model->images) {
    const auto it = residuals.find(image.image_id);
    const ImageResiduals r = it == residuals.end() ? ImageResiduals() : it->second;
    std::ostringstream reason;
    if (r.num_observations < size_t(options.min_num_observations)) {
      reason << r.num_observations << " observations < " << options.min_num_observations;
    } else if (r.sum_error_px / r.num_observations > options.max_mean_reproj_error_px) {
      reason << "mean reprojection error " << r.sum_error_px / r.num_observations << " px > "
             << options.max_mean_reproj_error_px;
    } else if (gps != nullptr && options.max_gps_distance_m > 0) {
      const auto prior = gps->find(image.image_id);
      if (prior != gps->end()) {
        const double distance = (image.ProjectionCenter() - prior->second).norm();
        if (distance > options.max_gps_distance_m) {
          reason << "centre " << distance << " m from its GPS > " << options.max_gps_distance_m;
        }
      }
    }
    if (reason.str().empty()) continue;
    failed.push_back({image.name, reason.str()});
    failed_ids.push_back(image.image_id);
    std::printf("  image %s left unregistered: %s\n", image.name.c_str(), reason.str().c_str());
  }
  const std::unordered_set<uint32_t> failed_set(failed_ids.begin(), failed_ids.end());
  for (size_t c = 0; c < cluster_image_ids.size(); ++c) {
    size_t lost = 0;
    for (uint32_t id : cluster_image_ids[c]) lost += failed_set.count(id);
    if (lost > 0) {
      std::printf("  cluster %zu: %zu of %zu images failed the checks\n", c + 1, lost,
                  cluster_image_ids[c].size());
    }
  }
  RemoveImages(failed_ids, model);
  return failed;
}

}  // namespace deepaat
