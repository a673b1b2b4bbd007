#include "mapper/sim/observations.h"

#include <algorithm>
#include <cmath>
#include <thread>

#include "mapper/sim/descriptors.h"
#include "mapper/sim/random.h"

namespace deepaat::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Image-plane direction of a world azimuth seen by a camera.
float ImageOrientation(const Eigen::Matrix3d& R, double world_azimuth) {
  const Eigen::Vector3d d =
      R * Eigen::Vector3d(std::cos(world_azimuth), std::sin(world_azimuth), 0);
  return static_cast<float>(std::atan2(d.y(), d.x()));
}

void DetectInImage(const SimulatedSurvey& survey, const PointGrid& grid, size_t image_index,
                   std::vector<SimKeypoint>* keypoints) {
  const SimulationOptions& options = survey.options;
  const FeatureOptions& features = options.features;
  const SimulatedImage& image = survey.images[image_index];
  const Eigen::Matrix3d& R = image.pose.R;
  const Eigen::Vector3d& t = image.pose.t;
  const Eigen::Vector3d center = image.pose.Center();
  const double width = survey.camera.width, height = survey.camera.height;
  const double focal = survey.camera.params[0];
  const double cos_max_incidence = std::cos(features.max_incidence_deg * kPi / 180.0);
  std::mt19937_64 rng = MakeRng(options.seed, RngStream::kDetection, image_index);
  keypoints->clear();
  grid.ForEachIn(FootprintBox(survey, image_index), [&](uint32_t p) {
    const SurfacePoint& point = survey.points[p];
    const Eigen::Vector3d Xc = R * point.xyz + t;
    if (Xc.z() < 1.0) return;
    double x, y;
    CamToImageT(survey.camera.model, survey.camera.params.data(), Xc.x() / Xc.z(), Xc.y() / Xc.z(),
                &x, &y);
    if (x < 0 || y < 0 || x >= width || y >= height) return;
    const Eigen::Vector3d view = center - point.xyz;
    const double distance = view.norm();
    const Eigen::Vector3d normal = point.normal.cast<double>();
    if (normal.dot(view) < cos_max_incidence * distance) return;
    if (!Bernoulli(rng, features.detection_probability)) return;
    if (survey.terrain.IsOccluded(point.xyz + 0.05 * normal, center)) return;
    SimKeypoint keypoint;
    keypoint.prototype_key = PointPrototypeKey(options.seed, p);
    keypoint.x = static_cast<float>(
        std::clamp(x + Normal(rng, features.keypoint_noise_px), 0.0, width - 1e-3));
    keypoint.y = static_cast<float>(
        std::clamp(y + Normal(rng, features.keypoint_noise_px), 0.0, height - 1e-3));
    keypoint.scale = static_cast<float>(focal * point.scale_m / Xc.z());
    keypoint.orientation = ImageOrientation(R, point.orientation);
    keypoint.point_index = p;
    keypoint.kind = KeypointKind::kPoint;
    keypoints->push_back(keypoint);
  });
  // Clutter: texture that no other image detects (moving objects, noise,
  // specular spots), at random places.
  const int num_clutter = StochasticRound(
      rng, features.num_keypoints * features.clutter_fraction * Uniform(rng, 0.9, 1.1));
  for (int k = 0; k < num_clutter; ++k) {
    SimKeypoint keypoint;
    keypoint.prototype_key = ClutterPrototypeKey(options.seed, image_index, k);
    keypoint.x = static_cast<float>(Uniform(rng, 0.0, width - 1e-3));
    keypoint.y = static_cast<float>(Uniform(rng, 0.0, height - 1e-3));
    keypoint.scale = static_cast<float>(std::exp(std::log(2.4) + Normal(rng, 0.5)));
    keypoint.orientation = static_cast<float>(Uniform(rng, -kPi, kPi));
    keypoint.kind = KeypointKind::kClutter;
    keypoints->push_back(keypoint);
  }
}

}  // namespace

double AutoPointDensity(const SimulationOptions& options) {
  const FlightGeometry geometry = ComputeFlightGeometry(options);
  const double footprint = geometry.footprint_across_m * geometry.footprint_along_m;
  return options.features.num_keypoints * (1.0 - options.features.clutter_fraction) /
         (options.features.detection_probability * footprint);
}

Eigen::AlignedBox2d FootprintBox(const SimulatedSurvey& survey, size_t image_index) {
  const Camera& camera = survey.camera;
  const CameraPose& pose = survey.images[image_index].pose;
  const Eigen::Vector3d center = pose.Center();
  const double max_range = 5.0 * survey.options.flight.altitude_agl_m;
  const double f = camera.params[0], cx = camera.params[1], cy = camera.params[2];
  // Undistorted rays of the frame corners lie outside the pinhole ones by at
  // most |k| r^2 (barrel distortion); widen a little more for safety.
  const double r2 = (cx * cx + cy * cy) / (f * f);
  const double widen = 1.02 + std::abs(camera.params[3]) * r2;
  Eigen::AlignedBox2d box;
  box.extend(center.head<2>());
  const double heights[2] = {survey.terrain.MinHeight(), survey.terrain.MaxHeight()};
  for (int corner = 0; corner < 4; ++corner) {
    const double px = corner % 2 == 0 ? 0.0 : camera.width;
    const double py = corner / 2 == 0 ? 0.0 : camera.height;
    const Eigen::Vector3d ray =
        pose.R.transpose() * Eigen::Vector3d(widen * (px - cx) / f, widen * (py - cy) / f, 1.0);
    for (double z : heights) {
      double lambda = ray.z() < -1e-6 ? (z - center.z()) / ray.z() : 1e30;
      const double horizontal = ray.head<2>().norm();
      if (horizontal > 1e-9) lambda = std::min(lambda, max_range / horizontal);
      if (lambda <= 0) continue;
      box.extend((center + lambda * ray).head<2>());
    }
  }
  return box;
}

void DetectKeypoints(SimulatedSurvey* survey) {
  const PointGrid grid(survey->points, survey->terrain.extent(), 10.0);
  std::vector<std::vector<SimKeypoint>> keypoints(survey->images.size());
  const int num_threads = std::max(1, survey->options.num_threads);
  std::vector<std::thread> threads;
  for (int thread = 0; thread < num_threads; ++thread) {
    threads.emplace_back([&, thread]() {
      for (size_t i = thread; i < survey->images.size(); i += num_threads) {
        DetectInImage(*survey, grid, i, &keypoints[i]);
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  for (size_t i = 0; i < survey->images.size(); ++i) {
    survey->images[i].keypoints = std::move(keypoints[i]);
  }
}

}  // namespace deepaat::sim
