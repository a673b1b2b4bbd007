#include "mapper/sim/flight_plan.h"

#include <algorithm>
#include <cmath>

#include "mapper/sim/random.h"

namespace deepaat::sim {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

// One grid of `num_images` images, strips along `heading_rad`, centred at 0.
void PlanGrid(const SimulationOptions& options, const FlightGeometry& geometry, int num_images,
              double heading_rad, int grid, std::vector<PlannedImage>* plan) {
  int num_strips = options.flight.num_strips;
  if (num_strips <= 0) {
    // Square block: strips * spacing = images_per_strip * base.
    num_strips = static_cast<int>(
        std::lround(std::sqrt(num_images * geometry.base_m / geometry.strip_spacing_m)));
  }
  num_strips = std::clamp(num_strips, 1, num_images);
  const int per_strip = (num_images + num_strips - 1) / num_strips;
  const Eigen::Vector2d along(std::sin(heading_rad), std::cos(heading_rad));
  const Eigen::Vector2d across(along.y(), -along.x());
  const int first_strip = plan->empty() ? 0 : plan->back().strip + 1;
  for (int s = 0, count = 0; s < num_strips && count < num_images; ++s) {
    const double offset = (s - 0.5 * (num_strips - 1)) * geometry.strip_spacing_m;
    const bool reverse = s % 2 == 1;
    const bool held_heading =
        options.flight.mixed_camera_heading
            ? (HashKey(options.seed, static_cast<uint64_t>(RngStream::kHeadingMode),
                       static_cast<uint64_t>(first_strip + s)) &
               1) != 0
            : options.flight.fixed_camera_heading;
    for (int k = 0; k < per_strip && count < num_images; ++k, ++count) {
      const int position = reverse ? per_strip - 1 - k : k;
      PlannedImage image;
      image.xy = offset * across + (position - 0.5 * (per_strip - 1)) * geometry.base_m * along;
      image.forward = reverse ? -along : along;
      image.image_up = held_heading ? along : image.forward;
      image.grid = grid;
      image.strip = first_strip + s;
      plan->push_back(image);
    }
  }
}

}  // namespace

FlightGeometry ComputeFlightGeometry(const SimulationOptions& options) {
  FlightGeometry geometry;
  const double long_side = std::max(options.camera.width, options.camera.height);
  const double short_side = std::min(options.camera.width, options.camera.height);
  geometry.footprint_across_m =
      options.flight.altitude_agl_m * long_side / options.camera.focal_length_px;
  geometry.footprint_along_m =
      options.flight.altitude_agl_m * short_side / options.camera.focal_length_px;
  geometry.base_m = (1.0 - options.flight.forward_overlap) * geometry.footprint_along_m;
  geometry.strip_spacing_m = (1.0 - options.flight.side_overlap) * geometry.footprint_across_m;
  return geometry;
}

std::vector<PlannedImage> PlanFlight(const SimulationOptions& options) {
  const FlightGeometry geometry = ComputeFlightGeometry(options);
  std::vector<PlannedImage> plan;
  const double heading = options.flight.heading_deg * kDegToRad;
  if (options.flight.crossing_grid && options.num_images >= 2) {
    const int first = (options.num_images + 1) / 2;
    PlanGrid(options, geometry, first, heading, 0, &plan);
    PlanGrid(options, geometry, options.num_images - first, heading + 0.5 * 3.14159265358979323846,
             1, &plan);
  } else {
    PlanGrid(options, geometry, options.num_images, heading, 0, &plan);
  }
  // Capture times: exposures at base / speed, a turn between strips, a
  // battery change (new flight) every images_per_flight images.
  double time = 0.0;
  for (size_t i = 0; i < plan.size(); ++i) {
    if (i > 0) {
      const bool new_flight =
          options.flight.images_per_flight > 0 && i % options.flight.images_per_flight == 0;
      const bool new_strip = plan[i].strip != plan[i - 1].strip;
      time += (plan[i].xy - plan[i - 1].xy).norm() / options.flight.speed_m_s;
      if (new_strip) time += options.flight.turn_time_s;
      if (new_flight) time += 600.0;
      plan[i].flight = plan[i - 1].flight + (new_flight ? 1 : 0);
    }
    plan[i].time_s = time;
  }
  return plan;
}

Eigen::AlignedBox2d SurveyExtent(const std::vector<PlannedImage>& plan,
                                 const SimulationOptions& options) {
  Eigen::AlignedBox2d box;
  for (const PlannedImage& image : plan) box.extend(image.xy);
  // Reach of the frame's corner rays from the highest camera above the
  // lowest ground (hills below the mean), tilted by the oblique angle and
  // three sigma of attitude jitter.
  const double altitude = options.flight.altitude_agl_m + 2.5 * options.terrain.hill_height_m;
  const double tilt =
      (std::abs(options.flight.oblique_angle_deg) + 3 * options.flight.roll_pitch_jitter_deg) *
      kDegToRad;
  const double half_diagonal_fov =
      std::atan(0.5 * std::hypot(options.camera.width, options.camera.height) /
                options.camera.focal_length_px);
  double margin = altitude * std::tan(std::min(tilt + half_diagonal_fov, 75 * kDegToRad));
  margin += 20.0;
  box.min().array() -= margin;
  box.max().array() += margin;
  return box;
}

Eigen::Matrix3d NominalRotation(const Eigen::Vector2d& image_up, double oblique_angle_rad) {
  // Rows are the camera axes in the world: x right, y down in the image
  // (= backwards over the ground), z along the optical axis (down).
  const Eigen::Vector3d y_cam(-image_up.x(), -image_up.y(), 0.0);
  const Eigen::Vector3d z_cam(0.0, 0.0, -1.0);
  Eigen::Matrix3d R;
  R.row(0) = y_cam.cross(z_cam).transpose();
  R.row(1) = y_cam.transpose();
  R.row(2) = z_cam.transpose();
  // Tilt the optical axis towards `image_up`: rotate about the camera x axis.
  return Eigen::AngleAxisd(-oblique_angle_rad, Eigen::Vector3d::UnitX()).toRotationMatrix() * R;
}

std::vector<CameraPose> FlyPlan(const std::vector<PlannedImage>& plan, const FlightOptions& options,
                                double altitude_z, std::mt19937_64& rng) {
  std::vector<CameraPose> poses;
  poses.reserve(plan.size());
  const double rp = options.roll_pitch_jitter_deg * kDegToRad;
  for (const PlannedImage& image : plan) {
    const Eigen::Matrix3d nominal =
        NominalRotation(image.image_up, options.oblique_angle_deg * kDegToRad);
    const Eigen::Matrix3d jitter =
        (Eigen::AngleAxisd(Normal(rng, options.yaw_jitter_deg * kDegToRad),
                           Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(Normal(rng, rp), Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(Normal(rng, rp), Eigen::Vector3d::UnitY()))
            .toRotationMatrix();
    const Eigen::Vector2d across(image.forward.y(), -image.forward.x());
    Eigen::Vector3d center;
    center << image.xy + Normal(rng, options.position_jitter_m) * across +
                  Normal(rng, 0.3 * options.position_jitter_m) * image.forward,
        altitude_z + Normal(rng, options.altitude_jitter_m);
    CameraPose pose;
    pose.R = jitter * nominal;
    pose.t = -pose.R * center;
    poses.push_back(pose);
  }
  return poses;
}

}  // namespace deepaat::sim
