#pragma once
// Pose initialisation, cluster by cluster: a pose for every image and an
// inlier decision for every observation the initialiser can judge. Two
// implementations: the DeepAAT network (network_pose_initializer.h) and a
// GPS-only baseline (gps_pose_initializer.h) for ablations and for running
// the pipeline without weights.
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "mapper/scene/scene.h"
#include "mapper/sfm/rotation_averaging.h"
#include "mapper/sfm/triangulation.h"

namespace deepaat {

enum class PoseInitType {
  kNetwork,               // "network": the DeepAAT network
  kGps,                   // "gps": GPS centres, nadir + flight-direction yaw (baseline)
  kGpsRotationAveraging,  // "gps_rotavg": GPS centres, rotations from the pairs
};
PoseInitType PoseInitTypeFromName(const std::string& name);
std::string PoseInitTypeName(PoseInitType type);

struct PoseInitOptions {
  PoseInitType type = PoseInitType::kNetwork;
  std::string weights_path;                     // network only; empty = shipped default
  float inlier_threshold = 0.5f;                // network only: inlier iff score > tau
  RotationAveragingOptions rotation_averaging;  // gps_rotavg, and network checks
  // Network only: each predicted rotation is checked against the relative
  // rotations of its image's pairs (RotationsSupportedByPairs); an image
  // whose pairs mostly, and at least twice, disagree by more than this takes
  // the averaged pair rotation carried into the network's frame
  // (AlignToFrameOf). The guard is for gross failures: below ~10 deg the
  // pair rotations of weak images are no better than the network's, and
  // swapping a few of them in hurts (docs/benchmarks.md).
  double max_rotation_disagreement_deg = 10.0;
  // When more than this fraction of a cluster's predicted rotations are
  // contradicted, the cluster starts from the classical initialisation
  // (gps_rotavg's): a prediction most pairs contradict on over a third of
  // the images is off on the rest too, and from it the BA can slide into
  // bogus intrinsics; a lower fraction sends back clusters whose mixed
  // starts come out worse than either (docs/benchmarks.md). >= 1: never.
  double max_replaced_rotation_fraction = 0.33;
  // Trust the network's rotations (Check() rejects a threshold <= 0
  // without it).
  bool skip_rotation_guard = false;
  bool RotationGuardOn() const { return !skip_rotation_guard && max_rotation_disagreement_deg > 0; }

  // Throws InvalidOptionError (colmap_ext/util/option_check.h) naming the
  // first field with a bad value.
  void Check() const;
};

// What one cluster's initialisation produced; InitializePoses merges it.
struct ClusterInitialization {
  std::vector<uint32_t> images;  // Scene::images indices given a pose
  std::vector<ImagePose> poses;  // same order
  // Predicted outliers: (index into Scene::tracks, index into its observations).
  std::vector<std::pair<uint32_t, uint32_t>> outliers;
  size_t num_scored_observations = 0;
  // Scene::images indices whose initial rotation was replaced (the network
  // initialiser's rotation guard).
  std::vector<uint32_t> replaced_rotations;
  std::vector<std::string> notes;  // log lines, printed with the cluster's progress line
};

// What InitializePoses tells about one cluster.
struct ClusterInitSummary {
  size_t num_initialised = 0;
  size_t num_scored_observations = 0;
  size_t num_outliers = 0;
  std::vector<uint32_t> replaced_rotations;  // Scene::images indices
  double time_s = 0.0;
};

// The initialisation of the whole scene.
struct InitialPoses {
  std::vector<ImagePose> poses;  // indexed like Scene::images
  ObservationMask keep;          // layout of Scene::tracks; 0 = predicted outlier
  size_t num_scored_observations = 0;
  size_t num_outliers = 0;
  std::vector<ClusterInitSummary> clusters;  // in the order given
};

class PoseInitializer {
 public:
  virtual ~PoseInitializer() = default;
  virtual std::string Describe() const = 0;
  // Scene-wide set-up (indices), once before the first cluster.
  virtual void Prepare(const Scene& scene) = 0;
  // Poses for the cluster's images and the observations it judges
  // outliers. Called concurrently for different clusters, each call with
  // its own thread budget.
  virtual ClusterInitialization InitializeCluster(const Scene& scene,
                                                  const std::vector<uint32_t>& cluster,
                                                  int num_threads) const = 0;
};

// Throws deepaat::Error (e.g. missing weights) before any cluster is run.
std::unique_ptr<PoseInitializer> CreatePoseInitializer(const PoseInitOptions& options);

// Runs `initializer` on every cluster with a progress line per cluster.
// With several clusters they run side by side, one thread each: a forward
// pass scales worse over two threads than two passes over one each
// (100k observations: 0.40 s on two threads, 0.61 s for two passes at once).
InitialPoses InitializePoses(const Scene& scene, const std::vector<std::vector<uint32_t>>& clusters,
                             int num_threads, PoseInitializer* initializer);

}  // namespace deepaat
