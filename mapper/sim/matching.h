#pragma once
// Matching as `colmap spatial_matcher` + geometric verification would leave
// it: pairs of GPS neighbours; per pair the true correspondences the
// descriptor matcher finds, wrong matches that still lie near the epipolar
// line (verified outliers) and wrong matches that fail verification.
#include <utility>
#include <vector>

#include "mapper/sim/survey.h"

namespace deepaat::sim {

// Each image with its `max_num_neighbors` nearest images by horizontal GPS
// distance (spatial_matcher's default ignore_z) within `max_distance_m`;
// unique pairs (i < j), sorted.
std::vector<std::pair<uint32_t, uint32_t>> SelectImagePairs(
    const std::vector<Eigen::Vector3d>& gps_positions, int max_num_neighbors,
    double max_distance_m);

// Relative pose of image 2 with respect to image 1 (X_2 = R X_1 + t) and
// the essential matrix [t]x R with |t| = 1.
Eigen::Matrix3d EssentialMatrix(const CameraPose& pose1, const CameraPose& pose2);

// Distance in pixels (true focal length) of keypoint x2 from the epipolar
// line of x1, using the true cameras and poses.
double EpipolarDistancePx(const SimulatedSurvey& survey, size_t image1, const Eigen::Vector2d& x1,
                          size_t image2, const Eigen::Vector2d& x2);

// Fills survey->pairs (match rows not yet sorted); appends the look-alike
// keypoints of wrong matches to the images they land in.
void MatchImages(SimulatedSurvey* survey);

}  // namespace deepaat::sim
