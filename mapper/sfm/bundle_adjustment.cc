#include "mapper/sfm/bundle_adjustment.h"

#include <ceres/ceres.h>
#include <ceres/product_manifold.h>
#include <ceres/rotation.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numeric>
#include <sstream>

#include "colmap_ext/util/error.h"
#include "colmap_ext/util/logging.h"
#include "colmap_ext/util/math.h"
#include "colmap_ext/util/option_check.h"
#include "colmap_ext/util/threading.h"
#include "colmap_ext/util/timer.h"
#include "mapper/sfm/bundle_adjustment_subset.h"
#include "mapper/sfm/reprojection_cost.h"

namespace deepaat {
namespace {

using PoseBlock = std::array<double, kPoseSize>;

ceres::CostFunction* MakeReprojectionCost(CameraModelId model, const Eigen::Vector2d& xy) {
  switch (CameraModelNumParams(model)) {
    case 3:
      return new ReprojectionCost<3>(model, xy);
    case 4:
      return new ReprojectionCost<4>(model, xy);
    case 5:
      return new ReprojectionCost<5>(model, xy);
    case 8:
      return new ReprojectionCost<8>(model, xy);
  }
  throw Error("bundle adjustment: camera model " + CameraModelName(model) + " not supported");
}

// sqrt_information (camera centre - GPS), centre = -R^T t.
struct GpsPriorCost {
  GpsPriorCost(const Eigen::Vector3d& gps, const Eigen::Matrix3d& sqrt_information)
      : gps(gps), sqrt_information(sqrt_information) {}

  template <typename T>
  bool operator()(const T* pose, T* residual) const {
    const T q_inverse[4] = {pose[0], -pose[1], -pose[2], -pose[3]};
    T rotated[3];
    ceres::UnitQuaternionRotatePoint(q_inverse, pose + 4, rotated);
    T error[3];
    for (int i = 0; i < 3; ++i) error[i] = -rotated[i] - T(gps(i));
    for (int i = 0; i < 3; ++i) {
      residual[i] = T(sqrt_information(i, 0)) * error[0] + T(sqrt_information(i, 1)) * error[1] +
                    T(sqrt_information(i, 2)) * error[2];
    }
    return true;
  }

  Eigen::Vector3d gps;
  Eigen::Matrix3d sqrt_information;
};

// RMS reprojection error implied by a Ceres cost (0.5 sum of squared
// residuals, so including loss and priors: a stopping and progress signal,
// not a report).
double RmsFromCost(double cost, size_t num_residuals) {
  return std::sqrt(2.0 * cost / static_cast<double>(std::max<size_t>(1, num_residuals)));
}

// Stops when the RMS (RmsFromCost) improves by less than a pixel tolerance
// on a successful step.
class RmsToleranceCallback : public ceres::IterationCallback {
 public:
  RmsToleranceCallback(size_t num_residuals, double tolerance_px)
      : num_residuals_(num_residuals), tolerance_px_(tolerance_px) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    const double rms = RmsFromCost(summary.cost, num_residuals_);
    if (summary.iteration == 0) {
      last_rms_ = rms;
      return ceres::SOLVER_CONTINUE;
    }
    if (!summary.step_is_successful) return ceres::SOLVER_CONTINUE;
    const double improvement = last_rms_ - rms;
    last_rms_ = rms;
    return improvement < tolerance_px_ ? ceres::SOLVER_TERMINATE_SUCCESSFULLY
                                       : ceres::SOLVER_CONTINUE;
  }

 private:
  size_t num_residuals_;
  double tolerance_px_;
  double last_rms_ = 0.0;
};

// Prints an iteration line when interval_s passed since the last line (or
// the solve's start).
class ProgressCallback : public ceres::IterationCallback {
 public:
  ProgressCallback(size_t num_residuals, double interval_s)
      : num_residuals_(num_residuals), interval_s_(interval_s) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    if (since_last_.ElapsedSeconds() >= interval_s_) {
      char line[96];
      std::snprintf(line, sizeof(line), "    BA iteration %d: RMS %.4g px (robust cost), %.1f s",
                    summary.iteration, RmsFromCost(summary.cost, num_residuals_),
                    solve_.ElapsedSeconds());
      LOG(INFO) << line;
      since_last_.Restart();
    }
    return ceres::SOLVER_CONTINUE;
  }

 private:
  size_t num_residuals_;
  double interval_s_;
  Timer solve_, since_last_;
};

