#include "mapper/sfm/triangulation.h"

#include <ceres/jet.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <unordered_map>

#include "colmap_ext/util/error.h"
#include "colmap_ext/util/option_check.h"
#include "colmap_ext/util/threading.h"

namespace deepaat {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr size_t kMaxNumCameraParams = 16;

// Pixel of X in a view and, with `jacobian`, d pixel / d X: the rigid
// transform and the perspective division analytically, the camera model by
// a Jet over (u, v) only (a Jet over X through all of it did three times
// the work). False if X is not in front of the camera.
bool ProjectToPixel(const TriangulationView& view, const Eigen::Vector3d& X, Eigen::Vector2d* pixel,
                    Eigen::Matrix<double, 2, 3>* jacobian = nullptr) {
  const auto R = view.cam_from_world.leftCols<3>();
  const Eigen::Vector3d local = R * X + view.cam_from_world.col(3);
  if (!InFrontOfCamera(local)) return false;
  const double u = local.x() / local.z(), v = local.y() / local.z();
  if (jacobian == nullptr) {
    CamToImageT(view.camera->model, view.camera->params.data(), u, v, &pixel->x(), &pixel->y());
    return true;
  }
  using Jet = ceres::Jet<double, 2>;
  Jet params[kMaxNumCameraParams];
  for (size_t i = 0; i < view.camera->params.size() && i < kMaxNumCameraParams; ++i) {
    params[i] = Jet(view.camera->params[i]);
  }
  Jet x, y;
  CamToImageT(view.camera->model, params, Jet(u, 0), Jet(v, 1), &x, &y);
  *pixel = Eigen::Vector2d(x.a, y.a);
  const double inv_z = 1.0 / local.z();
  Eigen::Matrix<double, 2, 3> division;  // d(u, v) / d local
  division << inv_z, 0.0, -u * inv_z, 0.0, inv_z, -v * inv_z;
  Eigen::Matrix2d distortion;  // d pixel / d(u, v)
  distortion << x.v(0), x.v(1), y.v(0), y.v(1);
  *jacobian = distortion * division * R;
  return true;
}

// Squared pixel error, or +inf behind the camera.
double SquaredError(const TriangulationView& view, const Eigen::Vector3d& X) {
  Eigen::Vector2d pixel;
  if (!ProjectToPixel(view, X, &pixel)) return kInf;
  return (pixel - view.pixel).squaredNorm();
}

double RobustCost(const std::vector<TriangulationView>& views, const ceres::LossFunction* loss,
                  const Eigen::Vector3d& X) {
  double cost = 0.0;
  for (const TriangulationView& view : views) {
    const double s = SquaredError(view, X);
    if (!std::isfinite(s)) return kInf;
    double rho[3];
    EvaluateLoss(loss, s, rho);
    cost += rho[0];
  }
  return cost;
}

// Per scene image: its camera (nullptr if not registered) and pose [R | t].
struct ImageGeometry {
  std::vector<const Camera*> cameras;
  std::vector<Matrix3x4d> cam_from_world;
};

std::vector<Matrix3x4d> PoseMatrices(const std::vector<ImagePose>& poses) {
  std::vector<Matrix3x4d> matrices(poses.size(), Matrix3x4d::Identity());
  for (size_t i = 0; i < poses.size(); ++i) {
    if (poses[i].registered) matrices[i] = poses[i].cam_from_world.ToMatrix();
  }
  return matrices;
}

struct TrackResult {
  TriangulationStatus status = TriangulationStatus::kTooFewObservations;
  TriangulatedPoint point;
  std::vector<uint32_t> observations;  // kept observation indices into the track
};

std::vector<TrackResult> TriangulateTracks(const Scene& scene, const ImageGeometry& geometry,
                                           const ObservationMask* keep,
                                           const TriangulationOptions& options) {
  if (keep != nullptr && keep->size() != scene.tracks.size()) {
    throw Error("triangulation: observation mask has " + std::to_string(keep->size()) +
                " tracks, the scene " + std::to_string(scene.tracks.size()));
  }
  for (size_t t = 0; keep != nullptr && t < scene.tracks.size(); ++t) {
    if ((*keep)[t].size() != scene.tracks[t].observations.size()) {
      throw Error("triangulation: observation mask of track " + std::to_string(t) + " has " +
                  std::to_string((*keep)[t].size()) + " entries for " +
                  std::to_string(scene.tracks[t].observations.size()) + " observations");
    }
  }
  std::vector<TrackResult> results(scene.tracks.size());
  ParallelFor(scene.tracks.size(), options.num_threads, [&](size_t begin, size_t end) {
    std::vector<TriangulationView> views;
    std::vector<uint32_t> view_observation;
    for (size_t t = begin; t < end; ++t) {
      const Track& track = scene.tracks[t];
      views.clear();
      view_observation.clear();
      for (size_t k = 0; k < track.observations.size(); ++k) {
        if (keep != nullptr && !(*keep)[t][k]) continue;
        const TrackObservation& obs = track.observations[k];
        const Camera* camera = geometry.cameras[obs.image_index];
        if (camera == nullptr) continue;
        TriangulationView view;
        view.camera = camera;
        view.cam_from_world = geometry.cam_from_world[obs.image_index];
        view.pixel = scene.images[obs.image_index].keypoints[obs.point2D_idx];
        views.push_back(view);
        view_observation.push_back(static_cast<uint32_t>(k));
      }
      TrackResult& result = results[t];
      result.status = TriangulatePoint(views, options, &result.point);
      if (result.status != TriangulationStatus::kSuccess) continue;
      for (int i : result.point.inliers) result.observations.push_back(view_observation[i]);
    }
  });
  return results;
}

// Writes the successful results as points (Point3DIdOfTrack) and sets
// the point3D ids of the images' points2D. The model's images must be the
// registered scene images; `image_position[i]` is scene image i's position
// in model->images (-1 if absent).
TriangulationStats StoreResults(const Scene& scene, const std::vector<TrackResult>& results,
                                const std::vector<int>& image_position, Reconstruction* model) {
  TriangulationStats stats;
  for (Image& image : model->images) {
    for (Point2D& point : image.points2D) point.point3D_id = kInvalidPoint3DId;
  }
  model->points3D.clear();
  for (size_t t = 0; t < results.size(); ++t) {
    const TrackResult& result = results[t];
    if (result.status != TriangulationStatus::kTooFewObservations) ++stats.num_tracks;
    ++stats.num_rejected[static_cast<int>(result.status)];
    if (result.status != TriangulationStatus::kSuccess) continue;
    Point3D point;
    point.point3D_id = Point3DIdOfTrack(t);
    point.xyz = result.point.xyz;
    point.error = result.point.mean_reproj_error_px;
    for (uint32_t k : result.observations) {
      const TrackObservation& obs = scene.tracks[t].observations[k];
      Image& image = model->images[image_position[obs.image_index]];
      image.points2D[obs.point2D_idx].point3D_id = point.point3D_id;
      point.track.push_back({image.image_id, obs.point2D_idx});
    }
    stats.num_observations += point.track.size();
    model->points3D.push_back(std::move(point));
  }
  stats.num_rejected[static_cast<int>(TriangulationStatus::kSuccess)] = 0;
  stats.num_points = model->points3D.size();
  model->RebuildIndex();
  return stats;
}

// DLT (+ refinement) on the active views; while some view reprojects
// beyond max_reproj_error_px, the worst is dropped (options.robust, down to
// min_obs) and the point triangulated again.
TriangulationStatus TriangulateWithinError(const std::vector<TriangulationView>& views,
                                           const TriangulationOptions& options, size_t min_obs,
                                           std::vector<int>* active_indices, Eigen::Vector3d* xyz,
                                           double* mean_error_px) {
  std::vector<int>& active = *active_indices;
  Eigen::Vector3d& X = *xyz;
  std::vector<Eigen::Vector2d> all_normalized(views.size());
  for (size_t i = 0; i < views.size(); ++i) {
    all_normalized[i] = views[i].camera->ImageToCam(views[i].pixel);
  }
  const double max_sq_error = options.max_reproj_error_px * options.max_reproj_error_px;

  std::vector<Matrix3x4d> poses;
  std::vector<Eigen::Vector2d> normalized;
  std::vector<TriangulationView> active_views;
  while (true) {
    poses.clear();
    normalized.clear();
    active_views.clear();
    for (int i : active) {
      poses.push_back(views[i].cam_from_world);
      normalized.push_back(all_normalized[i]);
      active_views.push_back(views[i]);
    }
    if (!TriangulateDLT(poses, normalized, &X)) return TriangulationStatus::kDegenerate;
    if (options.num_refinement_iterations > 0) {
      RefinePoint(active_views, options.num_refinement_iterations, LossFunctionType::kTrivial, 1.0,
                  &X);
    }
    size_t worst = 0;
    double worst_error = -1.0, sum = 0.0;
    bool any_behind = false;
    for (size_t a = 0; a < active.size(); ++a) {
      const double s = SquaredError(views[active[a]], X);
      any_behind |= !std::isfinite(s);
      if (s > worst_error) {
        worst_error = s;
        worst = a;
      }
      sum += std::sqrt(s);
    }
    if (worst_error <= max_sq_error) {
      *mean_error_px = sum / active.size();
      return TriangulationStatus::kSuccess;
    }
    if (!options.robust || active.size() <= min_obs) {
      return any_behind ? TriangulationStatus::kNegativeDepth
                        : TriangulationStatus::kLargeReprojError;
    }
    active.erase(active.begin() + static_cast<long>(worst));
  }
}

}  // namespace

