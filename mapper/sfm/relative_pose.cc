#include "mapper/sfm/relative_pose.h"

#include <ceres/ceres.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <iterator>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <unordered_map>

#include "colmap_ext/geometry/pose.h"
#include "colmap_ext/util/option_check.h"
#include "colmap_ext/util/threading.h"

namespace deepaat {
namespace {

// Keypoint of `image` seen in `track`.
Eigen::Vector2d Keypoint(const Scene& scene, uint32_t track, uint32_t image) {
  for (const TrackObservation& obs : scene.tracks[track].observations) {
    if (obs.image_index == image) return scene.images[image].keypoints[obs.point2D_idx];
  }
  return Eigen::Vector2d::Zero();
}

using Points = std::vector<Eigen::Vector2d>;

// OpenCV's view (N x 2, no copy) of normalised points.
cv::Mat CvPoints(const Points& points) {
  if (points.empty()) return cv::Mat();
  return cv::Mat(static_cast<int>(points.size()), 2, CV_64F,
                 const_cast<double*>(points.front().data()));
}

// Relative pose of a pair (x2 = R x1 + t, |t| = 1) and its inlier count.
struct PairPose {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  int num_inliers = 0;
};

// Pose from a homography of normalised points (K = I): of the
// decompositions that keep the inliers (mask) in front of both cameras, the
// one whose plane normal is closest to the first camera's optical axis
// (ground below a near-nadir camera).
bool PoseFromHomography(const cv::Mat& H, const Points& points1, const Points& points2,
                        const cv::Mat& mask, PairPose* pose) {
  pose->num_inliers = cv::countNonZero(mask);
  std::vector<cv::Mat> rotations, translations, normals;
  cv::decomposeHomographyMat(H, cv::Mat::eye(3, 3, CV_64F), rotations, translations, normals);
  std::vector<cv::Point2f> inliers1, inliers2;  // OpenCV's filter takes float points only
  for (int k = 0; k < mask.rows; ++k) {
    if (mask.at<uchar>(k)) {
      inliers1.emplace_back(float(points1[k].x()), float(points1[k].y()));
      inliers2.emplace_back(float(points2[k].x()), float(points2[k].y()));
    }
  }
  std::vector<int> visible;
  cv::filterHomographyDecompByVisibleRefpoints(rotations, normals, inliers1, inliers2, visible);
  double best = -1.0;
  for (const int s : visible) {
    const double facing = std::abs(normals[s].at<double>(2));
    const double length = cv::norm(translations[s]);
    if (facing > best && length > 0) {  // no baseline: no direction to keep
      best = facing;
      cv::cv2eigen(rotations[s], pose->R);
      cv::cv2eigen(cv::Mat(translations[s] / length), pose->t);
    }
  }
  return best >= 0.0;
}

// Homography by RANSAC, then its pose.
bool EstimatePlanarPose(const Points& points1, const Points& points2, double threshold,
                        int max_iterations, PairPose* pose) {
  cv::Mat mask;
  const cv::Mat H = cv::findHomography(CvPoints(points1), CvPoints(points2), cv::RANSAC, threshold,
                                       mask, max_iterations, 0.999);
  return !H.empty() && PoseFromHomography(H, points1, points2, mask, pose);
}

// Pose from the matcher's pixel homography, carried to normalised points
// (exact for the distortion-free prior cameras a database starts with).
bool StoredPlanarPose(const Eigen::Matrix3d& H_pixels, const Camera& camera1, const Camera& camera2,
                      const Points& points1, const Points& points2, double threshold,
                      PairPose* pose) {
  const Eigen::Matrix3d H =
      camera2.CalibrationMatrix().inverse() * H_pixels * camera1.CalibrationMatrix();
  cv::Mat mask(static_cast<int>(points1.size()), 1, CV_8U);
  for (size_t k = 0; k < points1.size(); ++k) {
    const Eigen::Vector2d mapped = (H * points1[k].homogeneous()).hnormalized();
    mask.at<uchar>(static_cast<int>(k)) = (mapped - points2[k]).norm() <= threshold;
  }
  cv::Mat H_cv;
  cv::eigen2cv(H, H_cv);
  return PoseFromHomography(H_cv, points1, points2, mask, pose);
}

// Correspondences with a Sampson distance to E below threshold (normalised
// image units): those the cheirality check counts.
std::vector<char> SampsonInlierMask(const Eigen::Matrix3d& E, const Points& points1,
                                    const Points& points2, double threshold) {
  std::vector<char> mask(points1.size());
  for (size_t k = 0; k < points1.size(); ++k) {
    double numerator, denominator;
    SampsonTerms<double>(E, points1[k].homogeneous(), points2[k].homogeneous(), &numerator,
                         &denominator);
    mask[k] = denominator > 0 && numerator * numerator <= threshold * threshold * denominator;
  }
  return mask;
}

// A stored matrix is used unless it is zero (nothing stored), not finite
// or, for H, singular (a damaged row): those pairs are estimated afresh.
bool UsableEssentialMatrix(const Eigen::Matrix3d& E) { return !E.isZero() && E.allFinite(); }

bool UsableHomography(const Eigen::Matrix3d& H) {
  if (H.isZero() || !H.allFinite()) return false;
  const Eigen::Vector3d sigma = Eigen::JacobiSVD<Eigen::Matrix3d>(H).singularValues();
  return sigma(2) > 1e-12 * sigma(0);
}

// Pose from the matcher's essential matrix: cheirality on the
// correspondences it explains; false if none does.
bool StoredEssentialPose(const Eigen::Matrix3d& E, const Points& points1, const Points& points2,
                         double threshold, PairPose* pose) {
  const std::vector<char> mask = SampsonInlierMask(E, points1, points2, threshold);
  pose->num_inliers = PoseFromEssentialMatrix(E, points1, points2, mask, &pose->R, &pose->t);
  return pose->num_inliers > 0;
}

// Essential matrix by RANSAC, or the homography's pose where it explains at
// least min_planar_inlier_ratio of the essential matrix's inliers (flat
// ground: the essential matrix is ambiguous there).
bool RansacPose(const Points& points1, const Points& points2, double threshold,
                const RelativePoseOptions& options, PairPose* pose) {
  cv::Mat mask;
  const cv::Mat E_cv = cv::findEssentialMat(CvPoints(points1), CvPoints(points2), 1.0,
                                            cv::Point2d(0, 0), cv::RANSAC, 0.999, threshold, mask);
  if (E_cv.rows != 3 || E_cv.cols != 3) return false;  // several solutions or none
  Eigen::Matrix3d E;
  cv::cv2eigen(E_cv, E);
  const std::vector<char> inliers(mask.data, mask.data + mask.total());
  pose->num_inliers = PoseFromEssentialMatrix(E, points1, points2, inliers, &pose->R, &pose->t);
  PairPose planar;
  if (pose->num_inliers >= options.min_pair_inliers &&
      EstimatePlanarPose(points1, points2, threshold, options.homography_ransac_iterations,
                         &planar) &&
      planar.num_inliers >= options.min_planar_inlier_ratio * pose->num_inliers) {
    pose->R = planar.R;
    pose->t = planar.t;
  }
  return true;
}

// The normalised points (through camera1 / camera2) of the tracks two
// images share.
void PairCorrespondences(const Scene& scene, const std::vector<std::vector<uint32_t>>& image_tracks,
                         uint32_t image1, uint32_t image2, const Camera& camera1,
                         const Camera& camera2, Points* points1, Points* points2) {
  PairKeypoints(scene, image_tracks, image1, image2, points1, points2);
  for (Eigen::Vector2d& point : *points1) point = camera1.ImageToCam(point);
  for (Eigen::Vector2d& point : *points2) point = camera2.ImageToCam(point);
}

// Sampson distance of one correspondence to E = [t]x R, scaled to pixels.
struct SampsonCost {
  SampsonCost(const Eigen::Vector2d& x1, const Eigen::Vector2d& x2, double focal)
      : x1_(x1.homogeneous()), x2_(x2.homogeneous()), focal_(focal) {}