// Views of one model point, for point-wise work with cameras fixed.
void PointViews(const Reconstruction& model, const Point3D& point,
                std::vector<TriangulationView>* views) {
  views->clear();
  for (const TrackElement& element : point.track) {
    const Image* image = model.FindImage(element.image_id);
    TriangulationView view;
    view.camera = model.FindCamera(image->camera_id);
    view.cam_from_world.leftCols<3>() = image->Rotation();
    view.cam_from_world.col(3) = image->cam_from_world.translation;
    view.pixel = image->points2D[element.point2D_idx].xy;
    views->push_back(view);
  }
}

void ResolveLinearSolver(const BundleAdjustmentOptions& options, size_t num_images,
                         ceres::Solver::Options* solver_options, std::string* name) {
  const bool have_sparse = ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE) ||
                           ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE);
  if (static_cast<int>(num_images) <= options.dense_max_images) {
    solver_options->linear_solver_type = ceres::DENSE_SCHUR;
    if (ceres::IsDenseLinearAlgebraLibraryTypeAvailable(ceres::LAPACK)) {
      solver_options->dense_linear_algebra_library_type = ceres::LAPACK;
    }
    *name = "DENSE_SCHUR";
  } else if (static_cast<int>(num_images) <= options.sparse_max_images && have_sparse) {
    solver_options->linear_solver_type = ceres::SPARSE_SCHUR;
    *name = "SPARSE_SCHUR";
  } else {
    solver_options->linear_solver_type = ceres::ITERATIVE_SCHUR;
    solver_options->preconditioner_type = ceres::SCHUR_JACOBI;
    *name = "ITERATIVE_SCHUR+SCHUR_JACOBI";
  }
}

// Median reprojection error over the problem's observations: unlike an RMS
// it says how the bulk fits while gross outliers are still in the problem.
// Points behind a camera count as infinitely wrong.
double ProblemMedianError(const Reconstruction& model,
                          const std::vector<ProblemObservation>& observations) {
  if (observations.empty()) return 0.0;
  const ReprojectionErrors reprojection(model);
  std::vector<double> errors;
  errors.reserve(observations.size());
  for (const ProblemObservation& obs : observations) {
    errors.push_back(
        std::sqrt(reprojection.Squared(obs.image, obs.point2D_idx, model.points3D[obs.point].xyz)));
  }
  return Median(std::move(errors));
}

// One adjustment's Ceres problem over a model: poses in Ceres' blocks
// (copied back by CopyPosesToModel), points and intrinsics in place. The
// losses outlive the problem, which does not own them.
struct AdjustmentProblem {
  AdjustmentProblem(const BundleAdjustmentOptions& options, Reconstruction* model);
  void CopyPosesToModel() const;

  Reconstruction* model;
  std::unordered_map<uint32_t, size_t> image_position, camera_position;
  std::vector<PoseBlock> poses;     // per model image
  std::vector<size_t> used_images;  // model image positions with a residual
  std::vector<char> camera_used;
  std::unique_ptr<ceres::LossFunction> loss;
  std::vector<std::unique_ptr<ceres::LossFunction>> gps_losses;
  ceres::Problem problem;
  std::shared_ptr<ceres::ParameterBlockOrdering> ordering =
      std::make_shared<ceres::ParameterBlockOrdering>();
};

ceres::Problem::Options ProblemOptions() {
  ceres::Problem::Options options;
  options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  return options;
}

AdjustmentProblem::AdjustmentProblem(const BundleAdjustmentOptions& options, Reconstruction* model)
    : model(model),
      poses(model->images.size()),
      camera_used(model->cameras.size(), 0),
      loss(MakeLossFunction(options.loss_function, options.loss_scale_px)),
      problem(ProblemOptions()) {
  for (size_t i = 0; i < model->images.size(); ++i) {
    const Image& image = model->images[i];
    image_position[image.image_id] = i;
    // The block's quaternion is (w, x, y, z), as ceres::QuaternionManifold's.
    const Eigen::Quaterniond& rotation = image.cam_from_world.rotation;
    const Eigen::Vector4d q =
        Eigen::Vector4d(rotation.w(), rotation.x(), rotation.y(), rotation.z()).normalized();
    const Eigen::Vector3d& t = image.cam_from_world.translation;
    poses[i] = {q(0), q(1), q(2), q(3), t(0), t(1), t(2)};
  }
  for (size_t c = 0; c < model->cameras.size(); ++c) {
    camera_position[model->cameras[c].camera_id] = c;
  }
}

