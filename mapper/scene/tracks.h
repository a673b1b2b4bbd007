#pragma once
// Tracks from pairwise inlier matches: union-find over (image, keypoint).
#include <vector>

#include "colmap_ext/database.h"
#include "mapper/scene/scene.h"

namespace deepaat {

struct TrackBuilderOptions {
  int min_num_matches = 15;
  int min_track_length = 2;
};

struct TrackBuilderStats {
  size_t num_tracks = 0;
  size_t num_conflicting_tracks = 0;  // had two keypoints of one image
  size_t num_dropped_observations = 0;
};

// `pairs` use image indices into `num_images_keypoints` (keypoints per
// image). Returns tracks with at most one observation per image.
std::vector<Track> BuildTracks(const std::vector<size_t>& num_keypoints_per_image,
                               const std::vector<ImagePair>& pairs,
                               const std::vector<FeatureMatches>& pair_matches,
                               const TrackBuilderOptions& options,
                               TrackBuilderStats* stats = nullptr);

}  // namespace deepaat
