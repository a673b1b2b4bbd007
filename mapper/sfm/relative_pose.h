#pragma once
// Two-view pose estimators: the relative rotation and translation
// direction of a cluster's verified pairs, from the matcher's essential
// matrix in the database, or one by RANSAC on the pair's track
// correspondences (cheirality as recoverPose), or the homography's
// decomposition for planar pairs.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "colmap_ext/geometry/pose.h"
#include "mapper/scene/scene.h"

namespace deepaat {

struct RelativePoseOptions {
  int max_pairs_per_image = 5;  // strongest pairs per image used
  int min_pair_inliers = 30;    // essential-matrix inliers
  double ransac_threshold_px = 2.0;
  // A pair whose homography explains at least this fraction of the
  // essential matrix's inliers is planar (flat ground seen from above): its
  // essential matrix is ambiguous there, so the pose comes from the
  // homography's decomposition, picking the plane facing the camera.
  double min_planar_inlier_ratio = 0.8;
  // RANSAC iterations of that homography. A planar pair's matches are
  // mostly homography inliers, found in a few dozen samples; a pair with
  // relief would otherwise run RANSAC's full default budget for nothing.
  int homography_ransac_iterations = 200;
  // Take the matcher's essential matrix and planar verdict from the
  // database (two_view_geometries) instead of re-estimating them by RANSAC
  // where it stored a calibrated or planar geometry.
  bool use_stored_geometry = true;
  int num_threads = -1;  // pairs estimated in parallel

  // Throws InvalidOptionError (colmap_ext/util/option_check.h) naming the
  // first field with a bad value.
  void Check() const;
};

// Per-image index of the tracks an image sees (track index, sorted), built
// once per scene and shared by all clusters.
std::vector<std::vector<uint32_t>> BuildImageTrackIndex(const Scene& scene);

// The keypoints (pixels) of the tracks two scene images share, in track order.
void PairKeypoints(const Scene& scene, const std::vector<std::vector<uint32_t>>& image_tracks,
                   uint32_t image1, uint32_t image2, std::vector<Eigen::Vector2d>* pixels1,
                   std::vector<Eigen::Vector2d>* pixels2);

// The Sampson distance of x2^T E x1 = 0 (homogeneous normalised points) as
// numerator / sqrt(denominator): x2^T E x1 and the squared norm of its
// gradient in the two image points. Usable with ceres::Jet.
template <typename T>
void SampsonTerms(const Eigen::Matrix<T, 3, 3>& E, const Eigen::Matrix<T, 3, 1>& x1,
                  const Eigen::Matrix<T, 3, 1>& x2, T* numerator, T* denominator) {
  const Eigen::Matrix<T, 3, 1> Ex1 = E * x1, Etx2 = E.transpose() * x2;
  *numerator = x2.dot(Ex1);
  *denominator = Ex1.template head<2>().squaredNorm() + Etx2.template head<2>().squaredNorm();
}

// The Sampson distance in pixels (focal x normalised units) of x1 <-> x2 to
// E = [t]x R(q); `quaternion` holds an Eigen quaternion's coefficients.
template <typename T>
T SampsonDistancePx(const T* quaternion, const T* translation, const Eigen::Matrix<T, 3, 1>& x1,
                    const Eigen::Matrix<T, 3, 1>& x2, double focal) {
  const Eigen::Map<const Eigen::Quaternion<T>> q(quaternion);
  const Eigen::Map<const Eigen::Matrix<T, 3, 1>> t(translation);
  const Eigen::Matrix<T, 3, 3> E = CrossProductMatrix(t) * q.toRotationMatrix();
  T numerator, denominator;
  SampsonTerms<T>(E, x1, x2, &numerator, &denominator);
  using std::sqrt;
  return T(focal) * numerator / sqrt(denominator + T(1e-30));
}

// Relative pose of two images of a cluster from their common tracks.
struct RelativePose {
  uint32_t i = 0, j = 0;                               // cluster-local image indices
  Eigen::Matrix3d R_ij = Eigen::Matrix3d::Identity();  // R_j = R_ij R_i
  Eigen::Vector3d t_ij = Eigen::Vector3d::Zero();      // unit; c_i in camera j coordinates
  int num_inliers = 0;
};

// The cluster's strongest pairs (max_pairs_per_image per image) whose
// essential matrix has enough inliers, estimated in parallel.
std::vector<RelativePose> EstimateClusterRelativePoses(
    const Scene& scene, const std::vector<std::vector<uint32_t>>& image_tracks,
    const std::vector<uint32_t>& cluster, const RelativePoseOptions& options);

// `pose` of scene images image1 -> image2 refitted to their track
// correspondences through camera1 / camera2: the Sampson distance under a
// Cauchy loss of ransac_threshold_px, started from `pose`, t's sign by
// cheirality. For a pair whose matcher geometry came through other
// intrinsics than the BA's (the database's prior focal length, no
// distortion): no RANSAC, the matcher's start and the tracks' matches
// suffice. False (pose untouched) when fewer than min_pair_inliers fit.
bool RefitRelativePose(const Scene& scene, const std::vector<std::vector<uint32_t>>& image_tracks,
                       uint32_t image1, uint32_t image2, const Camera& camera1,
                       const Camera& camera2, const RelativePoseOptions& options,
                       RelativePose* pose);

// Relative pose (x2 ~ R x1 + t, |t| = 1, normalised image points) from an
// essential matrix, as COLMAP's PoseFromEssentialMatrix and OpenCV's
// recoverPose: of E's four decompositions, the one that puts most of the
// correspondences flagged in `mask` in front of both cameras, nearer than
// max_depth baselines (recoverPose's distance threshold). Returns that
// count; 0 leaves R and t unset. Closed-form depths instead of
// recoverPose's SVD triangulation: odm_test_data's pair poses (stored
// essential matrices) took 0.27 s with it, 0.02-0.03 s with these, with
// the same mapper result.
int PoseFromEssentialMatrix(const Eigen::Matrix3d& E, const std::vector<Eigen::Vector2d>& points1,
                            const std::vector<Eigen::Vector2d>& points2,
                            const std::vector<char>& mask, Eigen::Matrix3d* R, Eigen::Vector3d* t,
                            double max_depth = 50.0);

}  // namespace deepaat