void AdjustmentProblem::CopyPosesToModel() const {
  for (size_t i = 0; i < model->images.size(); ++i) {
    const PoseBlock& pose = poses[i];
    const Eigen::Vector4d q = Eigen::Vector4d(pose[0], pose[1], pose[2], pose[3]).normalized();
    model->images[i].cam_from_world = Rigid3d(Eigen::Quaterniond(q(0), q(1), q(2), q(3)),
                                              Eigen::Vector3d(pose[4], pose[5], pose[6]));
  }
}

// Points are eliminated first (Schur group 0), poses (1) and cameras (2 + c) after.
void AddReprojectionResiduals(const std::vector<ProblemObservation>& observations,
                              AdjustmentProblem* adjustment, BundleAdjustmentSummary* summary) {
  Reconstruction& model = *adjustment->model;
  std::vector<char> image_used(model.images.size(), 0), point_used(model.points3D.size(), 0);
  for (const ProblemObservation& obs : observations) {
    Image& image = model.images[obs.image];
    const size_t c = adjustment->camera_position.at(image.camera_id);
    Camera& camera = model.cameras[c];
    double* xyz = model.points3D[obs.point].xyz.data();
    adjustment->problem.AddResidualBlock(
        MakeReprojectionCost(camera.model, image.points2D[obs.point2D_idx].xy),
        adjustment->loss.get(), adjustment->poses[obs.image].data(), xyz, camera.params.data());
    image_used[obs.image] = 1;
    adjustment->camera_used[c] = 1;
    if (!point_used[obs.point]) adjustment->ordering->AddElementToGroup(xyz, 0);
    point_used[obs.point] = 1;
  }
  summary->num_residuals = observations.size();
  for (char used : point_used) summary->num_points += used;
  for (size_t i = 0; i < model.images.size(); ++i) {
    if (image_used[i]) adjustment->used_images.push_back(i);
  }
  summary->num_images = adjustment->used_images.size();
}

// A prior per adjusted image with a GPS position: its own covariance if the
// database gave one, else the isotropic sigma.
void AddGpsPriorResiduals(const BundleAdjustmentOptions& options, const GpsPriors& gps,
                          AdjustmentProblem* adjustment) {
  for (size_t i : adjustment->used_images) {
    const auto it = gps.find(adjustment->model->images[i].image_id);
    if (it == gps.end()) continue;
    ceres::LossFunction* gps_loss =
        options.gps_loss_scale > 0 ? new ceres::HuberLoss(options.gps_loss_scale) : nullptr;
    if (gps_loss != nullptr) adjustment->gps_losses.emplace_back(gps_loss);
    const GpsPrior& prior = it->second;
    const Eigen::Matrix3d sqrt_information =
        prior.has_sqrt_information
            ? prior.sqrt_information
            : Eigen::Matrix3d(Eigen::Matrix3d::Identity() / options.gps_sigma_m);
    adjustment->problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<GpsPriorCost, 3, kPoseSize>(
            new GpsPriorCost(prior.position, sqrt_information)),
        gps_loss, adjustment->poses[i].data());
  }
}

// Without a prior the gauge (7 dof) stays free: LM's damping handles the
// rank deficiency, as COLMAP's bundle_adjuster does. Holding one image's
// pose instead would, under a robust loss, leave a badly placed held image
// as an "outlier" while the rest converges around it.
void ParameterizePoses(const BundleAdjustmentOptions& options, AdjustmentProblem* adjustment) {
  using PoseManifold =
      ceres::ProductManifold<ceres::QuaternionManifold, ceres::EuclideanManifold<3>>;
  for (size_t i : adjustment->used_images) {
    double* pose = adjustment->poses[i].data();
    adjustment->ordering->AddElementToGroup(pose, 1);
    if (options.refine_poses) {
      adjustment->problem.SetManifold(pose, new PoseManifold());
    } else {
      adjustment->problem.SetParameterBlockConstant(pose);
    }
  }
}

