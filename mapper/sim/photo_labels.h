#pragma once
// Inlier labels for a COLMAP database made from rendered photos (real SIFT,
// real matching). Tracks are the mapper's: union-find over the verified
// matches (mapper/scene/tracks.h). An observation is an inlier when it
// belongs to the largest set of observations of its track that agree
// pairwise: each keypoint, back-projected through the rendered depth of its
// image, lands on a surface point that reprojects (true camera and poses)
// within max_reprojection_error_px of the other keypoint, both ways.
// Everything else in the track is an outlier; so is every observation of a
// track in which no two agree, and keypoints that see the sky.
#include <cstdint>
#include <string>
#include <vector>

#include "colmap_ext/database.h"
#include "mapper/scene/scene.h"
#include "mapper/sim/renderer.h"

namespace deepaat::sim {

struct PhotoLabelOptions {
  double max_reprojection_error_px = 2.0;
};

struct PhotoLabel {
  uint32_t image_id = 0;
  uint32_t keypoint = 0;
  bool inlier = false;
};

struct PhotoLabelStats {
  size_t num_tracks = 0;
  size_t num_observations = 0;
  size_t num_inliers = 0;
  size_t num_without_surface = 0;  // keypoints whose ray sees the sky
};

// The matched photos in memory: per database image its id, the survey
// image it shows and its keypoints (x, y in the first two columns); pairs
// index into those vectors.
struct PhotoMatches {
  std::vector<uint32_t> image_ids;
  std::vector<size_t> survey_images;
  std::vector<FeatureKeypoints> keypoints;
  std::vector<ImagePair> pairs;
  std::vector<FeatureMatches> verified_matches;
};

// One label per observation of every track, sorted by (image_id, keypoint).
std::vector<PhotoLabel> LabelPhotoMatches(const SimulatedSurvey& survey,
                                          const SurveyRenderer& renderer,
                                          const PhotoMatches& matches,
                                          const PhotoLabelOptions& options,
                                          PhotoLabelStats* stats = nullptr);

// Reads a database made from the survey's photos (images matched by name);
// throws deepaat::Error for an image the survey does not have.
PhotoMatches ReadPhotoMatches(const SimulatedSurvey& survey, const std::string& database_path);

// "image_id keypoint_index inlier" lines, as the simulator's labels.txt.
void WritePhotoLabels(const std::vector<PhotoLabel>& labels, const std::string& path);

}  // namespace deepaat::sim
