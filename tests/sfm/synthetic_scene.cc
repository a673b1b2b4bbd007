#include "tests/sfm/synthetic_scene.h"

#include <Eigen/Geometry>
#include <cmath>
#include <random>

namespace deepaat::test {
namespace {

double Terrain(const SyntheticSceneOptions& options, double x, double y) {
  return options.terrain_amplitude_m *
         (0.6 * std::sin(x / 23.0) * std::cos(y / 31.0) + 0.4 * std::sin((x + 2.0 * y) / 13.0));
}

}  // namespace

SyntheticScene MakeSyntheticScene(const SyntheticSceneOptions& options) {
  std::mt19937_64 rng(options.seed);
  std::normal_distribution<double> noise(0.0, options.noise_px);
  SyntheticScene result;
  Scene& scene = result.scene;

  Camera camera;
  camera.camera_id = 1;
  camera.model = CameraModelId::kSimpleRadial;
  camera.width = 1000;
  camera.height = 750;
  camera.params = {1000.0, 500.0, 375.0, -0.02};
  scene.cameras = {camera};
  result.ground_truth.cameras = {camera};

  // Nadir cameras: x right = east (or west on return strips), y down.
  for (int s = 0; s < options.num_strips; ++s) {
    for (int k = 0; k < options.images_per_strip; ++k) {
      const bool back = s % 2 == 1;
      const double x = (back ? options.images_per_strip - 1 - k : k) * options.spacing_m;
      const double y = s * options.spacing_m;
      const Eigen::Vector3d center(x, y, options.altitude_m + 0.5 * std::sin(0.7 * k + s));
      const double yaw = (back ? M_PI : 0.0) + 0.02 * std::sin(1.3 * k + 0.4 * s);
      // Camera axes in world: x = (cos, sin, 0) rotated by yaw, z = down.
      const Eigen::Matrix3d Rz = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).matrix();
      Eigen::Matrix3d nadir;
      nadir.col(0) = Rz * Eigen::Vector3d::UnitX();
      nadir.col(1) = Rz * -Eigen::Vector3d::UnitY();
      nadir.col(2) = -Eigen::Vector3d::UnitZ();
      const double tilt = (k % 2 == 0 ? 1.0 : -1.0) * options.tilt_deg * M_PI / 180.0;
      const Eigen::Matrix3d world_from_cam =
          nadir * Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()).matrix();
      ImagePose pose;
      pose.cam_from_world = Rigid3d(Eigen::Matrix3d(world_from_cam.transpose()),
                                    -world_from_cam.transpose() * center);
      pose.registered = true;
      SceneImage image;
      image.image_id = static_cast<uint32_t>(scene.images.size() + 1);
      image.name = "img_" + std::to_string(s) + "_" + std::to_string(k) + ".jpg";
      image.camera_id = 1;
      image.camera_index = 0;
      image.has_gps = true;
      image.gps_enu = center;
      scene.images.push_back(image);
      result.poses.push_back(pose);
      result.true_centers[image.image_id].position = center;
    }
  }

  // Points over the covered area (with a margin of half a footprint).
  const double margin = 0.4 * options.altitude_m;
  std::uniform_real_distribution<double> ux(
      -margin, (options.images_per_strip - 1) * options.spacing_m + margin);
  std::uniform_real_distribution<double> uy(-margin,
                                            (options.num_strips - 1) * options.spacing_m + margin);
  std::vector<Eigen::Vector3d> points;
  for (int p = 0; p < options.num_points; ++p) {
    const double x = ux(rng), y = uy(rng);
    const Eigen::Vector3d X(x, y, Terrain(options, x, y));
    Track track;
    std::vector<Eigen::Vector2d> pixels;
    for (size_t i = 0; i < scene.images.size(); ++i) {
      const Eigen::Vector3d local = result.poses[i].cam_from_world * X;
      if (local.z() <= 0) continue;
      const Eigen::Vector2d pixel = camera.CamToImage(local.hnormalized());
      if (pixel.x() < 5 || pixel.y() < 5 || pixel.x() > camera.width - 5 ||
          pixel.y() > camera.height - 5) {
        continue;
      }
      TrackObservation obs;
      obs.image_index = static_cast<uint32_t>(i);
      obs.point2D_idx = static_cast<uint32_t>(scene.images[i].keypoints.size());
      scene.images[i].keypoints.push_back(pixel + Eigen::Vector2d(noise(rng), noise(rng)));
      track.observations.push_back(obs);
    }
    if (track.observations.size() < 2) {
      for (const TrackObservation& obs : track.observations) {
        scene.images[obs.image_index].keypoints.pop_back();
      }
      continue;
    }
    scene.tracks.push_back(track);
    points.push_back(X);
  }
  std::uniform_real_distribution<double> uw(0.0, camera.width), uh(0.0, camera.height);
  for (SceneImage& image : scene.images) {
    for (int d = 0; d < options.num_distractors_per_image; ++d) {
      image.keypoints.emplace_back(uw(rng), uh(rng));
    }
  }

  Reconstruction& gt = result.ground_truth;
  for (size_t i = 0; i < scene.images.size(); ++i) {
    Image image;
    image.image_id = scene.images[i].image_id;
    image.camera_id = 1;
    image.name = scene.images[i].name;
    image.cam_from_world = result.poses[i].cam_from_world;
    for (const Eigen::Vector2d& kp : scene.images[i].keypoints) image.points2D.push_back({kp});
    gt.images.push_back(image);
  }
  for (size_t t = 0; t < scene.tracks.size(); ++t) {
    Point3D point;
    point.point3D_id = Point3DIdOfTrack(t);
    point.xyz = points[t];
    for (const TrackObservation& obs : scene.tracks[t].observations) {
      point.track.push_back({gt.images[obs.image_index].image_id, obs.point2D_idx});
      gt.images[obs.image_index].points2D[obs.point2D_idx].point3D_id = point.point3D_id;
    }
    gt.points3D.push_back(point);
  }
  gt.UpdatePointErrors();
  return result;
}

Reconstruction PerturbModel(const Reconstruction& model, double rotation_deg, double translation_m,
                            double point_m, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  auto random_vector = [&] { return Eigen::Vector3d(normal(rng), normal(rng), normal(rng)); };
  Reconstruction perturbed = model;
  for (Image& image : perturbed.images) {
    const Eigen::Vector3d axis = random_vector().normalized();
    const Eigen::Matrix3d dR =
        Eigen::AngleAxisd(rotation_deg * M_PI / 180.0, axis).toRotationMatrix();
    const Eigen::Vector3d center = image.ProjectionCenter() + translation_m * random_vector();
    const Eigen::Matrix3d R = dR * image.Rotation();
    image.SetPose(R, -R * center);
  }
  for (Point3D& point : perturbed.points3D) point.xyz += point_m * random_vector();
  perturbed.RebuildIndex();
  return perturbed;
}

}  // namespace deepaat::test
