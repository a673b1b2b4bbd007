#pragma once
// GPS-based initialisations without the network. Camera centre = GPS;
// rotation = a nadir view with the image's top edge along the flight
// direction (from the capture-order GPS neighbours) -- the ablation's
// "GPS-only baseline" (no outlier rejection) -- or, with
// average_rotations, rotations averaged from the cluster's pairs and
// aligned to the GPS (rotation_averaging.h), which BA converges from.
#include <Eigen/Core>
#include <vector>

#include "mapper/pipeline/pose_initializer.h"
#include "mapper/sfm/rotation_averaging.h"

namespace deepaat {

// Horizontal flight direction (unit, ENU) per scene image from its previous
// and next images (image_id order) when they are within a few typical
// spacings; images without such neighbours take the nearest image's.
std::vector<Eigen::Vector3d> EstimateFlightDirections(const Scene& scene);

// World->camera rotation of a nadir camera whose image "up" (-y) points
// along `forward` (horizontal, ENU).
Eigen::Matrix3d NadirRotation(const Eigen::Vector3d& forward);

class GpsPoseInitializer : public PoseInitializer {
 public:
  GpsPoseInitializer(bool average_rotations, const RotationAveragingOptions& options)
      : average_rotations_(average_rotations), options_(options) {}
  std::string Describe() const override;
  void Prepare(const Scene& scene) override;
  ClusterInitialization InitializeCluster(const Scene& scene, const std::vector<uint32_t>& cluster,
                                          int num_threads) const override;

 private:
  bool average_rotations_;
  RotationAveragingOptions options_;
  // Scene-wide (Prepare).
  std::vector<Eigen::Vector3d> directions_;
  std::vector<std::vector<uint32_t>> image_tracks_;
};

}  // namespace deepaat
