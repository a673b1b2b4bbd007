#pragma once
// What the survey truly is, in the formats consumers check against:
// per-keypoint inlier labels and the reference sparse model.
#include "colmap_ext/model.h"
#include "mapper/sim/survey.h"

namespace deepaat::sim {

// Labels every keypoint of a verified match. Tracks are the connected
// components of the verified matches (union-find, as a mapper builds them);
// a track stands for the 3D point most of its keypoints see, and a keypoint
// is an inlier iff it is a projection of that point.
void LabelKeypoints(SimulatedSurvey* survey);

// Ground truth as a COLMAP model in the ENU frame: the true camera and
// poses, every keypoint as a point2D, and one point3D per true point with
// at least two inlier keypoints (its track = those keypoints).
SparseModel BuildReferenceModel(const SimulatedSurvey& survey);

}  // namespace deepaat::sim
