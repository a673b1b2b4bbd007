#pragma once
// Pose initialisation by the DeepAAT network: per cluster, inlier scores
// for the observations of the cluster's tracks (>= 2 views inside it) and a
// pose per image. Observations of tracks with a single view in the cluster
// are not scored and stay kept. A predicted rotation that most of its
// image's pairs contradict is replaced by the averaged pair rotation
// (rotation_averaging.h), so that one wrong prediction cannot break the BA.
#include <memory>
#include <string>

#include "mapper/pipeline/pose_initializer.h"
#include "network/inference.h"

namespace deepaat {

class NetworkPoseInitializer : public PoseInitializer {
 public:
  // Loads the weights (deepaat::Error naming the file if unusable).
  explicit NetworkPoseInitializer(const PoseInitOptions& options);
  std::string Describe() const override;
  void InitializeCluster(const Scene& scene, const std::vector<uint32_t>& cluster,
                         InitialPoses* initial) override;

 private:
  PoseInitOptions options_;
  std::string weights_path_;
  Network network_;
  std::vector<std::vector<uint32_t>> image_tracks_;  // scene-wide, on first use
};

}  // namespace deepaat
