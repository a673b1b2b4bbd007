#include "mapper/sim/simulation_options.h"

#include <string>

#include "colmap_ext/util/error.h"

namespace deepaat {
namespace {

void Check(bool ok, const std::string& name, const std::string& requirement) {
  if (!ok) throw Error("simulate: option " + name + " must be " + requirement);
}

void ValidateTerrain(const TerrainOptions& terrain) {
  Check(terrain.hill_height_m >= 0, "--Terrain.hill_height_m", ">= 0");
  Check(terrain.hill_width_m > 0, "--Terrain.hill_width_m", "> 0");
  Check(terrain.roughness_m >= 0, "--Terrain.roughness_m", ">= 0");
  Check(terrain.building_density_per_ha >= 0, "--Terrain.building_density_per_ha", ">= 0");
  Check(
      terrain.building_min_size_m > 0 && terrain.building_max_size_m >= terrain.building_min_size_m,
      "--Terrain.building_min_size_m/max_size_m", "0 < min <= max");
  Check(terrain.building_min_height_m > 0 &&
            terrain.building_max_height_m >= terrain.building_min_height_m,
        "--Terrain.building_min_height_m/max_height_m", "0 < min <= max");
  Check(terrain.point_density_per_m2 >= 0, "--Terrain.point_density_per_m2", ">= 0");
  Check(terrain.resolution_m > 0, "--Terrain.resolution_m", "> 0");
}

void ValidateFlight(const FlightOptions& flight) {
  Check(flight.altitude_agl_m >= 10, "--Flight.altitude_agl_m", ">= 10");
  Check(flight.forward_overlap >= 0 && flight.forward_overlap < 0.98, "--Flight.forward_overlap",
        "in [0, 0.98)");
  Check(flight.side_overlap >= 0 && flight.side_overlap < 0.98, "--Flight.side_overlap",
        "in [0, 0.98)");
  Check(flight.num_strips >= 0, "--Flight.num_strips", ">= 0");
  Check(flight.roll_pitch_jitter_deg >= 0 && flight.yaw_jitter_deg >= 0 &&
            flight.position_jitter_m >= 0 && flight.altitude_jitter_m >= 0,
        "--Flight.*_jitter_*", ">= 0");
  Check(flight.oblique_angle_deg >= 0 && flight.oblique_angle_deg <= 60,
        "--Flight.oblique_angle_deg", "in [0, 60]");
  Check(flight.speed_m_s > 0, "--Flight.speed_m_s", "> 0");
  Check(flight.turn_time_s >= 0, "--Flight.turn_time_s", ">= 0");
  Check(flight.images_per_flight >= 0, "--Flight.images_per_flight", ">= 0 (0 = one flight)");
}

void ValidateCamera(const CameraOptions& camera) {
  Check(camera.width >= 100 && camera.height >= 100, "--Camera.width/height", ">= 100");
  Check(camera.focal_length_px > 0, "--Camera.focal_length_px", "> 0");
  Check(camera.radial_k > -0.2 && camera.radial_k < 0.2, "--Camera.radial_k", "in (-0.2, 0.2)");
  Check(camera.principal_point_std_px >= 0, "--Camera.principal_point_std_px", ">= 0");
  Check(camera.prior_focal_error >= 0 && camera.prior_focal_error < 0.5,
        "--Camera.prior_focal_error", "in [0, 0.5)");
}

void ValidateGps(const GpsOptions& gps) {
  Check(gps.bias_horizontal_m >= 0 && gps.bias_vertical_m >= 0 && gps.noise_horizontal_m >= 0 &&
            gps.noise_vertical_m >= 0 && gps.rtk_horizontal_m >= 0 && gps.rtk_vertical_m >= 0,
        "--Gps.* errors", ">= 0");
  Check(gps.start_offset_images >= 0, "--Gps.start_offset_images", ">= 0");
  Check(gps.start_offset_m >= 0 && gps.spike_m >= 0, "--Gps.start_offset_m/spike_m", ">= 0");
  Check(gps.spike_fraction >= 0 && gps.spike_fraction <= 1, "--Gps.spike_fraction", "in [0, 1]");
  Check(gps.correlation_time_s > 0, "--Gps.correlation_time_s", "> 0");
  Check(gps.origin_latitude_deg > -90 && gps.origin_latitude_deg < 90, "--Gps.origin_latitude_deg",
        "in (-90, 90)");
}

void ValidateFeatures(const FeatureOptions& features) {
  Check(features.num_keypoints >= 10, "--Features.num_keypoints", ">= 10");
  Check(features.clutter_fraction >= 0 && features.clutter_fraction < 1,
        "--Features.clutter_fraction", "in [0, 1)");
  Check(features.detection_probability > 0 && features.detection_probability <= 1,
        "--Features.detection_probability", "in (0, 1]");
  Check(features.keypoint_noise_px >= 0, "--Features.keypoint_noise_px", ">= 0");
  Check(features.max_incidence_deg > 0 && features.max_incidence_deg < 90,
        "--Features.max_incidence_deg", "in (0, 90)");
  Check(features.descriptor_noise >= 0 && features.outlier_descriptor_noise >= 0,
        "--Features.*descriptor_noise", ">= 0");
}

void ValidateMatching(const MatchingOptions& matching) {
  Check(matching.max_num_neighbors >= 1, "--Matching.max_num_neighbors", ">= 1");
  Check(matching.max_distance_m > 0, "--Matching.max_distance_m", "> 0");
  Check(matching.match_recall > 0 && matching.match_recall <= 1, "--Matching.match_recall",
        "in (0, 1]");
  Check(matching.outlier_ratio >= 0 && matching.outlier_ratio < 0.9, "--Matching.outlier_ratio",
        "in [0, 0.9)");
  Check(matching.repeated_texture_fraction >= 0 && matching.repeated_texture_fraction <= 1,
        "--Matching.repeated_texture_fraction", "in [0, 1]");
  Check(matching.clutter_outlier_fraction >= 0 && matching.clutter_outlier_fraction <= 1,
        "--Matching.clutter_outlier_fraction", "in [0, 1]");
  Check(matching.rejected_ratio >= 0 && matching.rejected_ratio < 0.9, "--Matching.rejected_ratio",
        "in [0, 0.9)");
  Check(matching.max_epipolar_error_px > 0, "--Matching.max_epipolar_error_px", "> 0");
  Check(matching.min_outlier_error_px >= 0, "--Matching.min_outlier_error_px", ">= 0");
  Check(matching.min_num_inliers >= 1, "--Matching.min_num_inliers", ">= 1");
}

void ValidateRender(const RenderOptions& render, const CameraOptions& camera) {
  Check(render.jpeg_quality >= 1 && render.jpeg_quality <= 100, "--Render.jpeg_quality",
        "in [1, 100]");
  Check(render.blur_px >= 0 && render.exposure_std >= 0 && render.noise_std >= 0,
        "--Render.blur_px/exposure_std/noise_std", ">= 0");
  Check(render.sun_elevation_deg > 0 && render.sun_elevation_deg <= 90,
        "--Render.sun_elevation_deg", "in (0, 90]");
  Check(render.sensor_width_mm > 0, "--Render.sensor_width_mm", "> 0");
  Check(!render.images || static_cast<double>(camera.width) * camera.height <= 25e6,
        "--Camera.width x height", "at most 25 megapixels with --Render.images 1");
}

}  // namespace

void SimulationOptions::Validate() const {
  Check(num_images >= 2, "--num_images", ">= 2");
  Check(num_threads >= 1, "--num_threads", ">= 1");
  ValidateTerrain(terrain);
  ValidateFlight(flight);
  ValidateCamera(camera);
  ValidateGps(gps);
  ValidateFeatures(features);
  ValidateMatching(matching);
  ValidateRender(render, camera);
}

}  // namespace deepaat
