#pragma once
// Every aspect of a simulated UAV survey, with defaults that look like a
// typical DJI-class nadir mapping flight processed by
// `colmap feature_extractor` + `colmap spatial_matcher`.
// docs/simulator.md describes the model behind each field.
#include <cstdint>
#include <string>

namespace deepaat {

struct TerrainOptions {
  // Smooth hills: Gaussian bumps of this amplitude (std of the peak height)
  // and typical width (std of the bump) in metres.
  double hill_height_m = 12.0;
  double hill_width_m = 150.0;
  // Small-scale relief (ditches, fields) on top of the hills.
  double roughness_m = 0.5;
  // Flat-roofed boxes (houses, barns) per hectare, with size ranges.
  double building_density_per_ha = 1.5;
  double building_min_size_m = 8.0;
  double building_max_size_m = 30.0;
  double building_min_height_m = 4.0;
  double building_max_height_m = 18.0;
  // 3D feature points per m2 of surface; 0 = derived so that an image at the
  // nominal altitude holds about Features.num_keypoints keypoints.
  double point_density_per_m2 = 0.0;
  // Cell size of the height grid (bilinear in between).
  double resolution_m = 2.0;
};

struct FlightOptions {
  // Height above the mean terrain of the block (drones hold a constant
  // altitude above take-off, so the true AGL varies with the hills).
  double altitude_agl_m = 100.0;
  double forward_overlap = 0.80;
  double side_overlap = 0.70;
  // Strip direction, degrees clockwise from north.
  double heading_deg = 0.0;
  // 0 = as many strips as make a square block.
  int num_strips = 0;
  // Standard deviations of attitude and position jitter (wind, gimbal).
  double roll_pitch_jitter_deg = 2.0;
  double yaw_jitter_deg = 3.0;
  double position_jitter_m = 1.0;
  double altitude_jitter_m = 0.5;
  // Camera tilted forward (along the flight direction) by this angle;
  // 0 = nadir. Strips alternate direction, so opposite views occur.
  double oblique_angle_deg = 0.0;
  // Half of the images fly a second grid at heading + 90 degrees.
  bool crossing_grid = false;
  // false: the camera turns with the drone (image top = flight direction on
  // every strip); true: the gimbal holds the grid's heading, so on return
  // strips the image top points backwards (as many DJI missions fly; the
  // oblique tilt then also keeps its direction over the ground).
  bool fixed_camera_heading = false;
  // true: each strip draws whether the gimbal holds the heading or the
  // camera turns with the drone (fixed_camera_heading is then ignored), so
  // image top vs flight direction is no rule of the block.
  bool mixed_camera_heading = false;
  double speed_m_s = 8.0;
  double turn_time_s = 15.0;
  // A new battery (new flight, new GPS bias) every this many images.
  int images_per_flight = 400;
};

struct CameraOptions {
  int width = 4000;
  int height = 3000;
  double focal_length_px = 3400.0;
  double radial_k = -0.02;  // SIMPLE_RADIAL k (normalised image plane)
  // Standard deviation of the true principal point from the image centre.
  double principal_point_std_px = 10.0;
  // The database's prior focal length (EXIF) is off by up to this fraction
  // (uniform in +-prior_focal_error); the database camera has k = 0 and the
  // principal point at the image centre, as COLMAP initialises it.
  double prior_focal_error = 0.03;
};

struct GpsOptions {
  // Single-point positioning: per-flight bias plus a slowly varying
  // (first-order Gauss-Markov) error; standard deviations per axis.
  double bias_horizontal_m = 1.5;
  double bias_vertical_m = 3.0;
  double noise_horizontal_m = 1.0;
  double noise_vertical_m = 2.0;
  double correlation_time_s = 60.0;
  // RTK-grade positions instead: white noise of these standard deviations.
  bool rtk = false;
  double rtk_horizontal_m = 0.02;
  double rtk_vertical_m = 0.03;
  // Per-image outliers on top of that error (gps_outliers.txt holds the
  // truth): a fix that had not settled when the survey started (the first
  // start_offset_images images all moved by start_offset_m in one random
  // horizontal direction), and multipath spikes (spike_fraction of the
  // other images, each moved by spike_m in its own random horizontal
  // direction). 0: none.
  int start_offset_images = 0;
  double start_offset_m = 50.0;
  double spike_fraction = 0.0;
  double spike_m = 50.0;
  // Geodetic origin of the local ENU frame (and of the terrain).
  double origin_latitude_deg = 47.3769;
  double origin_longitude_deg = 8.5417;
  double origin_altitude_m = 450.0;
};

struct FeatureOptions {
  // Approximate keypoints per image at the nominal altitude.
  int num_keypoints = 3000;
  // Share of them that come from texture seen once (no track): clutter.
  double clutter_fraction = 0.3;
  // Probability that a visible 3D point is detected in an image
  // (detection repeatability).
  double detection_probability = 0.65;
  double keypoint_noise_px = 0.7;  // std per axis
  // Surfaces seen more obliquely than this are not detected.
  double max_incidence_deg = 75.0;
  // View-dependent descriptor noise (relative to the mean bin value) for
  // true observations, and for the look-alike keypoints of wrong matches.
  double descriptor_noise = 0.45;
  double outlier_descriptor_noise = 0.50;
};

struct MatchingOptions {
  // spatial_matcher: each image is matched with its nearest neighbours by
  // GPS position within max_distance.
  int max_num_neighbors = 20;
  double max_distance_m = 150.0;
  // Share of the points detected in both images that the descriptor
  // matcher (ratio test, cross check) finds.
  double match_recall = 0.85;
  // Share of the labelled observations (keypoints in verified matches) that
  // are wrong: look-alikes of wrong matches that passed the epipolar check.
  double outlier_ratio = 0.15;
  // Share of those wrong matches that are repeated-texture look-alikes close
  // to the true position (the rest lie anywhere along the epipolar line).
  double repeated_texture_fraction = 0.3;
  // Share of wrong matches whose source keypoint is clutter (no 3D point).
  double clutter_outlier_fraction = 0.2;
  // Share of the putative matches that fail verification (far from the
  // epipolar line); they are in `matches` only.
  double rejected_ratio = 0.1;
  double max_epipolar_error_px = 4.0;  // COLMAP's max_error
  // A wrong match lands at least this far from the true projection.
  double min_outlier_error_px = 6.0;
  // Pairs with fewer verified matches get no two-view geometry (config 0).
  int min_num_inliers = 15;
};

// `deepaat simulate --Render.images 1`: photos of the survey instead of a
// simulated database (mapper/sim/renderer.h, docs/simulator.md).
struct RenderOptions {
  bool images = false;
  int jpeg_quality = 90;
  // Per image: Gaussian blur of blur_px * U(0.8, 1.2) pixels (optics, motion),
  // gain exp(N(0, exposure_std)), sensor noise N(0, noise_std) in 8-bit units.
  double blur_px = 0.7;
  double exposure_std = 0.05;
  double noise_std = 2.0;
  double sun_elevation_deg = 50.0;
  double sun_azimuth_deg = 135.0;  // clockwise from north
  // DIR/depth/NAME.tiff: float32 camera depth per pixel (metres, 0 = sky).
  bool write_depth = false;
  // EXIF camera: make, model and the sensor width behind FocalLength (mm).
  std::string make = "DeepAAT";
  std::string model = "SimCam";
  double sensor_width_mm = 13.2;
};

struct SimulationOptions {
  int num_images = 60;
  uint64_t seed = 1;
  int num_threads = 2;
  bool verbose = false;  // progress lines on stdout
  TerrainOptions terrain;
  FlightOptions flight;
  CameraOptions camera;
  GpsOptions gps;
  FeatureOptions features;
  MatchingOptions matching;
  RenderOptions render;

  // Throws deepaat::Error naming the first option out of range.
  void Validate() const;
};

}  // namespace deepaat
