#pragma once
// Global bundle adjustment (Ceres) on a Reconstruction: poses (quaternion +
// translation per image), points, per-camera intrinsics shared by the
// images of that camera, optional GPS prior on the camera centres. The
// controller that runs it with the filters and re-triangulation is
// global_refinement.h; the filters are observation_filters.h.
//
// Speed strategy: the cameras are adjusted on a well-spread subset of the
// tracks (per image at most `max_points_per_image` long tracks picked over a
// spatial grid), then every other point is refined alone with the cameras
// fixed (independent 3-parameter problems, parallel). On aerial blocks the
// subset holds a few percent of the residuals and gives the same cameras.
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "mapper/scene/reconstruction.h"
#include "mapper/scene/scene.h"
#include "mapper/sfm/triangulation.h"

namespace deepaat {

// The GPS camera centre of one image in the model's (ENU) frame, metres.
struct GpsPrior {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  // Weighs the prior residual (centre - position): the inverse Cholesky
  // factor of the database's position_covariance. Without one the BA
  // weighs by 1 / gps_sigma_m.
  bool has_sqrt_information = false;
  Eigen::Matrix3d sqrt_information = Eigen::Matrix3d::Identity();
};

using GpsPriors = std::unordered_map<image_t, GpsPrior>;

enum class TrustRegionStrategy { kLevenbergMarquardt, kDogleg };
// "dogleg" or "levenberg_marquardt" (also "lm"); deepaat::Error otherwise.
TrustRegionStrategy TrustRegionStrategyFromName(const std::string& name);

struct BundleAdjustmentOptions {
  LossFunctionType loss_function = LossFunctionType::kCauchy;
  double loss_scale_px = 1.0;

  // As COLMAP's defaults: focal and distortion refined, principal point fixed.
  bool refine_focal_length = true;
  bool refine_extra_params = true;
  bool refine_principal_point = false;
  bool refine_poses = true;

  // GPS prior (used when priors are passed): residual (c - gps) / sigma per
  // axis, or sqrt_information (c - gps) where the priors give it. It also fixes the gauge; without
  // priors the gauge stays free (LM damping), as in COLMAP's bundle_adjuster.
  double gps_sigma_m = 3.0;
  // Robust loss on the GPS residual (in sigmas; <= 0: plain squares).
  double gps_loss_scale = 3.0;

  // Subset of tracks adjusted jointly with the cameras (<= 0: all points).
  int max_points_per_image = 200;
  int subset_grid_size = 4;  // grid cells per image side for the picking
  // A subset point enters the joint problem with at most this many of its
  // observations, spread along its track (<= 1: all); it is refined with all
  // of them afterwards. Bounds the Schur complement's cost (track length^2).
  int max_observations_per_point = 10;
  // Refine the points outside the subset with the cameras fixed afterwards.
  bool refine_other_points = true;
  // Recompute every point's error at the end (false when a re-triangulation
  // or the reprojection filter sets them next, as in RefineGlobally).
  bool update_point_errors = true;
  int point_refinement_iterations = 5;

  // Ceres.
  int num_threads = -1;  // <= 0: all cores
  // Dogleg takes the undamped Gauss-Newton step whenever it fits the trust
  // region; Levenberg-Marquardt's damping holds back the weakly determined
  // bending of a block, so that the RMS stop comes early (docs/benchmarks.md).
  // Ceres' dogleg needs an exact linear solver: ITERATIVE_SCHUR uses LM.
  TrustRegionStrategy trust_region = TrustRegionStrategy::kDogleg;
  int max_num_iterations = 50;
  double function_tolerance = 1e-6;
  double gradient_tolerance = 1e-10;
  double parameter_tolerance = 1e-8;
  // Extra stop: the RMS reprojection error improved by less than this many
  // pixels over the last iteration (0: off). With Levenberg-Marquardt the
  // focal length and the block's bending move the RMS very little per
  // iteration, so a loose stop leaves them short; dogleg's Gauss-Newton
  // steps take those modes at once (GlobalRefinementOptions stops at 0.01).
  double rms_tolerance_px = 1e-3;
  // Solver by problem size: DENSE_SCHUR up to dense_max_images, SPARSE_SCHUR
  // up to sparse_max_images, then ITERATIVE_SCHUR + SCHUR_JACOBI. COLMAP
  // switches to the iterative solver at 1,000 images; on the subset problem
  // the sparse Cholesky stays cheaper well beyond. The dense Schur
  // complement (LAPACK's Cholesky where Ceres has it) beats the sparse one
  // up to a few hundred images: its sparse path re-sorts the reduced camera
  // matrix's triplets every iteration (docs/benchmarks.md).
  int dense_max_images = 300;
  int sparse_max_images = 10000;
  // Ceres threads for a DENSE_SCHUR problem (num_threads still runs the
  // point-wise work). Every point's Schur update locks the blocks of the
  // shared intrinsics, so a second thread mostly waits.
  int dense_solver_threads = 1;
  bool print_progress = false;  // Ceres per-iteration lines on stdout
  // A one-line progress report ("BA iteration k: ...") whenever this many
  // seconds passed since the solve's last one (<= 0: off): silent on small
  // blocks, alive on long ones.
  double progress_interval_s = 5.0;

  // Throws InvalidOptionError (colmap_ext/util/option_check.h) naming the
  // first field with a bad value.
  void Check() const;
};

struct BundleAdjustmentSummary {
  bool success = false;  // Ceres returned a usable solution
  std::string message;   // Ceres termination message / why nothing was done
  std::string linear_solver;
  std::string trust_region;  // "dogleg" or "LM"
  size_t num_images = 0;
  size_t num_points = 0;        // in the joint problem
  size_t num_residuals = 0;     // reprojection residual blocks (observations)
  size_t num_other_points = 0;  // refined afterwards with cameras fixed
  double initial_cost = 0.0;
  double final_cost = 0.0;
  double initial_median_error_px = 0.0;  // over the joint problem's observations
  double final_median_error_px = 0.0;
  double final_mean_error_px = 0.0;  // model-wide mean point error, after (0 if not updated)
  int num_iterations = 0;
  double time_s = 0.0;  // total, including point refinement
  double point_refinement_time_s = 0.0;
  std::string ToString() const;  // one line for logs
};

// Adjusts `model` in place (gps may be nullptr). Points' `error` fields are
// updated unless options.update_point_errors is false. Fails softly
// (success = false, model untouched) on an empty model.
BundleAdjustmentSummary BundleAdjust(const BundleAdjustmentOptions& options, const GpsPriors* gps,
                                     Reconstruction* model);

// Refines each point alone with the cameras fixed (Gauss-Newton on the
// pixel error, robust loss as options): every point, or those with a
// nonzero entry in `which` (indexed like model->points3D).
void RefinePointsWithFixedCameras(const BundleAdjustmentOptions& options,
                                  const std::vector<uint8_t>* which, Reconstruction* model);

}  // namespace deepaat