const char* TriangulationStatusName(TriangulationStatus status) {
  switch (status) {
    case TriangulationStatus::kSuccess:
      return "success";
    case TriangulationStatus::kTooFewObservations:
      return "too few observations";
    case TriangulationStatus::kDegenerate:
      return "degenerate";
    case TriangulationStatus::kNegativeDepth:
      return "negative depth";
    case TriangulationStatus::kSmallAngle:
      return "small triangulation angle";
    case TriangulationStatus::kLargeReprojError:
      return "large reprojection error";
  }
  return "unknown";
}

bool TriangulateDLT(const std::vector<Matrix3x4d>& cam_from_world,
                    const std::vector<Eigen::Vector2d>& normalized, Eigen::Vector3d* xyz) {
  const size_t n = cam_from_world.size();
  if (n < 2 || normalized.size() != n) return false;
  // Condition the system: world shifted to the mean camera centre and
  // scaled by the mean centre distance (ENU coordinates are hundreds of
  // metres, which would otherwise dominate the homogeneous coordinate).
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> centers(n);
  for (size_t i = 0; i < n; ++i) {
    centers[i] = -cam_from_world[i].leftCols<3>().transpose() * cam_from_world[i].col(3);
    origin += centers[i];
  }
  origin /= static_cast<double>(n);
  double scale = 0.0;
  for (const Eigen::Vector3d& c : centers) scale += (c - origin).norm();
  scale = scale > 0.0 ? scale / n : 1.0;

  // The null vector of A (2N x 4) from the 4 x 4 normal matrix A^T A.
  Eigen::Matrix4d AtA = Eigen::Matrix4d::Zero();
  for (size_t i = 0; i < n; ++i) {
    Matrix3x4d P;
    P.leftCols<3>() = cam_from_world[i].leftCols<3>();
    P.col(3) = (cam_from_world[i].col(3) + cam_from_world[i].leftCols<3>() * origin) / scale;
    const Eigen::RowVector4d row_x = normalized[i].x() * P.row(2) - P.row(0);
    const Eigen::RowVector4d row_y = normalized[i].y() * P.row(2) - P.row(1);
    AtA.noalias() += row_x.transpose() * row_x + row_y.transpose() * row_y;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eigen(AtA);
  const Eigen::Vector4d X = eigen.eigenvectors().col(0);
  if (std::abs(X(3)) <= 1e-12 * X.head<3>().norm()) return false;
  *xyz = X.head<3>() / X(3) * scale + origin;
  return xyz->allFinite();
}

double MaxTriangulationAngleDeg(const std::vector<Eigen::Vector3d>& centers,
                                const Eigen::Vector3d& xyz) {
  std::vector<Eigen::Vector3d> rays(centers.size());
  for (size_t i = 0; i < centers.size(); ++i) rays[i] = (xyz - centers[i]).normalized();
  // The widest pair has the smallest cosine; its angle via atan2 (acos is
  // ill-conditioned for the small angles that matter here).
  double min_cos = 2.0;
  size_t best_i = 0, best_j = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    for (size_t j = i + 1; j < rays.size(); ++j) {
      const double c = rays[i].dot(rays[j]);
      if (c < min_cos) {
        min_cos = c;
        best_i = i;
        best_j = j;
      }
    }
  }
  if (min_cos > 1.5) return 0.0;
  return std::atan2(rays[best_i].cross(rays[best_j]).norm(), min_cos) * 180.0 / M_PI;
}

