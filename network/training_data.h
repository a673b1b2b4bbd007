#pragma once
// Training blocks and samples. A block is a COLMAP database plus a reference
// model (DIR/database.db + DIR/reference/): a simulated survey (reference in
// ENU around DIR/reference/origin.txt) or a real one (COLMAP reference in an
// arbitrary frame, similarity-aligned to the GPS). Labels: DIR/labels.txt when
// the block has one (simulated and rendered blocks: exact), else from the
// reference's tracks. The block's Scene, labels and pose targets are computed
// once; samples are then drawn per step as the paper does (random centre
// image, its N_c nearest neighbours by GPS).
#include <torch/torch.h>

#include <Eigen/Core>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "mapper/scene/scene.h"
#include "network/cluster.h"

namespace deepaat {

struct TrainingBlockOptions {
  int min_num_matches = 15;
  // An observation outside the reference track of its keypoint still counts
  // as an inlier if the track's reference point reprojects within this (px).
  double max_reprojection_error = 2.0;
};

class TrainingBlock {
 public:
  // Throws deepaat::Error naming the folder if database or reference is
  // missing/corrupt or fewer than 3 images are in both.
  TrainingBlock(const std::string& dir, const TrainingBlockOptions& options);
  ~TrainingBlock();

  const std::string& dir() const { return dir_; }
  const Scene& scene() const { return scene_; }
  // Images with GPS and a reference pose (the ones samples are drawn from).
  const std::vector<uint32_t>& candidate_images() const { return candidates_; }
  bool simulated() const { return simulated_; }
  // Inlier label of scene.tracks[t].observations[k].
  bool Label(uint32_t track, uint32_t observation) const {
    return labels_[track_offsets_[track] + observation] != 0;
  }
  double InlierFraction() const;
  // Reference pose of scene image i in the scene's ENU frame.
  const Eigen::Matrix3d& TargetRotation(uint32_t image) const { return rotations_[image]; }
  const Eigen::Vector3d& TargetCenter(uint32_t image) const { return centers_[image]; }
  // The k candidate images nearest to candidate `centre` by GPS (FLANN
  // KD-tree), centre included.
  std::vector<uint32_t> NearestByGps(uint32_t centre, size_t k) const;

 private:
  struct GpsIndex;
  std::string dir_;
  Scene scene_;
  bool simulated_ = false;
  std::vector<uint32_t> candidates_;
  std::vector<size_t> track_offsets_;
  std::vector<uint8_t> labels_;
  std::vector<Eigen::Matrix3d> rotations_;
  std::vector<Eigen::Vector3d> centers_;
  std::unique_ptr<GpsIndex> gps_index_;
};

struct SampleOptions {
  int min_images = 100;        // N_c uniform in [min_images, max_images], capped
  int max_images = 130;        // at the block's candidate count
  size_t max_tracks = 0;       // > 0: random track subset per sample
  int min_camera_tracks = 10;  // cameras seeing fewer tracks are dropped
  bool augment = true;         // camera/track permutation (noise is added on tensors)
  // With augment: the world turned about the vertical through the cluster's
  // GPS centre by a uniform random angle, GPS and targets alike. A real
  // block is flown in one or two headings; turned, its photographs teach
  // every heading (the images, keypoints and descriptors are unchanged).
  bool turn_about_vertical = false;
};

struct TrainingSample {
  ClusterInput input;
  torch::Tensor labels;                         // float [nnz], 1 = inlier
  torch::Tensor target_quats;                   // float [M, 4] world->camera (w, x, y, z)
  torch::Tensor target_offsets;                 // float [M, 3] normalised centre - normalised GPS
  std::vector<Eigen::Vector3d> target_centers;  // [M] ENU metres
};

TrainingSample DrawSample(const TrainingBlock& block, const SampleOptions& options,
                          std::mt19937_64* rng);

// The targets of an already built cluster of `block` (used by DrawSample and
// by evaluation on fixed clusters).
TrainingSample MakeSample(const TrainingBlock& block, ClusterInput input);

// `sample` in a world turned by `yaw` radians about the vertical through its
// GPS normalisation centre: GPS, its normalisation, target rotations
// (R' = R Rz^T), centres and offsets; labels and images unchanged.
void TurnAboutVertical(double yaw, TrainingSample* sample);

}  // namespace deepaat
