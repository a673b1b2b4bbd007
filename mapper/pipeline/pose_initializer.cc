#include "mapper/pipeline/pose_initializer.h"

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <exception>
#include <mutex>

#include "colmap_ext/util/error.h"
#include "colmap_ext/util/logging.h"
#include "colmap_ext/util/option_check.h"
#include "colmap_ext/util/threading.h"
#include "colmap_ext/util/timer.h"
#include "mapper/pipeline/gps_pose_initializer.h"
#include "mapper/pipeline/network_pose_initializer.h"

namespace deepaat {

PoseInitType PoseInitTypeFromName(const std::string& name) {
  if (name == "network") return PoseInitType::kNetwork;
  if (name == "gps") return PoseInitType::kGps;
  if (name == "gps_rotavg") return PoseInitType::kGpsRotationAveraging;
  throw Error("unknown pose initialisation '" + name + "' (expected network, gps or gps_rotavg)");
}

std::string PoseInitTypeName(PoseInitType type) {
  switch (type) {
    case PoseInitType::kNetwork:
      return "network";
    case PoseInitType::kGps:
      return "gps";
    case PoseInitType::kGpsRotationAveraging:
      return "gps_rotavg";
  }
  return "?";
}

std::unique_ptr<PoseInitializer> CreatePoseInitializer(const PoseInitOptions& options) {
  switch (options.type) {
    case PoseInitType::kNetwork:
      return std::make_unique<NetworkPoseInitializer>(options);
    case PoseInitType::kGps:
    case PoseInitType::kGpsRotationAveraging:
      return std::make_unique<GpsPoseInitializer>(
          options.type == PoseInitType::kGpsRotationAveraging, options.rotation_averaging);
  }
  throw Error("unknown pose initialisation");
}

InitialPoses InitializePoses(const Scene& scene, const std::vector<std::vector<uint32_t>>& clusters,
                             int num_threads, PoseInitializer* initializer) {
  InitialPoses initial;
  initial.poses.resize(scene.images.size());
  initial.keep.resize(scene.tracks.size());
  for (size_t t = 0; t < scene.tracks.size(); ++t) {
    initial.keep[t].assign(scene.tracks[t].observations.size(), 1);
  }
  initial.clusters.resize(clusters.size());
  initializer->Prepare(scene);
  const int threads = ResolveNumThreads(num_threads);
  const size_t num_workers = std::clamp<size_t>(clusters.size(), 1, threads);
  const int threads_per_cluster = std::max(1, threads / static_cast<int>(num_workers));

  std::mutex mutex;  // guards `initial`, `failure` and stdout
  std::exception_ptr failure;
  std::atomic<bool> failed{false};  // the clusters not yet started are skipped
  ParallelForEach(clusters.size(), static_cast<int>(num_workers), [&](size_t c) {
    if (failed) return;
    const Timer timer;
    ClusterInitialization result;
    try {
      result = initializer->InitializeCluster(scene, clusters[c], threads_per_cluster);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex);
      if (!failure) failure = std::current_exception();
      failed = true;
      return;
    }
    const double seconds = timer.ElapsedSeconds();
    std::lock_guard<std::mutex> lock(mutex);
    for (size_t k = 0; k < result.images.size(); ++k) {
      initial.poses[result.images[k]] = result.poses[k];
      initial.poses[result.images[k]].registered = true;
    }
    for (const auto& [track, observation] : result.outliers) initial.keep[track][observation] = 0;
    initial.num_scored_observations += result.num_scored_observations;
    initial.num_outliers += result.outliers.size();
    ClusterInitSummary& summary = initial.clusters[c];
    summary.num_initialised = result.images.size();
    summary.num_scored_observations = result.num_scored_observations;
    summary.num_outliers = result.outliers.size();
    summary.replaced_rotations = std::move(result.replaced_rotations);
    summary.time_s = seconds;
    for (const std::string& note : result.notes) LOG(INFO) << "  " << note;
    char line[160];
    std::snprintf(line, sizeof(line),
                  "  cluster %zu/%zu: %zu images, %zu initialised, %zu outliers, %.2f s", c + 1,
                  clusters.size(), clusters[c].size(), result.images.size(), result.outliers.size(),
                  seconds);
    LOG(INFO) << line;
  });
  if (failure) std::rethrow_exception(failure);
  return initial;
}

void PoseInitOptions::Check() const {
  rotation_averaging.Check();
  CheckOption(std::isfinite(inlier_threshold) && inlier_threshold >= 0 && inlier_threshold <= 1,
              inlier_threshold, "inlier_threshold", "in [0, 1]");
  CheckOption(skip_rotation_guard || (IsFiniteAbove(max_rotation_disagreement_deg, 0) &&
                                      max_rotation_disagreement_deg <= 180),
              max_rotation_disagreement_deg, "max_rotation_disagreement_deg",
              "in (0, 180]; skip_rotation_guard turns the guard off");
  CheckOption(IsFiniteAtLeast(max_replaced_rotation_fraction, 0), max_replaced_rotation_fraction,
              "max_replaced_rotation_fraction", ">= 0 (>= 1: never)");
}

}  // namespace deepaat