double RefinePoint(const std::vector<TriangulationView>& views, int num_iterations,
                   LossFunctionType loss, double loss_scale_px, Eigen::Vector3d* xyz) {
  const std::unique_ptr<ceres::LossFunction> robust = MakeLossFunction(loss, loss_scale_px);
  Eigen::Vector3d X = *xyz;
  double cost = RobustCost(views, robust.get(), X);
  double lambda = 1e-4;
  for (int iteration = 0; iteration < num_iterations && std::isfinite(cost); ++iteration) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    for (const TriangulationView& view : views) {
      Eigen::Vector2d pixel;
      Eigen::Matrix<double, 2, 3> J;
      if (!ProjectToPixel(view, X, &pixel, &J)) return std::sqrt(cost / views.size());
      const Eigen::Vector2d r = pixel - view.pixel;
      double rho[3];
      EvaluateLoss(robust.get(), r.squaredNorm(), rho);
      const double w = rho[1];  // IRLS weight
      H += w * J.transpose() * J;
      g += w * J.transpose() * r;
    }
    bool improved = false;
    for (int attempt = 0; attempt < 5 && !improved; ++attempt) {
      Eigen::Matrix3d damped = H;
      damped.diagonal() *= 1.0 + lambda;
      const Eigen::Vector3d step = damped.ldlt().solve(-g);
      if (!step.allFinite()) break;
      const Eigen::Vector3d candidate = X + step;
      const double candidate_cost = RobustCost(views, robust.get(), candidate);
      if (candidate_cost < cost) {
        const bool converged = cost - candidate_cost < 1e-10 * cost;
        X = candidate;
        cost = candidate_cost;
        lambda = std::max(1e-8, lambda * 0.1);
        improved = true;
        if (converged) iteration = num_iterations;
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) break;
  }
  *xyz = X;
  double sum = 0.0;
  for (const TriangulationView& view : views) sum += std::sqrt(SquaredError(view, X));
  return views.empty() ? 0.0 : sum / views.size();
}