  template <typename T>
  bool operator()(const T* quaternion, const T* translation, T* residual) const {
    residual[0] =
        SampsonDistancePx<T>(quaternion, translation, x1_.cast<T>(), x2_.cast<T>(), focal_);
    return true;
  }

 private:
  Eigen::Vector3d x1_, x2_;
  double focal_;
};

// RefitRelativePose on the pair's normalised correspondences.
bool RefitPoseToPoints(const Points& points1, const Points& points2, double focal,
                       const RelativePoseOptions& options, RelativePose* pose) {
  Eigen::Quaterniond q(pose->R_ij);
  Eigen::Vector3d t = pose->t_ij.normalized();
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  ceres::EigenQuaternionManifold quaternion_manifold;
  ceres::SphereManifold<3> sphere_manifold;
  problem.AddParameterBlock(q.coeffs().data(), 4, &quaternion_manifold);
  problem.AddParameterBlock(t.data(), 3, &sphere_manifold);
  for (size_t k = 0; k < points1.size(); ++k) {
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<SampsonCost, 1, 4, 3>(
                                 new SampsonCost(points1[k], points2[k], focal)),
                             new ceres::CauchyLoss(options.ransac_threshold_px), q.coeffs().data(),
                             t.data());
  }
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_QR;
  solver.max_num_iterations = 50;
  solver.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  if (!summary.IsSolutionUsable() || !q.coeffs().allFinite() || !t.allFinite()) return false;
  // The sign of t the points' depths choose (a Sampson fit cannot tell).
  const Eigen::Matrix3d E = EssentialMatrixFromPose(q.normalized().toRotationMatrix(), t);
  const std::vector<char> mask =
      SampsonInlierMask(E, points1, points2, options.ransac_threshold_px / focal);
  Eigen::Matrix3d cheiral_R;
  Eigen::Vector3d cheiral_t;
  const int num_inliers =
      PoseFromEssentialMatrix(E, points1, points2, mask, &cheiral_R, &cheiral_t);
  if (num_inliers < options.min_pair_inliers) return false;
  pose->R_ij = cheiral_R;
  pose->t_ij = cheiral_t;
  pose->num_inliers = num_inliers;
  return true;
}

bool EstimateRelativePose(const Scene& scene,
                          const std::vector<std::vector<uint32_t>>& image_tracks, uint32_t image1,
                          uint32_t image2, const ImagePair& pair,
                          const RelativePoseOptions& options, RelativePose* pose) {
  const Camera& camera1 = scene.CameraOf(scene.images[image1]);
  const Camera& camera2 = scene.CameraOf(scene.images[image2]);
  Points points1, points2;
  PairCorrespondences(scene, image_tracks, image1, image2, camera1, camera2, &points1, &points2);
  if (points1.size() < size_t(options.min_pair_inliers)) return false;
  const double focal = 0.5 * (camera1.MeanFocalLength() + camera2.MeanFocalLength());
  const double threshold = options.ransac_threshold_px / focal;
  // The matcher already ran RANSAC on this pair and decided whether it is
  // planar; its stored geometry saves repeating RANSAC here.
  const bool forward = pair.image_index1 == image1;
  const bool planar =
      pair.config == TwoViewConfig::kPlanar || pair.config == TwoViewConfig::kPlanarOrPanoramic;
  const bool use_H = options.use_stored_geometry && planar && UsableHomography(pair.H);
  const bool use_E = options.use_stored_geometry && pair.config == TwoViewConfig::kCalibrated &&
                     UsableEssentialMatrix(pair.E);
  PairPose estimate;
  bool ok = false;
  try {
    if (use_H) {
      const Eigen::Matrix3d H = forward ? pair.H : Eigen::Matrix3d(pair.H.inverse());
      ok = StoredPlanarPose(H, camera1, camera2, points1, points2, threshold, &estimate);
    } else if (use_E) {
      const Eigen::Matrix3d E = forward ? pair.E : Eigen::Matrix3d(pair.E.transpose());
      ok = StoredEssentialPose(E, points1, points2, threshold, &estimate);
    } else {
      ok = RansacPose(points1, points2, threshold, options, &estimate);
    }
  } catch (const cv::Exception&) {
    return false;  // degenerate geometry OpenCV rejects: the pair is skipped
  }
  if (!ok || estimate.num_inliers < options.min_pair_inliers) return false;
  pose->R_ij = estimate.R;
  pose->t_ij = estimate.t.normalized();
  pose->num_inliers = estimate.num_inliers;
  // A stored geometry through cameras recalibrated since only starts the fit.
  const bool stored = use_H || use_E;
  if (stored &&
      (scene.Recalibrated(scene.images[image1]) || scene.Recalibrated(scene.images[image2]))) {
    return RefitPoseToPoints(points1, points2, focal, options, pose);
  }
  return true;
}

// A cluster pair: cluster-local indices i < j and the scene's pair.
struct SelectedPair {
  uint32_t i = 0, j = 0;
  const ImagePair* pair = nullptr;
};

// Pairs of the cluster: for each image its strongest verified pairs.
std::vector<SelectedPair> SelectPairs(const Scene& scene, const std::vector<uint32_t>& cluster,
                                      int max_pairs_per_image) {
  std::unordered_map<uint32_t, uint32_t> local;
  for (size_t k = 0; k < cluster.size(); ++k) local[cluster[k]] = uint32_t(k);
  // Per image: (weight, index into scene.image_pairs).
  std::vector<std::vector<std::pair<uint32_t, size_t>>> by_image(cluster.size());
  for (size_t p = 0; p < scene.image_pairs.size(); ++p) {
    const ImagePair& pair = scene.image_pairs[p];
    const auto a = local.find(pair.image_index1), b = local.find(pair.image_index2);
    if (a == local.end() || b == local.end()) continue;
    by_image[a->second].push_back({pair.num_inliers, p});
    by_image[b->second].push_back({pair.num_inliers, p});
  }
  std::vector<size_t> chosen;
  for (auto& list : by_image) {
    std::sort(list.rbegin(), list.rend());
    for (size_t n = 0; n < list.size() && n < size_t(max_pairs_per_image); ++n) {
      chosen.push_back(list[n].second);
    }
  }
  std::sort(chosen.begin(), chosen.end());
  chosen.erase(std::unique(chosen.begin(), chosen.end()), chosen.end());
  std::vector<SelectedPair> pairs;
  for (size_t p : chosen) {
    const ImagePair& pair = scene.image_pairs[p];
    const uint32_t a = local.at(pair.image_index1), b = local.at(pair.image_index2);
    pairs.push_back({std::min(a, b), std::max(a, b), &pair});
  }
  std::sort(pairs.begin(), pairs.end(), [](const SelectedPair& x, const SelectedPair& y) {
    return std::make_pair(x.i, x.j) < std::make_pair(y.i, y.j);
  });
  return pairs;
}

}  // namespace

