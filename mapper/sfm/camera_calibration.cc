#include "mapper/sfm/camera_calibration.h"

#include <ceres/ceres.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "colmap_ext/util/math.h"
#include "colmap_ext/util/option_check.h"
#include "mapper/sfm/relative_pose.h"

namespace deepaat {
namespace {

// SIMPLE_RADIAL or RADIAL with every radial term 0: what COLMAP writes for
// a lens nothing calibrated.
bool Uncalibrated(const Camera& camera) {
  switch (camera.model) {
    case CameraModelId::kSimpleRadial:
      return camera.params[3] == 0.0;
    case CameraModelId::kRadial:
      return camera.params[3] == 0.0 && camera.params[4] == 0.0;
    default:
      return false;
  }
}

// The undistorted normalised point whose SIMPLE_RADIAL image is `distorted`
// (d = u (1 + k |u|^2)), by fixed-point steps: they contract by about
// 2 |k| |u|^2, at most 0.5 within the bounds the solver keeps k in.
template <typename T>
Eigen::Matrix<T, 3, 1> Undistort(const T& k, const Eigen::Vector2d& distorted) {
  const Eigen::Matrix<T, 2, 1> d = distorted.cast<T>();
  Eigen::Matrix<T, 2, 1> u = d;
  for (int step = 0; step < 12; ++step) u = d / (T(1) + k * u.squaredNorm());
  return u.homogeneous();
}

// Sampson distance (pixels) of a correspondence of distorted normalised
// points to E = [t]x R, through the radial term k.
struct DistortedSampsonCost {
  DistortedSampsonCost(const Eigen::Vector2d& d1, const Eigen::Vector2d& d2, double focal)
      : d1_(d1), d2_(d2), focal_(focal) {}

  template <typename T>
  bool operator()(const T* k, const T* quaternion, const T* translation, T* residual) const {
    residual[0] = SampsonDistancePx<T>(quaternion, translation, Undistort(k[0], d1_),
                                       Undistort(k[0], d2_), focal_);
    return true;
  }

 private:
  Eigen::Vector2d d1_, d2_;
  double focal_;
};

// One pair of the fit: its relative pose (refitted) and its matches as
// distorted normalised points.
struct PairFit {
  Eigen::Quaterniond q;
  Eigen::Vector3d t;
  std::vector<Eigen::Vector2d> d1, d2;
};

// Up to max_pairs of the camera's strongest pairs (one per image), with
// their poses through the database camera and max_matches_per_pair matches.
std::vector<PairFit> CollectPairs(const Scene& scene,
                                  const std::vector<std::vector<uint32_t>>& image_tracks,
                                  const std::vector<uint32_t>& images, const Camera& camera,
                                  const CameraCalibrationOptions& options) {
  RelativePoseOptions pose_options;
  pose_options.max_pairs_per_image = 1;
  pose_options.num_threads = options.num_threads;
  std::vector<RelativePose> poses =
      EstimateClusterRelativePoses(scene, image_tracks, images, pose_options);
  std::sort(poses.begin(), poses.end(), [](const RelativePose& a, const RelativePose& b) {
    return a.num_inliers > b.num_inliers;
  });
  const double f = camera.params[0], cx = camera.params[1], cy = camera.params[2];
  std::vector<PairFit> pairs;
  std::vector<Eigen::Vector2d> pixels1, pixels2;
  for (const RelativePose& pose : poses) {
    if (pairs.size() >= size_t(options.max_pairs)) break;
    PairKeypoints(scene, image_tracks, images[pose.i], images[pose.j], &pixels1, &pixels2);
    if (pixels1.size() < size_t(options.min_pair_matches)) continue;
    PairFit pair{Eigen::Quaterniond(pose.R_ij), pose.t_ij.normalized(), {}, {}};
    const size_t stride = std::max<size_t>(1, pixels1.size() / options.max_matches_per_pair);
    for (size_t m = 0; m < pixels1.size(); m += stride) {
      pair.d1.push_back((pixels1[m] - Eigen::Vector2d(cx, cy)) / f);
      pair.d2.push_back((pixels2[m] - Eigen::Vector2d(cx, cy)) / f);
    }
    pairs.push_back(std::move(pair));
  }
  return pairs;
}

double MedianError(const std::vector<PairFit>& pairs, double k, double focal) {
  std::vector<double> errors;
  for (const PairFit& pair : pairs) {
    for (size_t m = 0; m < pair.d1.size(); ++m) {
      double residual;
      DistortedSampsonCost(pair.d1[m], pair.d2[m], focal)(&k, pair.q.coeffs().data(), pair.t.data(),
                                                          &residual);
      errors.push_back(std::abs(residual));
    }
  }
  if (errors.empty()) return 0.0;
  return Median(std::move(errors));
}

// Refits every pair's pose, and k unless hold_k, under the Cauchy loss.
void Fit(const CameraCalibrationOptions& options, double focal, double max_abs_k, bool hold_k,
         double* k, std::vector<PairFit>* pairs) {
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  ceres::EigenQuaternionManifold quaternion_manifold;
  ceres::SphereManifold<3> sphere_manifold;
  ceres::CauchyLoss loss(options.loss_scale_px);
  problem.AddParameterBlock(k, 1);
  for (PairFit& pair : *pairs) {
    problem.AddParameterBlock(pair.q.coeffs().data(), 4, &quaternion_manifold);
    problem.AddParameterBlock(pair.t.data(), 3, &sphere_manifold);
    for (size_t m = 0; m < pair.d1.size(); ++m) {
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<DistortedSampsonCost, 1, 1, 4, 3>(
                                   new DistortedSampsonCost(pair.d1[m], pair.d2[m], focal)),
                               &loss, k, pair.q.coeffs().data(), pair.t.data());
    }
  }
  if (hold_k) {
    problem.SetParameterBlockConstant(k);
  } else {
    problem.SetParameterLowerBound(k, 0, -max_abs_k);
    problem.SetParameterUpperBound(k, 0, max_abs_k);
  }
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  solver.max_num_iterations = 30;
  solver.num_threads = options.num_threads > 0 ? options.num_threads : 1;
  solver.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
}

}  // namespace

