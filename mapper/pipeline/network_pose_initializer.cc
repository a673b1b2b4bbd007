#include "mapper/pipeline/network_pose_initializer.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "colmap_ext/util/logging.h"
#include "mapper/pipeline/gps_pose_initializer.h"
#include "mapper/pipeline/rotation_guard.h"
#include "network/native_network.h"

namespace deepaat {
namespace {

NetworkOptions ToNetworkOptions(const PoseInitOptions& options) {
  NetworkOptions network;
  network.inlier_threshold = options.inlier_threshold;
  return network;
}

std::string WeightsPath(const PoseInitOptions& options) {
  return options.weights_path.empty() ? DefaultWeightsPath() : options.weights_path;
}

}  // namespace

NetworkPoseInitializer::NetworkPoseInitializer(const PoseInitOptions& options)
    : options_(options),
      weights_path_(WeightsPath(options)),
      network_(std::make_unique<NativeNetwork>(ToNetworkOptions(options), weights_path_)),
      classical_(std::make_unique<GpsPoseInitializer>(/*average_rotations=*/true,
                                                      options.rotation_averaging)) {
  LOG(INFO) << "  network: " << network_->Describe();
}

std::string NetworkPoseInitializer::Describe() const {
  return "DeepAAT network (" + weights_path_ + ")";
}

void NetworkPoseInitializer::Prepare(const Scene& scene) {
  if (!options_.RotationGuardOn()) return;
  image_tracks_ = BuildImageTrackIndex(scene);
  classical_->Prepare(scene);
}

ClusterInitialization NetworkPoseInitializer::ClassicalInitialization(
    const Scene& scene, const std::vector<uint32_t>& cluster, int num_threads,
    size_t contradicted) const {
  ClusterInitialization result = classical_->InitializeCluster(scene, cluster, num_threads);
  result.replaced_rotations = result.images;
  char note[220];
  std::snprintf(note, sizeof(note),
                "%zu of %zu predicted rotations contradicted by most of their pairs (> %.1f deg; "
                "more than %.0f%%): the cluster starts from GPS centres and averaged pair "
                "rotations, the network's output unused",
                contradicted, cluster.size(), options_.max_rotation_disagreement_deg,
                100.0 * options_.max_replaced_rotation_fraction);
  result.notes.insert(result.notes.begin(), note);
  return result;
}

ClusterInitialization NetworkPoseInitializer::InitializeCluster(
    const Scene& scene, const std::vector<uint32_t>& cluster, int num_threads) const {
  ClusterInitialization result;
  ClusterOptions cluster_options;
  cluster_options.num_threads = num_threads;
  const ClusterInput input = BuildClusterInput(scene, cluster, cluster_options);
  if (input.NumObservations() == 0) return result;  // no shared track: images stay uninitialised
  RotationAveragingOptions averaging = options_.rotation_averaging;
  averaging.relative_pose.num_threads = num_threads;
  const bool guard = options_.RotationGuardOn();
  const std::vector<RelativePose> edges =
      guard ? EstimateClusterRelativePoses(scene, image_tracks_, input.image_indices,
                                           averaging.relative_pose)
            : std::vector<RelativePose>();
  const ClusterPrediction prediction = network_->Predict(input, num_threads);
  std::vector<Eigen::Matrix3d> rotations = prediction.rotations;
  if (guard) {
    const std::vector<bool> supported = RotationsSupportedByPairs(
        edges, prediction.rotations, options_.max_rotation_disagreement_deg);
    const size_t contradicted = std::count(supported.begin(), supported.end(), false);
    if (contradicted > options_.max_replaced_rotation_fraction * supported.size()) {
      return ClassicalInitialization(scene, cluster, num_threads, contradicted);
    }
    const std::vector<uint32_t> replaced =
        ReplaceUnsupportedRotations(scene, input.image_indices, edges, averaging,
                                    options_.max_rotation_disagreement_deg, &rotations);
    for (uint32_t m : replaced) result.replaced_rotations.push_back(input.image_indices[m]);
    if (!replaced.empty()) {
      char note[160];
      std::snprintf(note, sizeof(note),
                    "%zu of %zu predicted rotations disagree with most of their pairs by "
                    "> %.1f deg: replaced by averaged pair rotations",
                    replaced.size(), rotations.size(), options_.max_rotation_disagreement_deg);
      result.notes.push_back(note);
    }
  }
  result.images = input.image_indices;
  for (size_t m = 0; m < input.NumCameras(); ++m) {
    ImagePose pose;
    pose.cam_from_world = Rigid3d(rotations[m], -rotations[m] * prediction.centers[m]);
    result.poses.push_back(pose);
  }
  result.num_scored_observations = input.NumObservations();
  for (size_t i = 0; i < input.NumObservations(); ++i) {
    if (!prediction.IsInlier(i)) {
      const ClusterObservation& obs = input.observations[i];
      result.outliers.emplace_back(obs.track_index, obs.observation_index);
    }
  }
  return result;
}

}  // namespace deepaat
