#pragma once
// The rotation guard: checks each predicted rotation against its image's
// pairs (relative_pose.h) and carries averaged rotations
// (rotation_averaging.h) into the prediction's frame, so that one wrong
// prediction cannot break the BA.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "mapper/scene/scene.h"
#include "mapper/sfm/relative_pose.h"
#include "mapper/sfm/rotation_averaging.h"

namespace deepaat {

// Per image: true unless most of its pairs, and at least two, disagree (by
// more than max_deg) with the relative rotations `rotations` imply. Local
// evidence: one weak pair does not overrule a rotation, as it can bend an
// averaged solution.
std::vector<bool> RotationsSupportedByPairs(const std::vector<RelativePose>& edges,
                                            const std::vector<Eigen::Matrix3d>& rotations,
                                            double max_deg);

// `averaged` carried into the world frame of `target`: per component c,
// averaged_k Q_c with the rotation Q_c that best maps the component onto its
// targets (chordal), refitted without the targets further than
// `max_outlier_deg` from the fit. Images of component -1 keep `target`.
// Comparing `target` with the result checks the targets' relative
// rotations, not a common frame offset the two sets may disagree on.
std::vector<Eigen::Matrix3d> AlignToFrameOf(const std::vector<Eigen::Matrix3d>& averaged,
                                            const std::vector<int>& component,
                                            const std::vector<Eigen::Matrix3d>& target,
                                            double max_outlier_deg);

// The guard as the network initialiser runs it: the rotations of images
// RotationsSupportedByPairs rejects are replaced by their averaged pair
// rotations carried into the frame of `predicted` (the pairs fix the
// relative rotations; the common frame stays the prediction's, as the two
// may differ by a few degrees of tilt or heading). Images no pair reached
// keep their prediction. Returns the cluster-local indices replaced.
std::vector<uint32_t> ReplaceUnsupportedRotations(const Scene& scene,
                                                  const std::vector<uint32_t>& cluster,
                                                  const std::vector<RelativePose>& edges,
                                                  const RotationAveragingOptions& options,
                                                  double max_deg,
                                                  std::vector<Eigen::Matrix3d>* rotations);

}  // namespace deepaat