std::string FormatCameraCalibration(const CameraCalibration& c) {
  char line[240];
  std::snprintf(line, sizeof(line),
                "camera %u: k = %.4g from %d pairs, their median Sampson distance %.2f px "
                "against %.2f px with k = 0: %s",
                c.camera_id, c.k_estimated, c.num_pairs, c.median_error_px_after,
                c.median_error_px_before, c.applied ? "taken" : "k = 0 kept");
  return line;
}

std::vector<CameraCalibration> CalibrateRadialDistortion(const CameraCalibrationOptions& options,
                                                         Scene* scene) {
  std::vector<CameraCalibration> calibrations;
  if (options.skip) return calibrations;
  std::vector<std::vector<uint32_t>> image_tracks;
  for (size_t c = 0; c < scene->cameras.size(); ++c) {
    Camera& camera = scene->cameras[c];
    if (!Uncalibrated(camera)) continue;
    std::vector<uint32_t> images;
    for (size_t i = 0; i < scene->images.size(); ++i) {
      if (scene->images[i].camera_index == c) images.push_back(uint32_t(i));
    }
    if (images.size() < 2) continue;
    if (image_tracks.empty()) image_tracks = BuildImageTrackIndex(*scene);
    std::vector<PairFit> pairs = CollectPairs(*scene, image_tracks, images, camera, options);
    if (pairs.size() < 3) continue;
    // |k| r^2 <= 0.25 at the image corner: a quarter of the radius, past any
    // lens COLMAP's one-term model describes, and where Undistort converges.
    const double f = camera.params[0];
    const double corner = std::hypot(std::max(camera.params[1], camera.width - camera.params[1]),
                                     std::max(camera.params[2], camera.height - camera.params[2])) /
                          f;
    const double max_abs_k = 0.25 / (corner * corner);
    CameraCalibration calibration;
    calibration.camera_id = camera.camera_id;
    calibration.num_pairs = int(pairs.size());
    double k = 0.0;
    Fit(options, f, max_abs_k, /*hold_k=*/true, &k, &pairs);
    calibration.median_error_px_before = MedianError(pairs, 0.0, f);
    Fit(options, f, max_abs_k, /*hold_k=*/false, &k, &pairs);
    calibration.k_estimated = k;
    calibration.median_error_px_after = MedianError(pairs, k, f);
    calibration.applied =
        std::isfinite(k) && calibration.median_error_px_after <=
                                options.max_error_ratio * calibration.median_error_px_before;
    if (calibration.applied) {
      camera.params[3] = k;
      scene->cameras_recalibrated.resize(scene->cameras.size(), 0);
      scene->cameras_recalibrated[c] = 1;
    }
    calibrations.push_back(calibration);
  }
  return calibrations;
}

void CameraCalibrationOptions::Check() const {
  CheckOption(IsFiniteAtLeast(min_registered_fraction, 0) && min_registered_fraction <= 1,
              min_registered_fraction, "min_registered_fraction", "in [0, 1]");
  CheckOption(max_pairs >= 1, max_pairs, "max_pairs", ">= 1");
  CheckOption(max_matches_per_pair >= 1, max_matches_per_pair, "max_matches_per_pair", ">= 1");
  CheckOption(min_pair_matches >= 1, min_pair_matches, "min_pair_matches", ">= 1");
  CheckOption(IsFiniteAbove(loss_scale_px, 0), loss_scale_px, "loss_scale_px", "> 0");
  CheckOption(IsFiniteAbove(max_error_ratio, 0), max_error_ratio, "max_error_ratio", "> 0");
}

}  // namespace deepaat
