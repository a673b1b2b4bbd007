#pragma once
// Similarity transforms (scale, rotation, translation) between two
// reconstructions: Umeyama's closed form, a robust LO-RANSAC variant, and
// model <-> model alignment by image name (camera centres).
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "colmap_ext/geometry/sim3.h"
#include "mapper/scene/reconstruction.h"

namespace deepaat {

// Least-squares dst ~ sim(src) (Umeyama 1991). Needs >= 3 non-collinear
// pairs; false otherwise.
bool EstimateSim3(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst,
                  Sim3* sim3);

struct RobustSim3Options {
  // Inlier threshold on |dst - sim(src)| in dst units. <= 0: adaptive,
  // 3 x 1.4826 x the median residual of the all-pairs Umeyama fit
  // (floored at 1e-9 x the point spread).
  double max_error = 0.0;
  int max_num_trials = 2000;
  double confidence = 0.9999;
  uint64_t seed = 1;
};

struct RobustSim3Result {
  Sim3 sim3;
  std::vector<char> inliers;  // per pair
  size_t num_inliers = 0;
  double threshold = 0.0;  // the threshold used
};

// RANSAC on minimal 3-point samples, the best consensus refitted on its
// inliers (local optimisation) until stable. False if < 3 pairs or no
// valid sample.
bool EstimateSim3Robust(const std::vector<Eigen::Vector3d>& src,
                        const std::vector<Eigen::Vector3d>& dst, const RobustSim3Options& options,
                        RobustSim3Result* result);

// Camera centres of the images both models register, paired by name.
void CommonImageCenters(const Reconstruction& src, const Reconstruction& dst,
                        std::vector<Eigen::Vector3d>* src_centers,
                        std::vector<Eigen::Vector3d>* dst_centers);

// The sim3 taking `src` into the frame of `dst` (robust if robust_options
// is given, else plain Umeyama). False if fewer than 3 common images.
bool AlignModels(const Reconstruction& src, const Reconstruction& dst,
                 const RobustSim3Options* robust_options, Sim3* src_to_dst,
                 RobustSim3Result* robust_result = nullptr);

// Applies x -> sim(x) to points and camera poses (R' = R R_s^T,
// c' = sim(c)); cameras and observations are unchanged.
void TransformModel(const Sim3& sim3, Reconstruction* model);

}  // namespace deepaat