TriangulationStatus TriangulatePoint(const std::vector<TriangulationView>& views,
                                     const TriangulationOptions& options,
                                     TriangulatedPoint* point) {
  const size_t min_obs = static_cast<size_t>(std::max(2, options.min_num_observations));
  if (views.size() < min_obs) return TriangulationStatus::kTooFewObservations;
  std::vector<int> active(views.size());
  for (size_t i = 0; i < views.size(); ++i) active[i] = static_cast<int>(i);
  Eigen::Vector3d X;
  double mean_error = 0.0;
  const TriangulationStatus status =
      TriangulateWithinError(views, options, min_obs, &active, &X, &mean_error);
  if (status != TriangulationStatus::kSuccess) return status;

  std::vector<Eigen::Vector3d> centers;
  for (int i : active) {
    centers.push_back(-views[i].cam_from_world.leftCols<3>().transpose() *
                      views[i].cam_from_world.col(3));
  }
  const double angle = MaxTriangulationAngleDeg(centers, X);
  if (angle < options.min_tri_angle_deg) return TriangulationStatus::kSmallAngle;
  point->xyz = X;
  point->inliers = active;
  point->mean_reproj_error_px = mean_error;
  point->tri_angle_deg = angle;
  return TriangulationStatus::kSuccess;
}

std::vector<ImagePose> PosesFromModel(const Scene& scene, const Reconstruction& model) {
  std::vector<ImagePose> poses(scene.images.size());
  for (size_t i = 0; i < scene.images.size(); ++i) {
    const Image* image = model.FindImage(scene.images[i].image_id);
    if (image == nullptr) continue;
    poses[i].cam_from_world = image->CamFromWorld();
    poses[i].registered = true;
  }
  return poses;
}

