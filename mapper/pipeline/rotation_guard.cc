#include "mapper/pipeline/rotation_guard.h"

#include <algorithm>

#include "colmap_ext/geometry/pose.h"

namespace deepaat {

std::vector<Eigen::Matrix3d> AlignToFrameOf(const std::vector<Eigen::Matrix3d>& averaged,
                                            const std::vector<int>& component,
                                            const std::vector<Eigen::Matrix3d>& target,
                                            double max_outlier_deg) {
  std::vector<Eigen::Matrix3d> aligned = target;
  const int num_components =
      component.empty() ? 0 : *std::max_element(component.begin(), component.end()) + 1;
  for (int c = 0; c < num_components; ++c) {
    Eigen::Matrix3d Q = Eigen::Matrix3d::Identity();
    std::vector<bool> inlier(averaged.size(), true);
    for (int pass = 0; pass < 2; ++pass) {
      Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
      for (size_t k = 0; k < averaged.size(); ++k) {
        if (component[k] == c && inlier[k]) H += averaged[k].transpose() * target[k];
      }
      if (H.isZero()) break;  // every target an outlier: keep the last fit
      Q = ProjectToRotation(H);
      for (size_t k = 0; k < averaged.size(); ++k) {
        inlier[k] = RotationAngleDeg(averaged[k] * Q, target[k]) <= max_outlier_deg;
      }
    }
    for (size_t k = 0; k < averaged.size(); ++k) {
      if (component[k] == c) aligned[k] = averaged[k] * Q;
    }
  }
  return aligned;
}

std::vector<bool> RotationsSupportedByPairs(const std::vector<RelativePose>& edges,
                                            const std::vector<Eigen::Matrix3d>& rotations,
                                            double max_deg) {
  std::vector<int> agree(rotations.size(), 0), total(rotations.size(), 0);
  for (const RelativePose& edge : edges) {
    const bool ok = RotationAngleDeg(rotations[edge.j], edge.R_ij * rotations[edge.i]) <= max_deg;
    for (const uint32_t k : {edge.i, edge.j}) {
      ++total[k];
      agree[k] += ok;
    }
  }
  std::vector<bool> supported(rotations.size());
  for (size_t k = 0; k < rotations.size(); ++k) {
    const int disagree = total[k] - agree[k];
    supported[k] = disagree < 2 || agree[k] >= disagree;
  }
  return supported;
}

std::vector<uint32_t> ReplaceUnsupportedRotations(const Scene& scene,
                                                  const std::vector<uint32_t>& cluster,
                                                  const std::vector<RelativePose>& edges,
                                                  const RotationAveragingOptions& options,
                                                  double max_deg,
                                                  std::vector<Eigen::Matrix3d>* rotations) {
  const std::vector<Eigen::Matrix3d> predicted = *rotations;
  const std::vector<bool> supported = RotationsSupportedByPairs(edges, predicted, max_deg);
  std::vector<uint32_t> replaced;
  if (std::find(supported.begin(), supported.end(), false) == supported.end()) return replaced;
  std::vector<Eigen::Matrix3d> averaged;
  std::vector<int> component;
  AverageClusterRotations(scene, cluster, edges, options, predicted, &averaged, &component);
  const std::vector<Eigen::Matrix3d> expected =
      AlignToFrameOf(averaged, component, predicted, max_deg);
  for (size_t m = 0; m < rotations->size(); ++m) {
    if (!supported[m] && component[m] >= 0) {
      (*rotations)[m] = expected[m];
      replaced.push_back(static_cast<uint32_t>(m));
    }
  }
  return replaced;
}

}  // namespace deepaat
