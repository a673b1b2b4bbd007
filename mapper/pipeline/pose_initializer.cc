#include "mapper/pipeline/pose_initializer.h"

#include <chrono>
#include <cstdio>

#include "colmap_ext/error.h"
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
    case PoseInitType::kGpsRotationAveraging: {
      RotationAveragingOptions rotation_averaging = options.rotation_averaging;
      rotation_averaging.num_threads = options.num_threads;
      return std::make_unique<GpsPoseInitializer>(
          options.type == PoseInitType::kGpsRotationAveraging, rotation_averaging);
    }
  }
  throw Error("unknown pose initialisation");
}

InitialPoses InitializePoses(const Scene& scene, const std::vector<std::vector<uint32_t>>& clusters,
                             PoseInitializer* initializer) {
  InitialPoses initial;
  initial.poses.resize(scene.images.size());
  initial.keep.resize(scene.tracks.size());
  for (size_t t = 0; t < scene.tracks.size(); ++t) {
    initial.keep[t].assign(scene.tracks[t].observations.size(), 1);
  }
  for (size_t c = 0; c < clusters.size(); ++c) {
    const auto start = std::chrono::steady_clock::now();
    const size_t outliers_before = initial.num_outliers;
    initializer->InitializeCluster(scene, clusters[c], &initial);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    size_t initialised = 0;
    for (uint32_t i : clusters[c]) initialised += initial.poses[i].registered ? 1 : 0;
    std::printf("  cluster %zu/%zu: %zu images, %zu initialised, %zu outliers, %.2f s\n", c + 1,
                clusters.size(), clusters[c].size(), initialised,
                initial.num_outliers - outliers_before, seconds);
    std::fflush(stdout);
  }
  return initial;
}

}  // namespace deepaat