Reconstruction TriangulateScene(const Scene& scene, const std::vector<ImagePose>& poses,
                                const ObservationMask* keep, const TriangulationOptions& options,
                                TriangulationStats* stats) {
  if (poses.size() != scene.images.size()) {
    throw Error("TriangulateScene: " + std::to_string(poses.size()) + " poses for " +
                std::to_string(scene.images.size()) + " images");
  }
  Reconstruction model;
  ImageGeometry geometry;
  geometry.cam_from_world = PoseMatrices(poses);
  geometry.cameras.assign(scene.images.size(), nullptr);
  std::vector<int> image_position(scene.images.size(), -1);
  std::vector<char> camera_used(scene.cameras.size(), 0);
  for (size_t i = 0; i < scene.images.size(); ++i) {
    if (!poses[i].registered) continue;
    const SceneImage& scene_image = scene.images[i];
    geometry.cameras[i] = &scene.CameraOf(scene_image);
    camera_used[scene_image.camera_index] = 1;
    image_position[i] = static_cast<int>(model.images.size());
    Image image;
    image.image_id = scene_image.image_id;
    image.camera_id = scene_image.camera_id;
    image.name = scene_image.name;
    image.cam_from_world = poses[i].cam_from_world;
    image.points2D.resize(scene_image.keypoints.size());
    for (size_t k = 0; k < scene_image.keypoints.size(); ++k) {
      image.points2D[k].xy = scene_image.keypoints[k];
    }
    model.images.push_back(std::move(image));
  }
  for (size_t c = 0; c < scene.cameras.size(); ++c) {
    if (camera_used[c]) model.cameras.push_back(scene.cameras[c]);
  }
  const std::vector<TrackResult> results = TriangulateTracks(scene, geometry, keep, options);
  const TriangulationStats local = StoreResults(scene, results, image_position, &model);
  if (stats != nullptr) *stats = local;
  return model;
}

TriangulationStats RetriangulateScene(const Scene& scene, const ObservationMask* keep,
                                      const TriangulationOptions& options, Reconstruction* model) {
  model->RebuildIndex();
  ImageGeometry geometry;
  geometry.cam_from_world = PoseMatrices(PosesFromModel(scene, *model));
  geometry.cameras.assign(scene.images.size(), nullptr);
  std::unordered_map<uint32_t, int> position_by_id;
  for (size_t p = 0; p < model->images.size(); ++p) {
    position_by_id[model->images[p].image_id] = static_cast<int>(p);
  }
  std::vector<int> image_position(scene.images.size(), -1);
  for (size_t i = 0; i < scene.images.size(); ++i) {
    const auto it = position_by_id.find(scene.images[i].image_id);
    if (it == position_by_id.end()) continue;
    const Image& image = model->images[it->second];
    if (image.points2D.size() != scene.images[i].keypoints.size()) {
      throw Error("re-triangulation: image '" + image.name + "' has " +
                  std::to_string(image.points2D.size()) + " points2D in the model but " +
                  std::to_string(scene.images[i].keypoints.size()) + " keypoints in the scene");
    }
    geometry.cameras[i] = model->FindCamera(image.camera_id);
    if (geometry.cameras[i] == nullptr) {
      throw Error("re-triangulation: camera " + std::to_string(image.camera_id) + " of image '" +
                  image.name + "' is not in the model");
    }
    image_position[i] = it->second;
  }
  const std::vector<TrackResult> results = TriangulateTracks(scene, geometry, keep, options);
  return StoreResults(scene, results, image_position, model);
}

void TriangulationOptions::Check() const {
  CheckOption(IsFiniteAtLeast(min_tri_angle_deg, 0), min_tri_angle_deg, "min_tri_angle_deg",
              ">= 0");
  CheckOption(IsFiniteAbove(max_reproj_error_px, 0), max_reproj_error_px, "max_reproj_error_px",
              "> 0");
  CheckOption(min_num_observations >= 2, min_num_observations, "min_num_observations", ">= 2");
  CheckOption(num_refinement_iterations >= 0, num_refinement_iterations,
              "num_refinement_iterations", ">= 0");
}

}  // namespace deepaat