// Intrinsics shared per camera; principal point (and whatever is not
// refined) held by a subset manifold. Each camera is a Schur group of its
// own after the poses' (2 + c): Ceres orders a group's blocks by address
// (std::set<double*>), and camera.params is a heap block of its own, so in
// the poses' group the intrinsics' place in the reduced camera system (and
// the dense Cholesky's rounding) followed the heap layout, which the
// clusters' parallel pose initialisation leaves timing-dependent.
void ParameterizeCameras(const BundleAdjustmentOptions& options, AdjustmentProblem* adjustment) {
  for (size_t c = 0; c < adjustment->model->cameras.size(); ++c) {
    if (!adjustment->camera_used[c]) continue;
    Camera& camera = adjustment->model->cameras[c];
    adjustment->ordering->AddElementToGroup(camera.params.data(), 2 + static_cast<int>(c));
    std::vector<int> constant;
    if (!options.refine_focal_length) {
      for (int idx : camera.FocalLengthIdxs()) constant.push_back(idx);
    }
    if (!options.refine_principal_point) {
      for (int idx : camera.PrincipalPointIdxs()) constant.push_back(idx);
    }
    if (!options.refine_extra_params) {
      for (int idx : camera.ExtraParamsIdxs()) constant.push_back(idx);
    }
    if (constant.size() == camera.params.size()) {
      adjustment->problem.SetParameterBlockConstant(camera.params.data());
    } else if (!constant.empty()) {
      adjustment->problem.SetManifold(
          camera.params.data(),
          new ceres::SubsetManifold(static_cast<int>(camera.params.size()), constant));
    }
  }
}

ceres::Solver::Options MakeSolverOptions(const BundleAdjustmentOptions& options,
                                         BundleAdjustmentSummary* summary) {
  ceres::Solver::Options solver_options;
  ResolveLinearSolver(options, summary->num_images, &solver_options, &summary->linear_solver);
  solver_options.num_threads = solver_options.linear_solver_type == ceres::DENSE_SCHUR
                                   ? std::max(1, options.dense_solver_threads)
                                   : ResolveNumThreads(options.num_threads);
  const bool dogleg = options.trust_region == TrustRegionStrategy::kDogleg &&
                      solver_options.linear_solver_type != ceres::ITERATIVE_SCHUR;
  solver_options.trust_region_strategy_type = dogleg ? ceres::DOGLEG : ceres::LEVENBERG_MARQUARDT;
  summary->trust_region = dogleg ? "dogleg" : "LM";
  solver_options.max_num_iterations = options.max_num_iterations;
  solver_options.function_tolerance = options.function_tolerance;
  solver_options.gradient_tolerance = options.gradient_tolerance;
  solver_options.parameter_tolerance = options.parameter_tolerance;
  solver_options.minimizer_progress_to_stdout = options.print_progress;
  solver_options.logging_type =
      options.print_progress ? ceres::PER_MINIMIZER_ITERATION : ceres::SILENT;
  return solver_options;
}

void SolveProblem(const BundleAdjustmentOptions& options, AdjustmentProblem* adjustment,
                  BundleAdjustmentSummary* summary) {
  ceres::Solver::Options solver_options = MakeSolverOptions(options, summary);
  solver_options.linear_solver_ordering = adjustment->ordering;
  RmsToleranceCallback rms_callback(summary->num_residuals, options.rms_tolerance_px);
  // Progress first: Ceres calls no callback after one that terminates.
  ProgressCallback progress_callback(summary->num_residuals, options.progress_interval_s);
  if (options.progress_interval_s > 0) solver_options.callbacks.push_back(&progress_callback);
  if (options.rms_tolerance_px > 0) solver_options.callbacks.push_back(&rms_callback);
  ceres::Solver::Summary ceres_summary;
  ceres::Solve(solver_options, &adjustment->problem, &ceres_summary);
  summary->success = ceres_summary.IsSolutionUsable();
  summary->message = ceres_summary.message;
  summary->initial_cost = ceres_summary.initial_cost;
  summary->final_cost = ceres_summary.final_cost;
  summary->num_iterations = static_cast<int>(ceres_summary.iterations.size()) - 1;
}

}  // namespace

TrustRegionStrategy TrustRegionStrategyFromName(const std::string& name) {
  if (name == "dogleg") return TrustRegionStrategy::kDogleg;
  if (name == "levenberg_marquardt" || name == "lm") {
    return TrustRegionStrategy::kLevenbergMarquardt;
  }
  throw Error("unknown trust region strategy '" + name + "' (dogleg or levenberg_marquardt)");
}

std::string BundleAdjustmentSummary::ToString() const {
  std::ostringstream out;
  out.precision(4);
  out << "BA: " << num_images << " images, " << num_points << " points (" << num_residuals
      << " observations";
  if (num_other_points > 0) out << "; +" << num_other_points << " points refined alone";
  out << "), " << linear_solver << " + " << trust_region << ", " << num_iterations
      << " iterations, median error " << initial_median_error_px << " -> " << final_median_error_px
      << " px, " << time_s << " s";
  if (point_refinement_time_s > 0) out << " (" << point_refinement_time_s << " s points alone)";
  if (!success) out << " (FAILED: " << message << ")";
  return out.str();
}