int PoseFromEssentialMatrix(const Eigen::Matrix3d& E, const std::vector<Eigen::Vector2d>& points1,
                            const std::vector<Eigen::Vector2d>& points2,
                            const std::vector<char>& mask, Eigen::Matrix3d* R, Eigen::Vector3d* t,
                            double max_depth) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(E, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d U = svd.matrixU(), V = svd.matrixV();
  if (U.determinant() < 0) U = -U;
  if (V.determinant() < 0) V = -V;
  Eigen::Matrix3d W;
  W << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  const Eigen::Matrix3d rotations[2] = {U * W * V.transpose(), U * W.transpose() * V.transpose()};
  const Eigen::Vector3d direction = U.col(2);
  int best = 0;
  for (const Eigen::Matrix3d& rotation : rotations) {
    for (const double sign : {1.0, -1.0}) {
      const Eigen::Vector3d translation = sign * direction;
      int in_front = 0;
      for (size_t k = 0; k < points1.size(); ++k) {
        if (!mask[k]) continue;
        // Depths (z) along both rays: least squares of l1 R x1 + t = l2 x2.
        const Eigen::Vector3d a = rotation * points1[k].homogeneous();
        const Eigen::Vector3d b = points2[k].homogeneous();
        const double aa = a.dot(a), bb = b.dot(b), ab = a.dot(b);
        const double at = a.dot(translation), bt = b.dot(translation);
        const double det = aa * bb - ab * ab;
        if (det <= 1e-12 * aa * bb) continue;  // parallel rays: at infinity
        const double depth1 = (ab * bt - bb * at) / det;
        const double depth2 = (aa * bt - ab * at) / det;
        in_front += depth1 > 0 && depth2 > 0 && depth1 < max_depth && depth2 < max_depth;
      }
      if (in_front > best) {
        best = in_front;
        *R = rotation;
        *t = translation;
      }
    }
  }
  return best;
}

