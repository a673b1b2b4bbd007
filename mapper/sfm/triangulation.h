#pragma once
// Multi-view triangulation from known poses, and the Scene -> Reconstruction
// step of the mapper (every track triangulated from per-image poses).
//
// Point ids: a model made by TriangulateScene() names each point after its
// track (Point3DIdOfTrack, mapper/scene/ids.h).
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "colmap_ext/camera_models.h"
#include "colmap_ext/geometry/rigid3.h"
#include "mapper/scene/ids.h"
#include "mapper/scene/reconstruction.h"
#include "mapper/scene/scene.h"
#include "mapper/sfm/loss_function.h"

namespace deepaat {

using Matrix3x4d = Eigen::Matrix<double, 3, 4>;

struct TriangulationOptions {
  // A point needs two rays at least this far apart (max over pairs).
  double min_tri_angle_deg = 1.5;
  // Every kept observation must reproject within this many pixels.
  double max_reproj_error_px = 4.0;
  // If an observation exceeds max_reproj_error_px: drop the worst one and
  // re-triangulate (repeatedly, down to min_num_observations). Off: the
  // point is rejected instead.
  bool robust = true;
  int min_num_observations = 2;
  // Gauss-Newton iterations minimising the pixel reprojection error after
  // the DLT (0 = DLT only). Cameras are fixed, so this is per point.
  int num_refinement_iterations = 3;
  // Threads for TriangulateScene / RetriangulateModel (<= 0: all cores).
  int num_threads = -1;

  // Throws InvalidOptionError (colmap_ext/util/option_check.h) naming the
  // first field with a bad value.
  void Check() const;
};

// One observation of a point: its camera, pose and keypoint.
struct TriangulationView {
  const Camera* camera = nullptr;
  Matrix3x4d cam_from_world = Matrix3x4d::Identity();  // [R | t], X_c = R X_w + t
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
};

enum class TriangulationStatus {
  kSuccess,
  kTooFewObservations,
  kDegenerate,  // DLT failed or the point is at infinity
  kNegativeDepth,
  kSmallAngle,
  kLargeReprojError,
};
const char* TriangulationStatusName(TriangulationStatus status);

struct TriangulatedPoint {
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  std::vector<int> inliers;           // indices into the views that were kept
  double mean_reproj_error_px = 0.0;  // over the inliers
  double tri_angle_deg = 0.0;         // max over pairs of inliers
};

// Linear multi-view DLT in normalised coordinates (x/z, y/z): the 2N x 4
// system's smallest right singular vector. False if the solution is at
// infinity. No checks.
bool TriangulateDLT(const std::vector<Matrix3x4d>& cam_from_world,
                    const std::vector<Eigen::Vector2d>& normalized, Eigen::Vector3d* xyz);

// Largest angle (degrees) between the rays from the given camera centres
// to the point.
double MaxTriangulationAngleDeg(const std::vector<Eigen::Vector3d>& centers,
                                const Eigen::Vector3d& xyz);

// DLT + optional refinement + checks (positive depth in every kept view,
// angle, reprojection error in pixels) with the optional robust retry.
TriangulationStatus TriangulatePoint(const std::vector<TriangulationView>& views,
                                     const TriangulationOptions& options, TriangulatedPoint* point);

// Levenberg-damped Gauss-Newton on one point's pixel reprojection error,
// cameras fixed, with IRLS weights for the robust loss. Keeps *xyz if no
// step improves the cost. Returns the final mean reprojection error (px).
double RefinePoint(const std::vector<TriangulationView>& views, int num_iterations,
                   LossFunctionType loss, double loss_scale_px, Eigen::Vector3d* xyz);

// Pose of one scene image, if it has one.
struct ImagePose {
  Rigid3d cam_from_world;
  bool registered = false;
};

// Per track, per observation (same layout as Scene::tracks[t].observations):
// nonzero = use the observation (e.g. the network's inlier decision).
using ObservationMask = std::vector<std::vector<uint8_t>>;

struct TriangulationStats {
  size_t num_tracks = 0;                        // tracks with >= 2 usable observations
  size_t num_points = 0;                        // points written
  size_t num_observations = 0;                  // observations in the points' tracks
  size_t num_rejected[6] = {0, 0, 0, 0, 0, 0};  // by TriangulationStatus
};

// Triangulates every track of `scene` from `poses` (indexed like
// scene.images; unregistered images are ignored), using only the
// observations `keep` marks (nullptr: all). Returns a Reconstruction with
// the scene's cameras, every registered image with ALL its keypoints as
// points2D (point3D_id set where the observation is in a point's track),
// and the points (id Point3DIdOfTrack, error = mean reprojection error).
Reconstruction TriangulateScene(const Scene& scene, const std::vector<ImagePose>& poses,
                                const ObservationMask* keep, const TriangulationOptions& options,
                                TriangulationStats* stats = nullptr);

// Re-triangulates the tracks of `scene` (masked by `keep`) with the
// model's current poses and cameras: existing points are replaced by the
// new triangulation (which may regain dropped observations), failed
// tracks are removed, new points added. Images not in the model are ignored.
TriangulationStats RetriangulateScene(const Scene& scene, const ObservationMask* keep,
                                      const TriangulationOptions& options, Reconstruction* model);

// Poses of the registered model images, indexed like scene.images
// (matched by image_id).
std::vector<ImagePose> PosesFromModel(const Scene& scene, const Reconstruction& model);

}  // namespace deepaat
