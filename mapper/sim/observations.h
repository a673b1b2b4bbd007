#pragma once
// Feature detection: for each image, the 3D points inside its footprint that
// project into the frame, face the camera and are not occluded, each
// detected with the repeatability probability, plus clutter keypoints.
#include "mapper/sim/survey.h"

namespace deepaat::sim {

// Points per m2 that give about `num_keypoints` keypoints per image at the
// nominal altitude.
double AutoPointDensity(const SimulationOptions& options);

// Ground box (east, north) an image can see: its frame's rays cut with the
// lowest and highest surface, capped at a few flying heights for oblique rays.
Eigen::AlignedBox2d FootprintBox(const SimulatedSurvey& survey, size_t image_index);

// Fills images[i].keypoints (points and clutter, in detection order).
void DetectKeypoints(SimulatedSurvey* survey);

}  // namespace deepaat::sim
