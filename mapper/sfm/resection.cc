#include "mapper/sfm/resection.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "colmap_ext/util/option_check.h"

namespace deepaat {

Resection ResectCamera(const Camera& camera, const std::vector<Eigen::Vector2d>& pixels,
                       const std::vector<Eigen::Vector3d>& points,
                       const ResectionOptions& options) {
  Resection result;
  result.num_correspondences = points.size();
  if (points.size() < 4 || pixels.size() != points.size()) return result;
  // Normalised image coordinates (distortion removed) and points around
  // their centroid, so that the solver sees numbers of order one.
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& x : points) origin += x;
  origin /= static_cast<double>(points.size());
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  object.reserve(points.size());
  image.reserve(points.size());
  for (size_t k = 0; k < points.size(); ++k) {
    const Eigen::Vector3d x = points[k] - origin;
    const Eigen::Vector2d n = camera.ImageToCam(pixels[k]);
    object.emplace_back(x.x(), x.y(), x.z());
    image.emplace_back(n.x(), n.y());
  }
  double focal = 0.0;
  for (int idx : camera.FocalLengthIdxs()) focal += camera.params[idx];
  focal /= std::max<size_t>(1, camera.FocalLengthIdxs().size());
  const cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  cv::Mat rvec, tvec;
  std::vector<int> inliers;
  const bool found = cv::solvePnPRansac(object, image, K, cv::noArray(), rvec, tvec, false,
                                        options.max_num_trials, options.max_error_px / focal,
                                        options.confidence, inliers, cv::SOLVEPNP_AP3P);
  if (!found || static_cast<int>(inliers.size()) < std::max(4, options.min_num_inliers)) {
    result.num_inliers = inliers.size();
    return result;
  }
  std::vector<cv::Point3d> object_inliers;
  std::vector<cv::Point2d> image_inliers;
  for (int k : inliers) {
    object_inliers.push_back(object[k]);
    image_inliers.push_back(image[k]);
  }
  cv::solvePnPRefineLM(object_inliers, image_inliers, K, cv::noArray(), rvec, tvec);
  cv::Mat R_cv;
  cv::Rodrigues(rvec, R_cv);
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  cv::cv2eigen(R_cv, R);
  cv::cv2eigen(tvec, t);
  result.cam_from_world = Rigid3d(R, t - R * origin);  // back from the centroid frame
  result.num_inliers = inliers.size();
  result.success = true;
  return result;
}

Resection ResectSceneImage(const Scene& scene,
                           const std::vector<std::vector<uint32_t>>& image_tracks,
                           const Reconstruction& model, uint32_t image_index,
                           const ResectionOptions& options) {
  std::vector<Eigen::Vector2d> pixels;
  std::vector<Eigen::Vector3d> points;
  const SceneImage& image = scene.images[image_index];
  for (uint32_t t : image_tracks[image_index]) {
    const Point3D* point = model.FindPoint3D(Point3DIdOfTrack(t));
    if (point == nullptr) continue;
    const std::vector<TrackObservation>& observations = scene.tracks[t].observations;
    const auto it = std::lower_bound(
        observations.begin(), observations.end(), image_index,
        [](const TrackObservation& obs, uint32_t index) { return obs.image_index < index; });
    if (it == observations.end() || it->image_index != image_index) continue;
    pixels.push_back(image.keypoints[it->point2D_idx]);
    points.push_back(point->xyz);
  }
  // The model's camera: the adjustment refined the database's prior one.
  const Camera* camera = model.FindCamera(image.camera_id);
  const size_t cap = options.max_num_correspondences;
  if (options.max_num_correspondences > 0 && points.size() > cap) {
    for (size_t k = 0; k < cap; ++k) {
      const size_t from = k * points.size() / cap;
      pixels[k] = pixels[from];
      points[k] = points[from];
    }
    pixels.resize(cap);
    points.resize(cap);
  }
  return ResectCamera(camera != nullptr ? *camera : scene.CameraOf(image), pixels, points, options);
}

void ResectionOptions::Check() const {
  CheckOption(IsFiniteAbove(max_error_px, 0), max_error_px, "max_error_px", "> 0");
  CheckOption(min_num_inliers >= 3, min_num_inliers, "min_num_inliers", ">= 3");
  CheckOption(max_num_trials >= 1, max_num_trials, "max_num_trials", ">= 1");
  CheckOption(IsFiniteAbove(confidence, 0) && confidence < 1, confidence, "confidence",
              "in (0, 1)");
}

}  // namespace deepaat
