#pragma once
// Pose initialisation by the DeepAAT network: per cluster, inlier scores
// for the observations of the cluster's tracks (>= 2 views inside it) and a
// pose per image. Observations of tracks with a single view in the cluster
// are not scored and stay kept. A predicted rotation that most of its
// image's pairs contradict is replaced by the averaged pair rotation
// (rotation_guard.h), so that one wrong prediction cannot break the BA; a
// cluster where more than max_replaced_rotation_fraction of them are
// contradicted starts from the classical initialisation instead (GPS
// centres, averaged pair rotations, every observation kept).
#include <memory>
#include <string>

#include "mapper/pipeline/pose_initializer.h"
#include "network/pose_network.h"

namespace deepaat {

class NetworkPoseInitializer : public PoseInitializer {
 public:
  // Reads and checks the weights file (deepaat::Error naming it if it is
  // missing, corrupt or of another version) before any other work.
  explicit NetworkPoseInitializer(const PoseInitOptions& options);
  std::string Describe() const override;
  void Prepare(const Scene& scene) override;
  ClusterInitialization InitializeCluster(const Scene& scene, const std::vector<uint32_t>& cluster,
                                          int num_threads) const override;

 private:
  // The classical start of a cluster whose prediction is not trusted
  // (`contradicted` of its rotations), counted as all replaced.
  ClusterInitialization ClassicalInitialization(const Scene& scene,
                                                const std::vector<uint32_t>& cluster,
                                                int num_threads, size_t contradicted) const;
  PoseInitOptions options_;
  std::string weights_path_;
  std::unique_ptr<const PoseNetwork> network_;
  std::unique_ptr<PoseInitializer> classical_;       // for clusters whose prediction is not trusted
  std::vector<std::vector<uint32_t>> image_tracks_;  // scene-wide (Prepare)
};

}  // namespace deepaat
