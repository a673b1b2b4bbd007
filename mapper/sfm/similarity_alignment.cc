#include "mapper/sfm/similarity_alignment.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <unordered_map>

#include "colmap_ext/util/math.h"

namespace deepaat {
namespace {

Eigen::Matrix3Xd ToMatrix(const std::vector<Eigen::Vector3d>& points,
                          const std::vector<size_t>& indices) {
  Eigen::Matrix3Xd matrix(3, indices.size());
  for (size_t i = 0; i < indices.size(); ++i) matrix.col(i) = points[indices[i]];
  return matrix;
}

bool EstimateOn(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst,
                const std::vector<size_t>& indices, Sim3* sim3) {
  return EstimateSim3Umeyama(ToMatrix(src, indices), ToMatrix(dst, indices), sim3);
}

void Residuals(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst,
               const Sim3& sim3, std::vector<double>* residuals) {
  residuals->resize(src.size());
  for (size_t i = 0; i < src.size(); ++i) (*residuals)[i] = (dst[i] - sim3.Apply(src[i])).norm();
}

// Trials for `confidence` that a 3-point sample is all inliers at this
// inlier ratio (RANSAC's adaptive stop), counted from trial + 1.
size_t AdaptiveNumTrials(size_t num_trials, size_t trial, double inlier_ratio, double confidence) {
  const double p_good = inlier_ratio * inlier_ratio * inlier_ratio;
  if (p_good >= 1.0) return trial + 1;
  if (!(p_good > 0.0)) return num_trials;
  const double needed = std::log(1.0 - confidence) / std::log(1.0 - p_good);
  return std::min(num_trials, static_cast<size_t>(std::ceil(needed)) + trial + 1);
}

// The best minimal-sample fit. A fixed threshold scores by inlier count
// (RANSAC); without one, by the median residual (least median of squares,
// < 50% outliers). False if no sample gave a similarity.
bool SampleBestSim3(const std::vector<Eigen::Vector3d>& src,
                    const std::vector<Eigen::Vector3d>& dst, const RobustSim3Options& options,
                    Sim3* best) {
  const size_t n = src.size();
  const bool fixed_threshold = options.max_error > 0.0;
  std::mt19937_64 rng(options.seed);
  std::uniform_int_distribution<size_t> pick(0, n - 1);
  std::vector<double> residuals;
  bool found = false;
  double best_score = std::numeric_limits<double>::infinity();
  size_t num_trials = static_cast<size_t>(std::max(1, options.max_num_trials));
  for (size_t trial = 0; trial < num_trials; ++trial) {
    std::vector<size_t> sample = {pick(rng), pick(rng), pick(rng)};
    if (sample[0] == sample[1] || sample[0] == sample[2] || sample[1] == sample[2]) continue;
    Sim3 candidate;
    if (!EstimateOn(src, dst, sample, &candidate)) continue;
    Residuals(src, dst, candidate, &residuals);
    double score;
    if (fixed_threshold) {
      const size_t inliers = static_cast<size_t>(std::count_if(
          residuals.begin(), residuals.end(), [&](double r) { return r <= options.max_error; }));
      score = -static_cast<double>(inliers);
      if (score < best_score) {
        num_trials = AdaptiveNumTrials(num_trials, trial, static_cast<double>(inliers) / n,
                                       options.confidence);
      }
    } else {
      score = Median(residuals);
    }
    if (score < best_score) {
      best_score = score;
      *best = candidate;
      found = true;
    }
  }
  return found;
}

// Local optimisation: refits on the pairs within `threshold` until the set
// is stable; returns the final inliers (indices).
std::vector<size_t> RefitOnInliers(const std::vector<Eigen::Vector3d>& src,
                                   const std::vector<Eigen::Vector3d>& dst, double threshold,
                                   std::vector<double>* residuals, Sim3* best) {
  std::vector<size_t> inliers;
  for (int iteration = 0; iteration < 10; ++iteration) {
    std::vector<size_t> next;
    for (size_t i = 0; i < src.size(); ++i) {
      if ((*residuals)[i] <= threshold) next.push_back(i);
    }
    if (next == inliers) break;
    Sim3 refit;
    if (!EstimateOn(src, dst, next, &refit)) break;
    inliers = std::move(next);
    *best = refit;
    Residuals(src, dst, *best, residuals);
  }
  return inliers;
}

}  // namespace

bool EstimateSim3(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst,
                  Sim3* sim3) {
  if (src.size() != dst.size()) return false;
  std::vector<size_t> all(src.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = i;
  return EstimateOn(src, dst, all, sim3);
}

bool EstimateSim3Robust(const std::vector<Eigen::Vector3d>& src,
                        const std::vector<Eigen::Vector3d>& dst, const RobustSim3Options& options,
                        RobustSim3Result* result) {
  const size_t n = src.size();
  if (n < 3 || dst.size() != n) return false;
  // Threshold floor for noise-free data: relative to the spread of dst.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& x : dst) mean += x;
  mean /= static_cast<double>(n);
  double spread = 0.0;
  for (const Eigen::Vector3d& x : dst) spread = std::max(spread, (x - mean).norm());
  const double floor = 1e-9 * std::max(spread, 1e-12);

  Sim3 best;
  if (!SampleBestSim3(src, dst, options, &best)) return false;
  std::vector<double> residuals;
  Residuals(src, dst, best, &residuals);
  const double threshold =
      options.max_error > 0.0
          ? options.max_error
          : std::max(floor, 3.0 * 1.4826 * (1.0 + 5.0 / (n - 2.0)) * Median(residuals));
  const std::vector<size_t> inliers = RefitOnInliers(src, dst, threshold, &residuals, &best);
  if (inliers.size() < 3) return false;
  result->sim3 = best;
  result->threshold = threshold;
  result->inliers.assign(n, 0);
  for (size_t i : inliers) result->inliers[i] = 1;
  result->num_inliers = inliers.size();
  return true;
}

void CommonImageCenters(const Reconstruction& src, const Reconstruction& dst,
                        std::vector<Eigen::Vector3d>* src_centers,
                        std::vector<Eigen::Vector3d>* dst_centers) {
  std::unordered_map<std::string, const Image*> dst_by_name;
  for (const Image& image : dst.images) dst_by_name[image.name] = &image;
  src_centers->clear();
  dst_centers->clear();
  for (const Image& image : src.images) {
    const auto it = dst_by_name.find(image.name);
    if (it == dst_by_name.end()) continue;
    src_centers->push_back(image.ProjectionCenter());
    dst_centers->push_back(it->second->ProjectionCenter());
  }
}

bool AlignModels(const Reconstruction& src, const Reconstruction& dst,
                 const RobustSim3Options* robust_options, Sim3* src_to_dst,
                 RobustSim3Result* robust_result) {
  std::vector<Eigen::Vector3d> src_centers, dst_centers;
  CommonImageCenters(src, dst, &src_centers, &dst_centers);
  if (robust_options == nullptr) return EstimateSim3(src_centers, dst_centers, src_to_dst);
  RobustSim3Result local;
  RobustSim3Result* result = robust_result != nullptr ? robust_result : &local;
  if (!EstimateSim3Robust(src_centers, dst_centers, *robust_options, result)) return false;
  *src_to_dst = result->sim3;
  return true;
}

void TransformModel(const Sim3& sim3, Reconstruction* model) {
  for (Point3D& point : model->points3D) point.xyz = sim3.Apply(point.xyz);
  for (Image& image : model->images) {
    const Eigen::Matrix3d R = image.Rotation() * sim3.R.transpose();
    const Eigen::Vector3d center = sim3.Apply(image.ProjectionCenter());
    image.SetPose(R, -R * center);
  }
}

}  // namespace deepaat
