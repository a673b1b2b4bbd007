#include "mapper/pipeline/image_checks.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <unordered_map>
#include <unordered_set>

#include "colmap_ext/util/logging.h"
#include "colmap_ext/util/option_check.h"
#include "colmap_ext/util/threading.h"
#include "mapper/pipeline/rotation_guard.h"

namespace deepaat {
namespace {

// Per image: number of observations, their summed pixel error and the
// moments of their pixel positions.
struct ImageResiduals {
  size_t num_observations = 0;
  double sum_error_px = 0.0;
  Eigen::Vector2d sum_xy = Eigen::Vector2d::Zero();
  Eigen::Matrix2d sum_xy_xy = Eigen::Matrix2d::Zero();

  // Standard deviation of the pixel positions along their weaker axis.
  double MinorSpreadPx() const {
    if (num_observations < 2) return 0.0;
    const double n = static_cast<double>(num_observations);
    const Eigen::Vector2d mean = sum_xy / n;
    const Eigen::Matrix2d covariance = sum_xy_xy / n - mean * mean.transpose();
    return std::sqrt(std::max(
        0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(covariance).eigenvalues().minCoeff()));
  }
};

std::unordered_map<uint32_t, ImageResiduals> ComputeImageResiduals(const Reconstruction& model) {
  std::unordered_map<uint32_t, ImageResiduals> residuals;
  const ReprojectionErrors reprojection(model);
  for (const Point3D& point : model.points3D) {
    for (const TrackElement& element : point.track) {
      const Image* image = model.FindImage(element.image_id);
      if (image == nullptr) continue;
      const Eigen::Vector2d& xy = image->points2D[element.point2D_idx].xy;
      ImageResiduals& r = residuals[element.image_id];
      ++r.num_observations;
      // Behind the camera counts as infinitely wrong (fails any threshold).
      r.sum_error_px += std::sqrt(reprojection.Squared(element, point.point3D_id, point.xyz));
      r.sum_xy += xy;
      r.sum_xy_xy += xy * xy.transpose();
    }
  }
  return residuals;
}

// The matcher estimated each pair's geometry through the database's
// intrinsics; where the BA moved them (isfm: prior 1,829 px and no
// distortion, refined 1,548 px and k = -0.14) that geometry can be off by
// degrees and contradict correct rotations. A pair that disagrees with the
// model is refitted through the model's cameras, from its matcher pose,
// before it counts against an image.
void RefitDisagreeingPairs(const ImageCheckOptions& options, const Scene& scene,
                           const Reconstruction& model,
                           const std::vector<std::vector<uint32_t>>& image_tracks,
                           const std::vector<uint32_t>& images,
                           const std::vector<Eigen::Matrix3d>& rotations,
                           std::vector<RelativePose>* edges) {
  std::vector<size_t> disagreeing;
  for (size_t e = 0; e < edges->size(); ++e) {
    const RelativePose& edge = (*edges)[e];
    if (RotationAngleDeg(rotations[edge.j], edge.R_ij * rotations[edge.i]) >
        options.max_pair_rotation_disagreement_deg) {
      disagreeing.push_back(e);
    }
  }
  auto camera_of = [&](uint32_t local) -> const Camera& {
    return *model.FindCamera(model.FindImage(scene.images[images[local]].image_id)->camera_id);
  };
  ParallelForEach(disagreeing.size(), options.num_threads, [&](size_t k) {
    RelativePose& edge = (*edges)[disagreeing[k]];
    RefitRelativePose(scene, image_tracks, images[edge.i], images[edge.j], camera_of(edge.i),
                      camera_of(edge.j), options.pairs, &edge);
  });
}

// Per model image: false when its verified pairs contradict its rotation
// (RotationsSupportedByPairs); images without judged pairs pass.
std::unordered_map<uint32_t, bool> RotationsSupported(const ImageCheckOptions& options,
                                                      const Scene& scene,
                                                      const Reconstruction& model) {
  std::unordered_map<uint32_t, bool> supported;
  if (!options.PairRotationCheckOn()) return supported;
  std::vector<uint32_t> images;  // scene indices of the model's images
  std::vector<Eigen::Matrix3d> rotations;
  for (size_t i = 0; i < scene.images.size(); ++i) {
    const Image* image = model.FindImage(scene.images[i].image_id);
    if (image == nullptr) continue;
    images.push_back(static_cast<uint32_t>(i));
    rotations.push_back(image->Rotation());
  }
  RelativePoseOptions pairs = options.pairs;
  pairs.num_threads = options.num_threads;
  const std::vector<std::vector<uint32_t>> image_tracks = BuildImageTrackIndex(scene);
  std::vector<RelativePose> edges =
      EstimateClusterRelativePoses(scene, image_tracks, images, pairs);
  RefitDisagreeingPairs(options, scene, model, image_tracks, images, rotations, &edges);
  const std::vector<bool> ok =
      RotationsSupportedByPairs(edges, rotations, options.max_pair_rotation_disagreement_deg);
  for (size_t k = 0; k < images.size(); ++k) supported[scene.images[images[k]].image_id] = ok[k];
  return supported;
}

// Why `camera`'s intrinsics are bogus (COLMAP's HasBogusParams), or "".
std::string BogusIntrinsics(const ImageCheckOptions& options, const Camera& camera) {
  const double larger_side = static_cast<double>(std::max(camera.width, camera.height));
  std::ostringstream reason;
  reason.precision(4);
  for (const int idx : camera.FocalLengthIdxs()) {
    const double ratio = camera.params[idx] / larger_side;
    if (ratio < options.min_focal_length_ratio || ratio > options.max_focal_length_ratio) {
      reason << "camera " << camera.camera_id << " has a bogus focal length (" << camera.params[idx]
             << " px, " << ratio << "x its larger side; allowed " << options.min_focal_length_ratio
             << "-" << options.max_focal_length_ratio << "x)";
      return reason.str();
    }
  }
  for (const int idx : camera.ExtraParamsIdxs()) {
    if (std::abs(camera.params[idx]) > options.max_extra_param) {
      reason << "camera " << camera.camera_id << " has a bogus distortion parameter ("
             << camera.params[idx] << "; allowed magnitude " << options.max_extra_param << ")";
      return reason.str();
    }
  }
  return reason.str();
}

}  // namespace

void RemoveImages(const std::vector<uint32_t>& image_ids, Reconstruction* model) {
  if (image_ids.empty()) return;
  const std::unordered_set<uint32_t> removed(image_ids.begin(), image_ids.end());
  std::vector<Image> kept_images;
  for (Image& image : model->images) {
    if (!removed.count(image.image_id)) kept_images.push_back(std::move(image));
  }
  model->images = std::move(kept_images);
  model->RebuildIndex();
  std::vector<Point3D> kept_points;
  for (Point3D& point : model->points3D) {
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

std::vector<ImageCheckResult> CheckImages(
    const ImageCheckOptions& options, const Scene& scene,
    const std::vector<std::vector<uint32_t>>& cluster_image_ids, Reconstruction* model) {
  model->RebuildIndex();
  const auto residuals = ComputeImageResiduals(*model);
  const auto supported = RotationsSupported(options, scene, *model);
  std::vector<ImageCheckResult> failed;
  std::vector<uint32_t> failed_ids;
  for (const Image& image : model->images) {
    const auto it = residuals.find(image.image_id);
    const ImageResiduals r = it == residuals.end() ? ImageResiduals() : it->second;
    const Camera* camera = model->FindCamera(image.camera_id);
    const double min_spread_px =
        options.min_observation_spread * std::max(camera->width, camera->height);
    const auto pairs = supported.find(image.image_id);
    std::ostringstream reason;
    reason.precision(3);
    const std::string bogus = BogusIntrinsics(options, *camera);
    if (!bogus.empty()) {
      reason << bogus;
    } else if (r.num_observations < size_t(options.min_num_observations)) {
      reason << r.num_observations << " observations < " << options.min_num_observations;
    } else if (r.MinorSpreadPx() < min_spread_px) {
      reason << "observations spread " << r.MinorSpreadPx() << " px < " << min_spread_px
             << " px: they do not determine its pose";
    } else if (r.sum_error_px / r.num_observations > options.max_mean_reproj_error_px) {
      reason << "mean reprojection error " << r.sum_error_px / r.num_observations << " px > "
             << options.max_mean_reproj_error_px;
    } else if (pairs != supported.end() && !pairs->second) {
      reason << "rotation contradicted by most of its verified pairs (> "
             << options.max_pair_rotation_disagreement_deg << " deg)";
    }
    if (reason.str().empty()) continue;
    failed.push_back({image.name, reason.str()});
    failed_ids.push_back(image.image_id);
    LOG(INFO) << "  image " << image.name << " left unregistered: " << reason.str();
  }
  const std::unordered_set<uint32_t> failed_set(failed_ids.begin(), failed_ids.end());
  for (size_t c = 0; c < cluster_image_ids.size(); ++c) {
    size_t lost = 0;
    for (uint32_t id : cluster_image_ids[c]) lost += failed_set.count(id);
    if (lost > 0) {
      LOG(INFO) << "  cluster " << c + 1 << ": " << lost << " of " << cluster_image_ids[c].size()
                << " images failed the checks";
    }
  }
  RemoveImages(failed_ids, model);
  return failed;
}

void ImageCheckOptions::Check() const {
  pairs.Check();
  CheckOption(min_num_observations >= 0, min_num_observations, "min_num_observations", ">= 0");
  CheckOption(IsFiniteAtLeast(min_observation_spread, 0), min_observation_spread,
              "min_observation_spread", ">= 0");
  CheckOption(IsFiniteAbove(max_mean_reproj_error_px, 0), max_mean_reproj_error_px,
              "max_mean_reproj_error_px", "> 0");
  CheckOption(IsFiniteAbove(min_focal_length_ratio, 0), min_focal_length_ratio,
              "min_focal_length_ratio", "> 0");
  CheckOption(IsFiniteAbove(max_focal_length_ratio, min_focal_length_ratio), max_focal_length_ratio,
              "max_focal_length_ratio", "> min_focal_length_ratio");
  CheckOption(IsFiniteAbove(max_extra_param, 0), max_extra_param, "max_extra_param", "> 0");
  CheckOption(skip_pair_rotation_check || (IsFiniteAbove(max_pair_rotation_disagreement_deg, 0) &&
                                           max_pair_rotation_disagreement_deg <= 180),
              max_pair_rotation_disagreement_deg, "max_pair_rotation_disagreement_deg",
              "in (0, 180]; skip_pair_rotation_check turns the check off");
}

}  // namespace deepaat