void RefinePointsWithFixedCameras(const BundleAdjustmentOptions& options,
                                  const std::vector<uint8_t>* which, Reconstruction* model) {
  model->RebuildIndex();
  ParallelFor(model->points3D.size(), options.num_threads, [&](size_t begin, size_t end) {
    std::vector<TriangulationView> views;
    for (size_t p = begin; p < end; ++p) {
      if (which != nullptr && !(*which)[p]) continue;
      Point3D& point = model->points3D[p];
      if (point.track.size() < 2) continue;
      PointViews(*model, point, &views);
      RefinePoint(views, options.point_refinement_iterations, options.loss_function,
                  options.loss_scale_px, &point.xyz);
    }
  });
}

BundleAdjustmentSummary BundleAdjust(const BundleAdjustmentOptions& options, const GpsPriors* gps,
                                     Reconstruction* model) {
  const Timer timer;
  BundleAdjustmentSummary summary;
  model->RebuildIndex();
  if (model->images.size() < 2 || model->points3D.empty()) {
    summary.message = "nothing to adjust (" + std::to_string(model->images.size()) + " images, " +
                      std::to_string(model->points3D.size()) + " points)";
    return summary;
  }
  AdjustmentProblem adjustment(options, model);
  std::vector<uint8_t> refine_alone;
  const std::vector<ProblemObservation> observations =
      SelectProblemObservations(options, *model, adjustment.image_position, &refine_alone);
  AddReprojectionResiduals(observations, &adjustment, &summary);
  if (options.refine_other_points) {
    for (uint8_t alone : refine_alone) summary.num_other_points += alone;
  }
  if (gps != nullptr && options.refine_poses) AddGpsPriorResiduals(options, *gps, &adjustment);
  ParameterizePoses(options, &adjustment);
  ParameterizeCameras(options, &adjustment);

  summary.initial_median_error_px = ProblemMedianError(*model, observations);
  SolveProblem(options, &adjustment, &summary);
  adjustment.CopyPosesToModel();
  summary.final_median_error_px = ProblemMedianError(*model, observations);

  if (options.refine_other_points && summary.num_other_points > 0) {
    const Timer refine_timer;
    RefinePointsWithFixedCameras(options, &refine_alone, model);
    summary.point_refinement_time_s = refine_timer.ElapsedSeconds();
  }
  if (options.update_point_errors) {
    model->UpdatePointErrors();
    summary.final_mean_error_px = model->MeanReprojectionError();
  }
  summary.time_s = timer.ElapsedSeconds();
  return summary;
}

void BundleAdjustmentOptions::Check() const {
  CheckOption(IsFiniteAbove(loss_scale_px, 0), loss_scale_px, "loss_scale_px", "> 0");
  CheckOption(IsFiniteAbove(gps_sigma_m, 0), gps_sigma_m, "gps_sigma_m", "> 0");
  CheckOption(std::isfinite(gps_loss_scale), gps_loss_scale, "gps_loss_scale", "finite");
  CheckOption(subset_grid_size >= 1, subset_grid_size, "subset_grid_size", ">= 1");
  CheckOption(point_refinement_iterations >= 0, point_refinement_iterations,
              "point_refinement_iterations", ">= 0");
  CheckOption(max_num_iterations >= 1, max_num_iterations, "max_num_iterations", ">= 1");
  CheckOption(IsFiniteAtLeast(function_tolerance, 0), function_tolerance, "function_tolerance",
              ">= 0");
  CheckOption(IsFiniteAtLeast(gradient_tolerance, 0), gradient_tolerance, "gradient_tolerance",
              ">= 0");
  CheckOption(IsFiniteAtLeast(parameter_tolerance, 0), parameter_tolerance, "parameter_tolerance",
              ">= 0");
  CheckOption(IsFiniteAtLeast(rms_tolerance_px, 0), rms_tolerance_px, "rms_tolerance_px",
              ">= 0 (0: Ceres' own stops)");
  CheckOption(dense_max_images >= 0, dense_max_images, "dense_max_images", ">= 0");
  CheckOption(sparse_max_images >= 0, sparse_max_images, "sparse_max_images", ">= 0");
  CheckOption(std::isfinite(progress_interval_s), progress_interval_s, "progress_interval_s",
              "finite");
}

}  // namespace deepaat