bool RefitRelativePose(const Scene& scene, const std::vector<std::vector<uint32_t>>& image_tracks,
                       uint32_t image1, uint32_t image2, const Camera& camera1,
                       const Camera& camera2, const RelativePoseOptions& options,
                       RelativePose* pose) {
  Points points1, points2;
  PairCorrespondences(scene, image_tracks, image1, image2, camera1, camera2, &points1, &points2);
  if (points1.size() < size_t(options.min_pair_inliers)) return false;
  const double focal = 0.5 * (camera1.MeanFocalLength() + camera2.MeanFocalLength());
  return RefitPoseToPoints(points1, points2, focal, options, pose);
}

void PairKeypoints(const Scene& scene, const std::vector<std::vector<uint32_t>>& image_tracks,
                   uint32_t image1, uint32_t image2, std::vector<Eigen::Vector2d>* pixels1,
                   std::vector<Eigen::Vector2d>* pixels2) {
  const auto& tracks1 = image_tracks[image1];
  const auto& tracks2 = image_tracks[image2];
  std::vector<uint32_t> common;
  std::set_intersection(tracks1.begin(), tracks1.end(), tracks2.begin(), tracks2.end(),
                        std::back_inserter(common));
  pixels1->clear();
  pixels2->clear();
  for (uint32_t track : common) {
    pixels1->push_back(Keypoint(scene, track, image1));
    pixels2->push_back(Keypoint(scene, track, image2));
  }
}

