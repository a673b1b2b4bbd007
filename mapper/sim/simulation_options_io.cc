#include "mapper/sim/simulation_options_io.h"

#include <nlohmann/json.hpp>

#include "colmap_ext/util/error.h"

namespace deepaat {

NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(TerrainOptions, hill_height_m, hill_width_m,
                                                roughness_m, building_density_per_ha,
                                                building_min_size_m, building_max_size_m,
                                                building_min_height_m, building_max_height_m,
                                                point_density_per_m2, resolution_m)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(FlightOptions, altitude_agl_m, forward_overlap,
                                                side_overlap, heading_deg, num_strips,
                                                roll_pitch_jitter_deg, yaw_jitter_deg,
                                                position_jitter_m, altitude_jitter_m,
                                                oblique_angle_deg, crossing_grid,
                                                fixed_camera_heading, mixed_camera_heading,
                                                speed_m_s, turn_time_s, images_per_flight)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(CameraOptions, width, height, focal_length_px,
                                                radial_k, principal_point_std_px, prior_focal_error)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(GpsOptions, bias_horizontal_m, bias_vertical_m,
                                                noise_horizontal_m, noise_vertical_m,
                                                correlation_time_s, rtk, rtk_horizontal_m,
                                                rtk_vertical_m, start_offset_images, start_offset_m,
                                                spike_fraction, spike_m, origin_latitude_deg,
                                                origin_longitude_deg, origin_altitude_m)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(FeatureOptions, num_keypoints, clutter_fraction,
                                                detection_probability, keypoint_noise_px,
                                                max_incidence_deg, descriptor_noise,
                                                outlier_descriptor_noise)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(MatchingOptions, max_num_neighbors, max_distance_m,
                                                match_recall, outlier_ratio,
                                                repeated_texture_fraction, clutter_outlier_fraction,
                                                rejected_ratio, max_epipolar_error_px,
                                                min_outlier_error_px, min_num_inliers)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(RenderOptions, images, jpeg_quality, blur_px,
                                                exposure_std, noise_std, sun_elevation_deg,
                                                sun_azimuth_deg, write_depth, make, model,
                                                sensor_width_mm)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(SimulationOptions, num_images, seed, num_threads,
                                                terrain, flight, camera, gps, features, matching,
                                                render)

std::string SimulationOptionsToJson(const SimulationOptions& options) {
  return nlohmann::json(options).dump(2) + "\n";
}

SimulationOptions SimulationOptionsFromJson(const std::string& json) {
  try {
    return nlohmann::json::parse(json).get<SimulationOptions>();
  } catch (const nlohmann::json::exception& error) {
    throw Error(std::string("malformed simulation options: ") + error.what());
  }
}

}  // namespace deepaat
