#include "mapper/pipeline/gps_outliers.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <unordered_map>

#include "colmap_ext/util/logging.h"
#include "colmap_ext/util/math.h"
#include "colmap_ext/util/option_check.h"
#include "colmap_ext/util/threading.h"
#include "mapper/sfm/relative_pose.h"
#include "mapper/sfm/similarity_alignment.h"

namespace deepaat {
namespace {

// The model images with a prior in `gps`, resected.
struct ResectedImages {
  std::vector<uint32_t> image_ids;
  std::vector<Resection> poses;
};

ResectedImages ResectImagesWithGps(const GpsOutlierOptions& options, const Scene& scene,
                                   const std::vector<std::vector<uint32_t>>& image_tracks,
                                   const GpsPriors& gps, const Reconstruction& model,
                                   int num_threads) {
  std::unordered_map<uint32_t, uint32_t> scene_index;
  for (size_t i = 0; i < scene.images.size(); ++i) scene_index[scene.images[i].image_id] = i;
  std::vector<uint32_t> candidates;
  for (const Image& image : model.images) {
    if (gps.count(image.image_id) && scene_index.count(image.image_id)) {
      candidates.push_back(image.image_id);
    }
  }
  std::vector<Resection> poses(candidates.size());
  ParallelForEach(candidates.size(), num_threads, [&](size_t k) {
    poses[k] = ResectSceneImage(scene, image_tracks, model, scene_index.at(candidates[k]),
                                options.resection);
  });
  ResectedImages resected;
  for (size_t k = 0; k < candidates.size(); ++k) {
    if (!poses[k].success) continue;  // too few points: its pose is the gates' business
    resected.image_ids.push_back(candidates[k]);
    resected.poses.push_back(poses[k]);
  }
  return resected;
}

}  // namespace

GpsResidualJudgement JudgeGpsResiduals(const GpsOutlierOptions& options,
                                       const std::vector<Eigen::Vector3d>& centers,
                                       const std::vector<Eigen::Vector3d>& gps) {
  GpsResidualJudgement judgement;
  RobustSim3Result fit;
  if (centers.size() < 3 || !EstimateSim3Robust(centers, gps, RobustSim3Options(), &fit)) {
    return judgement;
  }
  judgement.centers_to_gps = fit.sim3;
  for (size_t k = 0; k < centers.size(); ++k) {
    judgement.residual_m.push_back((gps[k] - fit.sim3.Apply(centers[k])).norm());
  }
  judgement.median_m = Median(judgement.residual_m);
  std::vector<double> deviations;
  for (double r : judgement.residual_m) deviations.push_back(std::abs(r - judgement.median_m));
  judgement.mad_m = Median(deviations);
  judgement.threshold_m = std::max(
      options.min_threshold_m, judgement.median_m + options.mad_factor * 1.4826 * judgement.mad_m);
  for (double r : judgement.residual_m) judgement.outlier.push_back(r > judgement.threshold_m);
  judgement.valid = true;
  return judgement;
}

GpsOutlierSummary RemoveGpsOutliers(const GpsOutlierOptions& options,
                                    const GlobalRefinementOptions& refinement, const Scene& scene,
                                    const ObservationMask* keep, GpsPriors* gps,
                                    Reconstruction* model) {
  GpsOutlierSummary summary;
  if (options.skip || gps == nullptr || gps->empty()) return summary;
  const std::vector<std::vector<uint32_t>> image_tracks = BuildImageTrackIndex(scene);
  const int num_threads = refinement.bundle_adjustment.num_threads;
  GlobalRefinementOptions readjustment = refinement;
  readjustment.bundle_adjustment.rms_tolerance_px = options.readjustment_rms_tolerance_px;
  TriangulationOptions triangulation = refinement.triangulation;
  triangulation.max_reproj_error_px = refinement.max_reproj_error_px;
  triangulation.min_tri_angle_deg = refinement.min_tri_angle_deg;
  for (int round = 0; round < std::max(1, options.max_rounds); ++round) {
    const ResectedImages resected =
        ResectImagesWithGps(options, scene, image_tracks, *gps, *model, num_threads);
    std::vector<Eigen::Vector3d> centers, priors;
    for (size_t k = 0; k < resected.image_ids.size(); ++k) {
      centers.push_back(resected.poses[k].cam_from_world.Center());
      priors.push_back(gps->at(resected.image_ids[k]).position);
    }
    const GpsResidualJudgement judgement = JudgeGpsResiduals(options, centers, priors);
    summary.last_round = judgement;
    ++summary.num_rounds;
    if (!judgement.valid) break;
    size_t found = 0;
    for (size_t k = 0; k < centers.size(); ++k) {
      if (!judgement.outlier[k]) continue;
      Image* image = model->FindImage(resected.image_ids[k]);
      const Resection& pose = resected.poses[k];
      summary.outliers.push_back({image->name, judgement.residual_m[k]});
      char line[256];
      std::snprintf(line, sizeof(line),
                    ": %.1f m from where %zu of its %zu tracked points put it (block median "
                    "%.2f m, MAD %.2f m, threshold %.1f m); prior dropped, re-placed by resection",
                    judgement.residual_m[k], pose.num_inliers, pose.num_correspondences,
                    judgement.median_m, judgement.mad_m, judgement.threshold_m);
      LOG(INFO) << "  GPS outlier " << image->name << line;
      image->cam_from_world = pose.cam_from_world;  // carried into the GPS frame below
      gps->erase(resected.image_ids[k]);
      ++found;
    }
    if (found == 0) break;
    TransformModel(judgement.centers_to_gps, model);
    // The re-placed images' observations rejoin their tracks before the
    // adjustment: left out, the images would be held by the few points
    // their wrong poses had kept.
    RetriangulateScene(scene, keep, triangulation, model);
    GlobalRefinementSummary refined = RefineGlobally(readjustment, &scene, keep, gps, model);
    summary.adjustments.insert(summary.adjustments.end(), refined.adjustments.begin(),
                               refined.adjustments.end());
  }
  return summary;
}

void GpsOutlierOptions::Check() const {
  resection.Check();
  CheckOption(IsFiniteAbove(mad_factor, 0), mad_factor, "mad_factor", "> 0");
  CheckOption(IsFiniteAtLeast(min_threshold_m, 0), min_threshold_m, "min_threshold_m", ">= 0");
  CheckOption(max_rounds >= 1, max_rounds, "max_rounds", ">= 1");
  CheckOption(IsFiniteAtLeast(readjustment_rms_tolerance_px, 0), readjustment_rms_tolerance_px,
              "readjustment_rms_tolerance_px", ">= 0 (0: Ceres' own stops)");
}

}  // namespace deepaat
