#include "mapper/pipeline/gps_pose_initializer.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "colmap_ext/util/math.h"

namespace deepaat {
namespace {

Eigen::Vector3d Horizontal(const Eigen::Vector3d& v) { return Eigen::Vector3d(v.x(), v.y(), 0.0); }

}  // namespace

std::vector<Eigen::Vector3d> EstimateFlightDirections(const Scene& scene) {
  const size_t n = scene.images.size();
  std::vector<Eigen::Vector3d> directions(n, Eigen::Vector3d::Zero());
  if (n < 2) {
    if (n == 1) directions[0] = Eigen::Vector3d::UnitY();
    return directions;
  }
  // Typical spacing between consecutive captures; a larger jump is a turn
  // between strips or a gap, not the flight direction.
  std::vector<double> steps;
  for (size_t i = 0; i + 1 < n; ++i) {
    steps.push_back(Horizontal(scene.images[i + 1].gps_enu - scene.images[i].gps_enu).norm());
  }
  const double max_step = 3.0 * std::max(Median(steps), 1e-3);

  std::vector<bool> known(n, false);
  for (size_t i = 0; i < n; ++i) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    if (i > 0 && steps[i - 1] <= max_step && steps[i - 1] > 0) {
      sum += Horizontal(scene.images[i].gps_enu - scene.images[i - 1].gps_enu).normalized();
    }
    if (i + 1 < n && steps[i] <= max_step && steps[i] > 0) {
      sum += Horizontal(scene.images[i + 1].gps_enu - scene.images[i].gps_enu).normalized();
    }
    if (sum.norm() > 1e-6) {
      directions[i] = sum.normalized();
      known[i] = true;
    }
  }
  for (size_t i = 0; i < n; ++i) {
    if (known[i]) continue;
    double best = std::numeric_limits<double>::infinity();
    directions[i] = Eigen::Vector3d::UnitY();  // north if nothing is known
    for (size_t j = 0; j < n; ++j) {
      const double d = (scene.images[j].gps_enu - scene.images[i].gps_enu).norm();
      if (known[j] && d < best) {
        best = d;
        directions[i] = directions[j];
      }
    }
  }
  return directions;
}

Eigen::Matrix3d NadirRotation(const Eigen::Vector3d& forward) {
  const Eigen::Vector3d z(0, 0, -1);                // viewing direction: down
  const Eigen::Vector3d y = -forward.normalized();  // image down = backwards
  const Eigen::Vector3d x = y.cross(z);
  Eigen::Matrix3d R;  // rows: camera axes in world coordinates
  R.row(0) = x.transpose();
  R.row(1) = y.transpose();
  R.row(2) = z.transpose();
  return R;
}

std::string GpsPoseInitializer::Describe() const {
  return average_rotations_ ? "GPS centres + rotations averaged from the verified pairs"
                            : "GPS-only baseline (GPS centres, nadir, flight-direction yaw)";
}

void GpsPoseInitializer::Prepare(const Scene& scene) {
  directions_ = EstimateFlightDirections(scene);
  if (average_rotations_) image_tracks_ = BuildImageTrackIndex(scene);
}

ClusterInitialization GpsPoseInitializer::InitializeCluster(const Scene& scene,
                                                            const std::vector<uint32_t>& cluster,
                                                            int num_threads) const {
  std::vector<Eigen::Matrix3d> rotations;
  for (uint32_t i : cluster) rotations.push_back(NadirRotation(directions_[i]));
  if (average_rotations_) {
    RotationAveragingOptions averaging = options_;
    averaging.relative_pose.num_threads = num_threads;
    const std::vector<Eigen::Matrix3d> nadir = rotations;
    std::vector<int> component;
    AverageClusterRotations(
        scene, cluster,
        EstimateClusterRelativePoses(scene, image_tracks_, cluster, averaging.relative_pose),
        averaging, nadir, &rotations, &component);
  }
  ClusterInitialization result;
  result.images = cluster;
  for (size_t k = 0; k < cluster.size(); ++k) {
    ImagePose pose;
    pose.cam_from_world = Rigid3d(rotations[k], -rotations[k] * scene.images[cluster[k]].gps_enu);
    result.poses.push_back(pose);
  }
  return result;
}

}  // namespace deepaat