std::vector<std::vector<uint32_t>> BuildImageTrackIndex(const Scene& scene) {
  std::vector<std::vector<uint32_t>> index(scene.images.size());
  for (size_t t = 0; t < scene.tracks.size(); ++t) {
    for (const TrackObservation& obs : scene.tracks[t].observations) {
      index[obs.image_index].push_back(uint32_t(t));
    }
  }
  return index;  // sorted: tracks are visited in order
}

std::vector<RelativePose> EstimateClusterRelativePoses(
    const Scene& scene, const std::vector<std::vector<uint32_t>>& image_tracks,
    const std::vector<uint32_t>& cluster, const RelativePoseOptions& options) {
  const auto pairs = SelectPairs(scene, cluster, options.max_pairs_per_image);
  std::vector<RelativePose> estimated(pairs.size());
  std::vector<char> ok(pairs.size(), 0);
  ParallelForEach(pairs.size(), options.num_threads, [&](size_t p) {
    estimated[p].i = pairs[p].i;
    estimated[p].j = pairs[p].j;
    ok[p] = EstimateRelativePose(scene, image_tracks, cluster[pairs[p].i], cluster[pairs[p].j],
                                 *pairs[p].pair, options, &estimated[p]);
  });
  std::vector<RelativePose> edges;
  for (size_t p = 0; p < pairs.size(); ++p) {
    if (ok[p]) edges.push_back(estimated[p]);
  }
  return edges;
}

void RelativePoseOptions::Check() const {
  CheckOption(max_pairs_per_image >= 1, max_pairs_per_image, "max_pairs_per_image", ">= 1");
  CheckOption(min_pair_inliers >= 5, min_pair_inliers, "min_pair_inliers", ">= 5");
  CheckOption(IsFiniteAbove(ransac_threshold_px, 0), ransac_threshold_px, "ransac_threshold_px",
              "> 0");
  CheckOption(IsFiniteAtLeast(min_planar_inlier_ratio, 0), min_planar_inlier_ratio,
              "min_planar_inlier_ratio", ">= 0");
  CheckOption(homography_ransac_iterations >= 1, homography_ransac_iterations,
              "homography_ransac_iterations", ">= 1");
}

}  // namespace deepaat
