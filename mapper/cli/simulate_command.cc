// `deepaat simulate --output_path DIR [--num_images N] [--seed S] [options]`:
// a synthetic UAV survey as a COLMAP database with exact ground truth
// (docs/simulator.md).
#include <CLI/CLI.hpp>
#include <iostream>
#include <string>

#include "mapper/cli/commands.h"
#include "mapper/sim/domain_randomization.h"
#include "mapper/sim/survey.h"
#include "mapper/sim/survey_writer.h"

namespace deepaat {
namespace {

// --Terrain.*: relief, hills and buildings.
void AddTerrainFlags(CLI::App* app, TerrainOptions* terrain) {
  app->add_option("--Terrain.hill_height_m", terrain->hill_height_m)->capture_default_str();
  app->add_option("--Terrain.hill_width_m", terrain->hill_width_m)->capture_default_str();
  app->add_option("--Terrain.roughness_m", terrain->roughness_m)->capture_default_str();
  app->add_option("--Terrain.building_density_per_ha", terrain->building_density_per_ha)
      ->capture_default_str();
  app->add_option("--Terrain.building_min_size_m", terrain->building_min_size_m)
      ->capture_default_str();
  app->add_option("--Terrain.building_max_size_m", terrain->building_max_size_m)
      ->capture_default_str();
  app->add_option("--Terrain.building_min_height_m", terrain->building_min_height_m)
      ->capture_default_str();
  app->add_option("--Terrain.building_max_height_m", terrain->building_max_height_m)
      ->capture_default_str();
  app->add_option("--Terrain.point_density_per_m2", terrain->point_density_per_m2,
                  "0 = from Features.num_keypoints")
      ->capture_default_str();
  app->add_option("--Terrain.resolution_m", terrain->resolution_m)->capture_default_str();
}

// --Flight.*: the grid, its jitter and the camera heading.
void AddFlightFlags(CLI::App* app, FlightOptions* flight) {
  app->add_option("--Flight.altitude_agl_m", flight->altitude_agl_m)->capture_default_str();
  app->add_option("--Flight.forward_overlap", flight->forward_overlap)->capture_default_str();
  app->add_option("--Flight.side_overlap", flight->side_overlap)->capture_default_str();
  app->add_option("--Flight.heading_deg", flight->heading_deg)->capture_default_str();
  app->add_option("--Flight.num_strips", flight->num_strips, "0 = square block")
      ->capture_default_str();
  app->add_option("--Flight.roll_pitch_jitter_deg", flight->roll_pitch_jitter_deg)
      ->capture_default_str();
  app->add_option("--Flight.yaw_jitter_deg", flight->yaw_jitter_deg)->capture_default_str();
  app->add_option("--Flight.position_jitter_m", flight->position_jitter_m)->capture_default_str();
  app->add_option("--Flight.altitude_jitter_m", flight->altitude_jitter_m)->capture_default_str();
  app->add_option("--Flight.oblique_angle_deg", flight->oblique_angle_deg)->capture_default_str();
  app->add_option("--Flight.crossing_grid", flight->crossing_grid)->capture_default_str();
  app->add_option("--Flight.fixed_camera_heading", flight->fixed_camera_heading,
                  "0: the camera turns with the drone; 1: the gimbal holds the grid's heading "
                  "(return strips look backwards)")
      ->capture_default_str();
  app->add_option("--Flight.mixed_camera_heading", flight->mixed_camera_heading,
                  "1: each strip draws one of the two (overrides --Flight.fixed_camera_heading)")
      ->capture_default_str();
  app->add_option("--Flight.speed_m_s", flight->speed_m_s)->capture_default_str();
  app->add_option("--Flight.turn_time_s", flight->turn_time_s)->capture_default_str();
  app->add_option("--Flight.images_per_flight", flight->images_per_flight)->capture_default_str();
}

// --Camera.*: the true camera and the error of its prior.
void AddCameraFlags(CLI::App* app, CameraOptions* camera) {
  app->add_option("--Camera.width", camera->width)->capture_default_str();
  app->add_option("--Camera.height", camera->height)->capture_default_str();
  app->add_option("--Camera.focal_length_px", camera->focal_length_px)->capture_default_str();
  app->add_option("--Camera.radial_k", camera->radial_k)->capture_default_str();
  app->add_option("--Camera.principal_point_std_px", camera->principal_point_std_px)
      ->capture_default_str();
  app->add_option("--Camera.prior_focal_error", camera->prior_focal_error)->capture_default_str();
}

// --Gps.*: bias, noise, outliers and the ENU origin.
void AddGpsFlags(CLI::App* app, GpsOptions* gps) {
  app->add_option("--Gps.bias_horizontal_m", gps->bias_horizontal_m)->capture_default_str();
  app->add_option("--Gps.bias_vertical_m", gps->bias_vertical_m)->capture_default_str();
  app->add_option("--Gps.noise_horizontal_m", gps->noise_horizontal_m)->capture_default_str();
  app->add_option("--Gps.noise_vertical_m", gps->noise_vertical_m)->capture_default_str();
  app->add_option("--Gps.correlation_time_s", gps->correlation_time_s)->capture_default_str();
  app->add_option("--Gps.rtk", gps->rtk)->capture_default_str();
  app->add_option("--Gps.rtk_horizontal_m", gps->rtk_horizontal_m)->capture_default_str();
  app->add_option("--Gps.rtk_vertical_m", gps->rtk_vertical_m)->capture_default_str();
  app->add_option("--Gps.start_offset_images", gps->start_offset_images,
                  "the first N images' GPS moved by --Gps.start_offset_m (unsettled fix)")
      ->capture_default_str();
  app->add_option("--Gps.start_offset_m", gps->start_offset_m)->capture_default_str();
  app->add_option("--Gps.spike_fraction", gps->spike_fraction,
                  "share of the other images whose GPS is moved by --Gps.spike_m (multipath)")
      ->capture_default_str();
  app->add_option("--Gps.spike_m", gps->spike_m)->capture_default_str();
  app->add_option("--Gps.origin_latitude_deg", gps->origin_latitude_deg)->capture_default_str();
  app->add_option("--Gps.origin_longitude_deg", gps->origin_longitude_deg)->capture_default_str();
  app->add_option("--Gps.origin_altitude_m", gps->origin_altitude_m)->capture_default_str();
}

// --Features.*: detection and descriptors.
void AddFeatureFlags(CLI::App* app, FeatureOptions* features) {
  app->add_option("--Features.num_keypoints", features->num_keypoints)->capture_default_str();
  app->add_option("--Features.clutter_fraction", features->clutter_fraction)->capture_default_str();
  app->add_option("--Features.detection_probability", features->detection_probability)
      ->capture_default_str();
  app->add_option("--Features.keypoint_noise_px", features->keypoint_noise_px)
      ->capture_default_str();
  app->add_option("--Features.max_incidence_deg", features->max_incidence_deg)
      ->capture_default_str();
  app->add_option("--Features.descriptor_noise", features->descriptor_noise)->capture_default_str();
  app->add_option("--Features.outlier_descriptor_noise", features->outlier_descriptor_noise)
      ->capture_default_str();
}

// --Matching.*: pair selection, recall and outliers.
void AddMatchingFlags(CLI::App* app, MatchingOptions* matching) {
  app->add_option("--Matching.max_num_neighbors", matching->max_num_neighbors)
      ->capture_default_str();
  app->add_option("--Matching.max_distance_m", matching->max_distance_m)->capture_default_str();
  app->add_option("--Matching.match_recall", matching->match_recall)->capture_default_str();
  app->add_option("--Matching.outlier_ratio", matching->outlier_ratio)->capture_default_str();
  app->add_option("--Matching.repeated_texture_fraction", matching->repeated_texture_fraction)
      ->capture_default_str();
  app->add_option("--Matching.clutter_outlier_fraction", matching->clutter_outlier_fraction)
      ->capture_default_str();
  app->add_option("--Matching.rejected_ratio", matching->rejected_ratio)->capture_default_str();
  app->add_option("--Matching.max_epipolar_error_px", matching->max_epipolar_error_px)
      ->capture_default_str();
  app->add_option("--Matching.min_outlier_error_px", matching->min_outlier_error_px)
      ->capture_default_str();
  app->add_option("--Matching.min_num_inliers", matching->min_num_inliers)->capture_default_str();
}

// --Render.*: photos instead of a database.
void AddRenderFlags(CLI::App* app, RenderOptions* render) {
  app->add_option("--Render.images", render->images,
                  "1: render DIR/images/*.JPG (EXIF GPS, focal) and the truth instead of "
                  "database.db; COLMAP extracts and matches them, `deepaat label` labels them")
      ->capture_default_str();
  app->add_option("--Render.jpeg_quality", render->jpeg_quality)->capture_default_str();
  app->add_option("--Render.blur_px", render->blur_px,
                  "Gaussian blur sigma (x U(0.8, 1.2) per image)")
      ->capture_default_str();
  app->add_option("--Render.exposure_std", render->exposure_std, "log-gain std per image")
      ->capture_default_str();
  app->add_option("--Render.noise_std", render->noise_std, "sensor noise std (8-bit units)")
      ->capture_default_str();
  app->add_option("--Render.sun_elevation_deg", render->sun_elevation_deg)->capture_default_str();
  app->add_option("--Render.sun_azimuth_deg", render->sun_azimuth_deg)->capture_default_str();
  app->add_option("--Render.write_depth", render->write_depth,
                  "1: DIR/depth/NAME.tiff, float32 camera depth (metres, 0 = sky)")
      ->capture_default_str();
  app->add_option("--Render.make", render->make, "EXIF Make")->capture_default_str();
  app->add_option("--Render.model", render->model, "EXIF Model")->capture_default_str();
  app->add_option("--Render.sensor_width_mm", render->sensor_width_mm,
                  "sensor width behind EXIF FocalLength (mm)")
      ->capture_default_str();
}

// --Sim.*: domain randomisation and its image-count range.
void AddRandomizationFlags(CLI::App* app, bool* randomize,
                           sim::DomainRandomizationOptions* ranges) {
  app->add_option("--Sim.randomize", *randomize,
                  "1: draw terrain, flight, camera, GPS, features and matching from --seed "
                  "(domain randomisation, mapper/sim/domain_randomization.h; written to "
                  "DIR/simulation.json); options given here that it draws are replaced")
      ->capture_default_str();
  app->add_option("--Sim.min_images", ranges->num_images.min,
                  "with --Sim.randomize: fewest images (unless --num_images is given)")
      ->capture_default_str();
  app->add_option("--Sim.max_images", ranges->num_images.max, "with --Sim.randomize: most images")
      ->capture_default_str();
  app->add_option("--Sim.oblique_probability", ranges->oblique_probability,
                  "with --Sim.randomize: chance that a block flies a fixed camera tilt")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  app->add_option("--Sim.max_image_size", ranges->max_image_size,
                  "with --Sim.randomize: longest image side; a larger drawn sensor is scaled "
                  "down to it, field of view kept (0 = as drawn)")
      ->capture_default_str();
}

// One line a user can check the drawn survey against.
void PrintRandomizedSummary(const SimulationOptions& options) {
  std::cout << "simulate: randomised (seed " << options.seed << "): " << options.num_images
            << " images, heading " << sim::HeadingMode(options.flight) << " "
            << options.flight.heading_deg << " deg, altitude " << options.flight.altitude_agl_m
            << " m, focal " << options.camera.focal_length_px << " px (" << options.camera.width
            << "x" << options.camera.height << "), oblique " << options.flight.oblique_angle_deg
            << " deg, hills " << options.terrain.hill_height_m << " m, GPS bias "
            << options.gps.bias_horizontal_m << " m" << (options.gps.rtk ? " (RTK)" : "") << ", "
            << options.features.num_keypoints << " keypoints, outliers "
            << options.matching.outlier_ratio << std::endl;
}

}  // namespace

int RunSimulate(int argc, char** argv) {
  CLI::App app(
      "Simulate a UAV survey: DIR/database.db (COLMAP 3.8), DIR/reference/ (truth, "
      "ENU), DIR/labels.txt, DIR/gps.txt, DIR/gps_outliers.txt, DIR/flight_plan.png",
      "deepaat simulate");
  SimulationOptions options;
  options.verbose = true;
  std::string output_path;
  sim::WriteSurveyOptions write_options;
  app.add_option("--output_path", output_path, "Output folder (must not exist or be empty)")
      ->required();
  app.add_option("--num_images", options.num_images)->capture_default_str();
  app.add_option("--seed", options.seed)->capture_default_str();
  app.add_option("--num_threads", options.num_threads)->capture_default_str();
  app.add_option("--write_plot", write_options.write_plot, "Write flight_plan.png (0/1)")
      ->capture_default_str();

  AddTerrainFlags(&app, &options.terrain);
  AddFlightFlags(&app, &options.flight);
  AddCameraFlags(&app, &options.camera);
  AddGpsFlags(&app, &options.gps);
  AddFeatureFlags(&app, &options.features);
  AddMatchingFlags(&app, &options.matching);
  AddRenderFlags(&app, &options.render);
  bool randomize = false;
  sim::DomainRandomizationOptions ranges;
  AddRandomizationFlags(&app, &randomize, &ranges);

  CLI11_PARSE(app, argc, argv);
  if (randomize) {
    const int num_images = options.num_images;
    options = sim::RandomizeSimulation(options, ranges, options.seed);
    if (app.count("--num_images") > 0) options.num_images = num_images;
    write_options.write_options = true;
    PrintRandomizedSummary(options);
  }
  const sim::SimulatedSurvey survey = sim::SimulateSurvey(options);
  sim::WriteSurvey(survey, output_path, write_options);
  return 0;
}

}  // namespace deepaat